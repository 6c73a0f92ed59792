"""Fit statistics shared by the baseline, photoactivation and selection fits.

Conventions (used consistently, so that numbers are comparable between models):

* residuals are *weighted*: r_i = (U_model,i - U_data,i) / s_i with s_i the per-point
  uncertainty (std or sem of the curve) or s_i = 1 pJ when the data carry none;
* ``rss`` = Σ r_i², ``chi2_red`` = rss / (n - k);
* Gaussian likelihood with the noise variance profiled out:
  ``aic = n ln(rss/n) + 2k``, ``bic = n ln(rss/n) + k ln n``, ``aicc = aic + 2k(k+1)/(n-k-1)``,
  with k the number of fitted parameters (the shared noise variance adds the same constant to
  every model and is left out);
* covariance from the Jacobian of the weighted residuals, C = s² (JᵀJ)⁻¹ with s² = chi2_red
  (``absolute_sigma=False``, as scipy's ``curve_fit``: the per-point uncertainties act as
  relative weights, which is right when they are a population std rather than the standard
  error of the mean) or s² = 1 (``absolute_sigma=True``). (JᵀJ)⁻¹ is taken from an SVD with
  rank cut-off; directions below the cut-off get infinite variance.
"""

from __future__ import annotations

import logging
import math
from typing import Sequence

import numpy as np

__all__ = ["CORRELATION_LIMIT", "RELATIVE_ERROR_LIMIT", "BOUND_TOLERANCE", "information_criteria",
           "covariance", "correlation", "identifiability"]

log = logging.getLogger(__name__)

#: correlation above which a pair of parameters is reported as not separately identifiable
CORRELATION_LIMIT = 0.95
#: relative standard error above which a parameter is reported as not identifiable
RELATIVE_ERROR_LIMIT = 1.0
#: a parameter closer than this fraction of its bound range to a bound "hits the bound"
BOUND_TOLERANCE = 1e-3


def information_criteria(rss: float, n: int, k: int) -> dict:
    """``{"rss", "chi2_red", "aic", "bic", "aicc", "n_points", "n_params", "dof"}``."""
    n = int(n)
    k = int(k)
    rss = float(rss)
    dof = n - k
    chi2_red = rss / dof if dof > 0 else float("nan")
    ll = n * math.log(max(rss, 1e-300) / n) if n > 0 else float("nan")
    aic = ll + 2 * k
    bic = ll + k * math.log(n) if n > 0 else float("nan")
    aicc = aic + (2.0 * k * (k + 1) / (n - k - 1) if n - k - 1 > 0 else float("inf"))
    return {"rss": rss, "chi2_red": chi2_red, "aic": aic, "bic": bic, "aicc": aicc,
            "n_points": n, "n_params": k, "dof": dof}


def covariance(jac: np.ndarray, scale: float = 1.0, rcond: float = 1e-12) -> tuple[np.ndarray, int]:
    """Parameter covariance ``scale · (JᵀJ)⁻¹`` via SVD; returns ``(cov, rank)``.

    Singular directions (σ_i < rcond · σ_max) are given infinite variance, so that the
    parameters involved show up with infinite standard errors instead of arbitrary numbers.
    """
    J = np.atleast_2d(np.asarray(jac, dtype=float))
    p = J.shape[1]
    if J.size == 0 or not np.all(np.isfinite(J)):
        return np.full((p, p), np.inf), 0
    _, s, vt = np.linalg.svd(J, full_matrices=False)
    if s.size == 0 or s[0] == 0:
        return np.full((p, p), np.inf), 0
    keep = s > rcond * s[0]
    rank = int(keep.sum())
    inv = np.zeros_like(s)
    inv[keep] = 1.0 / s[keep] ** 2
    cov = (vt.T * inv) @ vt * float(scale)
    if rank < p:
        null = vt[~keep]  # rows: null-space directions
        involved = np.any(np.abs(null) > 1e-6, axis=0)
        for i in np.flatnonzero(involved):
            cov[i, :] = np.inf
            cov[:, i] = np.inf
    return cov, rank


def correlation(cov: np.ndarray) -> np.ndarray:
    """Correlation matrix from a covariance (NaN where a variance is 0 or infinite)."""
    cov = np.asarray(cov, dtype=float)
    d = np.sqrt(np.diag(cov))
    with np.errstate(invalid="ignore", divide="ignore"):
        c = cov / np.outer(d, d)
    bad = ~np.isfinite(d) | (d == 0)
    c[bad, :] = np.nan
    c[:, bad] = np.nan
    np.fill_diagonal(c, 1.0)
    return np.clip(c, -1.0, 1.0, where=np.isfinite(c), out=c)


def identifiability(names: Sequence[str], x, lower=None, upper=None, stderr=None, corr=None,
                    rel_limit: float = RELATIVE_ERROR_LIMIT, corr_limit: float = CORRELATION_LIMIT,
                    bound_tol: float = BOUND_TOLERANCE) -> list[str]:
    """One-line warnings for parameters that the data do not pin down.

    A parameter is flagged when it sits on (within ``bound_tol`` of the range of) a bound, when
    its standard error is infinite or larger than ``rel_limit`` × |value|, and a pair when
    |correlation| > ``corr_limit``.
    Any of ``lower``/``upper``, ``stderr``, ``corr`` may be None to skip that check.
    """
    out: list[str] = []
    x = np.asarray(x, float)
    p = x.size
    lo = np.full(p, -np.inf) if lower is None else np.asarray(lower, float)
    hi = np.full(p, np.inf) if upper is None else np.asarray(upper, float)
    se = None if stderr is None else np.asarray(stderr, float)
    for i, n in enumerate(names):
        span = hi[i] - lo[i] if np.isfinite(hi[i] - lo[i]) else max(abs(x[i]), 1.0)
        if np.isfinite(lo[i]) and x[i] - lo[i] <= bound_tol * span:
            out.append(f"{n}: at its lower bound {lo[i]:g} (not identifiable from these data)")
        elif np.isfinite(hi[i]) and hi[i] - x[i] <= bound_tol * span:
            out.append(f"{n}: at its upper bound {hi[i]:g} (not identifiable from these data)")
        if se is None:
            continue
        if not np.isfinite(se[i]):
            out.append(f"{n}: standard error is infinite (parameter not identifiable)")
        elif abs(x[i]) > 0 and se[i] > rel_limit * abs(x[i]):
            out.append(f"{n}: standard error {se[i]:.3g} exceeds {rel_limit:g}× the value {x[i]:.3g} (poorly identified)")
    if corr is None:
        return out
    c = np.asarray(corr, float)
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            if np.isfinite(c[i, j]) and abs(c[i, j]) > corr_limit:
                out.append(f"{names[i]}, {names[j]}: correlation {c[i, j]:+.3f} (not separately identifiable)")
    return out
