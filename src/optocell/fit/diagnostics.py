"""Residual diagnostics: is the misfit of a fit noise, or systematic?

Two classical checks on the weighted residuals r_i = (U_data,i - U_model,i)/s_i in time order:

* **Wald-Wolfowitz runs test** of the signs: with n₊ positive and n₋ negative residuals
  (zeros dropped), n = n₊ + n₋, the number of runs R has, for independent residuals, mean
  μ = 2n₊n₋/n + 1 and variance σ² = (μ - 1)(μ - 2)/(n - 1). A model that misses a feature
  (an undershoot, a drifting baseline) leaves long stretches of one sign: too few runs.
  z = (R - μ)/σ (continuity-corrected by +½) and the one-sided p = Φ(z).
* **lag-1 autocorrelation** ρ₁ = Σ r_i r_{i+1} / Σ r_i² (residuals about their mean), with
  the large-sample null distribution N(0, 1/n); one-sided p = 1 - Φ(ρ₁ √n). The Durbin-Watson
  statistic d = Σ (r_{i+1} - r_i)² / Σ r_i² ≈ 2(1 - ρ₁) is reported as well.

The misfit is called **systematic** when either p is below ``alpha`` (default 0.01). A fit's
own residuals are slightly anti-correlated (k parameters absorb k directions), which makes
both tests a little conservative. The warning says what to try.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["ResidualDiagnostics", "residual_diagnostics", "advice", "ALPHA", "EXACT_RELATIVE"]

#: significance level below which the misfit is reported as systematic
ALPHA = 0.01


def _phi(z: float) -> float:
    return 0.5 * math.erfc(-z / math.sqrt(2.0))


@dataclass(frozen=True)
class ResidualDiagnostics:
    n_points: int
    n_positive: int
    n_negative: int
    runs: int
    expected_runs: float
    runs_z: float
    runs_p: float
    lag1_autocorrelation: float
    lag1_p: float
    durbin_watson: float
    alpha: float
    systematic: bool
    exact: bool = False  #: residuals at round-off level: an exact fit, the tests are skipped
    #: what was already tried (``baseline_drift``, ``select``): the advice does not name it again
    tried: tuple = ()

    def message(self) -> str:
        if self.exact:
            return "exact fit: the residuals are at round-off level; residual diagnostics skipped"
        if not self.systematic:
            return (f"residuals look like noise (runs test p = {self.runs_p:.2g}, lag-1 autocorrelation "
                    f"{self.lag1_autocorrelation:+.2f})")
        return (f"residuals: systematic misfit ({self.runs} runs of equal sign where {self.expected_runs:.1f} are "
                f"expected, runs test p = {self.runs_p:.2g}; lag-1 autocorrelation {self.lag1_autocorrelation:+.2f}, "
                f"p = {self.lag1_p:.2g}); the model misses a feature of the data: look at the residual panel"
                + advice(self.tried))

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d["tried"] = list(self.tried)
        d["message"] = self.message()
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in d.items()}


#: residuals below this fraction of the data's magnitude are round-off: an exact fit
EXACT_RELATIVE = 1e-10


def advice(tried=()) -> str:
    """What to try against a systematic misfit, without what was already tried."""
    tried = set(tried)
    if "baseline_drift" in tried and "select" in tried:
        return ("; neither a linear baseline drift nor any law × profile of the selection removes it: the data "
                "may hold a feature the model lacks")
    if "select" in tried:
        return ", try --baseline-drift linear (every law × profile was already ranked)"
    if "baseline_drift" in tried:
        return ", try another --model/--profile (--select)"
    return ", try --baseline-drift linear or another --model/--profile (--select)"


def residual_diagnostics(residuals, alpha: float = ALPHA, data=None, raw_residuals=None,
                         tried=()) -> ResidualDiagnostics:
    """Runs test and lag-1 autocorrelation of residuals in time order (see module docstring).

    ``data`` and ``raw_residuals`` (data - model, unweighted): when every raw residual is below
    :data:`EXACT_RELATIVE` × max |data|, the fit is exact (noise-free data) and the tests,
    which would read round-off as a pattern, are skipped (``exact``, never ``systematic``).
    ``tried``: options already in use (``baseline_drift``, ``select``), left out of the advice.
    """
    r = np.asarray(residuals, dtype=float)
    r = r[np.isfinite(r)]
    if data is not None and raw_residuals is not None:
        d, e = np.asarray(data, float), np.asarray(raw_residuals, float)
        d, e = d[np.isfinite(d)], e[np.isfinite(e)]
        if d.size and e.size and float(np.max(np.abs(e))) <= EXACT_RELATIVE * float(np.max(np.abs(d))):
            return ResidualDiagnostics(n_points=int(r.size), n_positive=int((r > 0).sum()),
                                       n_negative=int((r < 0).sum()), runs=0, expected_runs=float("nan"),
                                       runs_z=float("nan"), runs_p=1.0, lag1_autocorrelation=float("nan"),
                                       lag1_p=1.0, durbin_watson=float("nan"), alpha=float(alpha), systematic=False,
                                       exact=True, tried=tuple(tried))
    n_all = int(r.size)
    signs = np.sign(r[r != 0])
    npos, nneg = int((signs > 0).sum()), int((signs < 0).sum())
    n = npos + nneg
    runs = int(1 + np.sum(signs[1:] != signs[:-1])) if n else 0
    if npos and nneg and n > 2:
        mu = 2.0 * npos * nneg / n + 1.0
        var = (mu - 1.0) * (mu - 2.0) / (n - 1.0)
        z = (runs - mu + 0.5) / math.sqrt(var) if var > 0 else 0.0
        p_runs = _phi(z)
    else:  # all residuals of one sign: as systematic as it gets
        mu, z, p_runs = float("nan"), float("-inf"), 0.0 if n > 2 else 1.0
    c = r - r.mean() if n_all else r
    ss = float(np.sum(c * c))
    if n_all > 2 and ss > 0:
        rho = float(np.sum(c[1:] * c[:-1]) / ss)
        p_rho = 1.0 - _phi(rho * math.sqrt(n_all))
        dw = float(np.sum(np.diff(r) ** 2) / float(np.sum(r * r)))
    else:
        rho, p_rho, dw = float("nan"), 1.0, float("nan")
    systematic = bool(n_all > 5 and (p_runs < alpha or p_rho < alpha))
    return ResidualDiagnostics(n_points=n_all, n_positive=npos, n_negative=nneg, runs=runs, expected_runs=mu,
                               runs_z=z, runs_p=float(p_runs), lag1_autocorrelation=rho, lag1_p=float(p_rho),
                               durbin_watson=dw, alpha=float(alpha), systematic=systematic, tried=tuple(tried))
