"""Baseline drift: a linear trend of the measured strain energy in time.

Real TFM baselines drift (bleaching, focus, slow cell adaptation): the energy before PA falls
or rises slowly and ends away from its start after PA. With ``--baseline-drift linear`` the
model energy becomes

    U(t) = U_model(t; σ_back, PA parameters) + β (t - t_PA)

with the slope β [pJ/s] fitted *jointly* with the PA parameters. β enters the residuals linearly
with a constant column, so it is eliminated by variable projection: for fixed (σ_back, PA
parameters) the best β is a one-column linear least squares, and the nonlinear search runs
without it (:func:`optocell.fit.solver.polish`); the result is the joint minimum, and the reported
errors come from the full Jacobian (all parameters, β's column exact). The reference time is the PA onset, so σ_back is the
background stress at PA onset and the drift is zero there. The baseline stage (pre-PA frames)
fits σ_back² and β together by weighted linear least squares, which gives the starting value
of β; the reported β and its standard error come from the joint fit's covariance.

``none`` (the default) keeps the paper's model (no trend).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
import numpy as np

from ..errors import InputError, canonical_choice

DRIFT_MODELS = ("none", "linear")


def check_drift(name) -> str:
    return "none" if name is None else canonical_choice(name, "baseline_drift", DRIFT_MODELS)


@dataclass(frozen=True)
class Drift:
    """A fitted linear drift of U_s [pJ/s] about ``reference_time_s``."""

    slope_pJ_per_s: float
    stderr_pJ_per_s: float
    reference_time_s: float
    stage: str = "joint"  #: "baseline" (pre-PA frames only) or "joint" (with the PA parameters)

    def at(self, t_s) -> np.ndarray:
        return self.slope_pJ_per_s * (np.asarray(t_s, float) - self.reference_time_s)

    def to_dict(self) -> dict:
        se = self.stderr_pJ_per_s
        z = self.slope_pJ_per_s / se if se and math.isfinite(se) and se > 0 else None
        return {"model": "linear", "slope_pJ_per_s": self.slope_pJ_per_s,
                "stderr_pJ_per_s": se if math.isfinite(se) else None,
                "slope_pJ_per_min": 60.0 * self.slope_pJ_per_s,
                "stderr_pJ_per_min": 60.0 * se if math.isfinite(se) else None,
                "z": z, "reference_time_s": self.reference_time_s, "stage": self.stage}


def fit_level_and_drift(energy_pJ, unit_pJ, tau_s, sigma_pJ=None) -> tuple[float, float, float, float, float, float]:
    """Weighted LS of U = s · U_unit + β τ (s = σ_back²) on the pre-PA frames.

    Returns ``(sigma_back_kPa, stderr_kPa, beta_pJ_per_s, beta_stderr, rss_weighted, chi2_red)``.
    """
    U = np.asarray(energy_pJ, float)
    Uu = np.broadcast_to(np.asarray(unit_pJ, float), U.shape)
    tau = np.asarray(tau_s, float)
    w = np.ones_like(U) if sigma_pJ is None else 1.0 / np.asarray(sigma_pJ, float) ** 2
    sw = np.sqrt(w)
    A = np.column_stack([Uu, tau]) * sw[:, None]
    if U.size < 3:
        raise InputError("baseline_drift: a linear drift needs ≥ 3 frames before PA")
    coef, *_ = np.linalg.lstsq(A, U * sw, rcond=None)
    s, beta = float(coef[0]), float(coef[1])
    if not s > 0:
        raise InputError("strain_energy_pJ: the pre-PA energies give no positive background level with a linear "
                         "drift; check the data or use `baseline_drift` none")
    r = A @ coef - U * sw
    n = U.size
    rss = float(r @ r)
    chi2 = rss / (n - 2) if n > 2 else float("nan")
    try:
        cov = np.linalg.inv(A.T @ A) * chi2
    except np.linalg.LinAlgError:
        cov = np.full((2, 2), np.inf)
    sb = math.sqrt(s)
    se_s = math.sqrt(max(cov[0, 0], 0.0))
    return sb, se_s / (2.0 * sb), beta, math.sqrt(max(cov[1, 1], 0.0)), rss, chi2


def slope_scale(energy_pJ, time_s) -> float:
    """A natural scale of β [pJ/s] (the optimizer's x_scale): 10 % of the energy per data span."""
    U = np.asarray(energy_pJ, float)
    span = float(np.ptp(np.asarray(time_s, float))) or 1.0
    return max(0.1 * float(np.max(np.abs(U))), 1e-12) / span


__all__ = ["DRIFT_MODELS", "Drift", "check_drift", "fit_level_and_drift", "slope_scale"]
