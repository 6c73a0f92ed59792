"""Baseline fit (supplement Section 8, Table 2): σ_back from the pre-PA frames; l_p given or
fitted from a substrate-displacement decay profile.

Background stress. The strain energy is quadratic in the motor stress, and with σ_act = 0 the
whole history scales with σ_back: U_s(t) = σ_back² · U_unit(t), where U_unit is the model energy
for σ_back = 1 kPa (constant for the solids, which start from static equilibrium; time
dependent for fluids started from rest). The weighted least-squares fit of the pre-PA frames is
therefore closed form: with w_i = 1/s_i²,

    σ_back² = Σ w_i U_i U_unit,i / Σ w_i U_unit,i²,

and its standard error follows from the residual scatter (delta method for the square root).

Force penetration length. The energy level alone cannot fix both l_p and σ_back (any l_p
gives the measured level with a suitable σ_back), so l_p must be given, or fitted from the
*shape* of a measured displacement decay profile (Fig. S1a-b; CSV with ``distance_um`` from
the cell edge and ``displacement_um``). For the disc the model profile is the analytic Eq. 10
inside the cell, |u|(d) = A · I1((r0 - d)/l_p) / I1(r0/l_p) (r = r0 - d), evaluated with
``scipy.special.ive``; for other shapes the exponential decay A · exp(-d/l_p) used for the
dotted lines of Fig. S1a. The amplitude A is a nuisance parameter (it depends on σ_back and
Y/Y_s); only the decay length is used.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from ..errors import InputError
from . import stats

__all__ = ["DISTANCE", "DISPLACEMENT", "DecayFit", "decay_model", "read_decay_profile", "fit_lp_from_decay",
           "BaselineFit", "fit_sigma_back", "fit_baseline"]

log = logging.getLogger(__name__)

DISTANCE = "distance_um"
DISPLACEMENT = "displacement_um"


# --------------------------------------------------------------------------- decay profile
@dataclass(frozen=True)
class DecayFit:
    """Fit of a displacement decay profile: l_p and the nuisance amplitude."""

    lp_um: float
    lp_stderr_um: float
    amplitude_um: float
    amplitude_stderr_um: float
    method: str  #: "bessel" (disc, Eq. 10) or "exponential"
    radius_um: Optional[float]
    n_points: int
    rss_um2: float
    distance_um: np.ndarray = field(repr=False, default=None)
    displacement_um: np.ndarray = field(repr=False, default=None)
    warnings: tuple = ()

    def model_um(self, distance_um) -> np.ndarray:
        return decay_model(np.asarray(distance_um, float), self.amplitude_um, self.lp_um, self.method, self.radius_um)

    def to_dict(self) -> dict:
        return {"lp_um": self.lp_um, "lp_stderr_um": self.lp_stderr_um, "amplitude_um": self.amplitude_um,
                "amplitude_stderr_um": self.amplitude_stderr_um, "method": self.method, "radius_um": self.radius_um,
                "n_points": self.n_points, "rss_um2": self.rss_um2, "warnings": list(self.warnings)}


def decay_model(d: np.ndarray, amplitude: float, lp: float, method, radius_um: Optional[float] = None) -> np.ndarray:
    """|u|(d) of the decay profile (see module docstring); ``method`` may also be a shape
    ``f(d_um, lp_um)`` (any amplitude)."""
    if callable(method):
        return amplitude * np.asarray(method(d, lp), dtype=float)
    if method == "bessel":
        from ..analytic import decay_shape

        return amplitude * decay_shape(d, float(radius_um), lp)
    return amplitude * np.exp(-d / lp)


def read_decay_profile(path) -> tuple[np.ndarray, np.ndarray]:
    """Read ``distance_um, displacement_um`` (any delimiter, see :mod:`.table`; further columns,
    e.g. those ``optocell analyze decay`` writes, are ignored); |displacement| is used."""
    from .table import parse_number, read_raw_table

    try:
        t = read_raw_table(path)
    except InputError as exc:
        raise InputError(f"decay: {exc}") from None
    low = [h.strip().lower() for h in t.header]
    missing = [c for c in (DISTANCE, DISPLACEMENT) if c.lower() not in low]
    if missing:
        raise InputError(f"{missing[0]}: required column(s) {', '.join(missing)} missing in the decay profile "
                         f"{t.source}; columns found: {', '.join(t.header)}")
    out = []
    for c in (DISTANCE, DISPLACEMENT):
        j = low.index(c.lower())
        vals = []
        for r, line in zip(t.rows, t.lines):
            v = parse_number(r[j], t.decimal_comma)
            if v is None or math.isinf(v):
                raise InputError(f"{c}: line {line} of {t.name} is not a finite number: {r[j]!r}")
            vals.append(v)
        out.append(np.array(vals))
    d, u = out
    keep = np.isfinite(d) & np.isfinite(u)
    if (~keep).any():
        log.warning("decay profile: dropped %d row(s) with NaN", int((~keep).sum()))
    return d[keep], u[keep]


def lp_decay_fit(values, decay=None) -> DecayFit:
    """The l_p fit of a run's displacement decay profile: ``decay`` (a ``(distance_um,
    displacement_um)`` pair) or else the file ``values["decay"]``; a disc (``values["pattern"]``)
    uses the Bessel profile with the radius of its area ``values["area"]`` [µm²]. What
    :func:`optocell.specs.lp.resolve_lp` calls for a decay profile."""
    if decay is None:
        decay = read_decay_profile(values["decay"])
    pattern = values["pattern"]
    radius = math.sqrt(float(values["area"]) / math.pi) if pattern == "disc" else None
    return fit_lp_from_decay(decay[0], decay[1], pattern=pattern, radius_um=radius)


def _decay_points(d, u, sigma, method, radius_um):
    """The points a decay fit uses → ``(d, u, weights or None, warnings)``: inside the cell
    (d ≥ 0), for the Bessel profile up to the disc centre; at least 3 and not all zero."""
    w = None if sigma is None else 1.0 / np.asarray(sigma, dtype=float).ravel()
    warnings = []
    if not np.all(np.isfinite(d)) or not np.all(np.isfinite(u)):
        raise InputError(f"{DISTANCE}/{DISPLACEMENT}: values must be finite")
    outside = d < 0
    if outside.any():
        # `optocell analyze decay` writes signed distances (< 0 outside the cell); the model
        # profile (Eq. 10) holds inside the cell only, as in analysis.decay.fit_model_lp
        warnings.append(f"{int(outside.sum())} point(s) outside the cell (distance_um < 0) not used for l_p")
        d, u = d[~outside], u[~outside]
        w = None if w is None else w[~outside]
    if method == "bessel":
        if radius_um is None or not radius_um > 0:
            raise InputError("radius_um: the disc radius (> 0 µm) is needed for the Bessel decay profile")
        inside = d <= radius_um
        if (~inside).any():
            warnings.append(f"{int((~inside).sum())} point(s) beyond the disc centre (d > r0 = {radius_um:.3g} µm) ignored")
            d, u = d[inside], u[inside]
            w = None if w is None else w[inside]
    if d.size < 3:
        raise InputError(f"decay: need ≥ 3 points of ({DISTANCE}, {DISPLACEMENT}), got {d.size}")
    if not np.any(u > 0):
        raise InputError(f"{DISPLACEMENT}: all zero; no decay to fit")
    return d, u, w, warnings


def fit_lp_from_decay(distance_um, displacement_um, pattern: str = "disc", radius_um: Optional[float] = None,
                      method=None, sigma=None, lp_bounds_um: Optional[tuple] = None) -> DecayFit:
    """Fit l_p to a displacement decay profile (Fig. S1a-b): the one l_p fitter.

    ``method`` defaults to ``"bessel"`` (Eq. 10) for a disc (``radius_um`` required) and to
    ``"exponential"`` otherwise; it may also be a shape ``f(d_um, lp_um)`` (``analyze decay``'s
    model profiles). Points beyond the disc centre (d > r0) are dropped. ``sigma``: per-point
    uncertainties (relative weights); ``lp_bounds_um``: the allowed l_p range.
    """
    from scipy.optimize import least_squares

    d = np.asarray(distance_um, dtype=float).ravel()
    u = np.abs(np.asarray(displacement_um, dtype=float).ravel())
    if d.shape != u.shape:
        raise InputError(f"{DISPLACEMENT}: must be as long as {DISTANCE}")
    if method is None:
        method = "bessel" if pattern == "disc" else "exponential"
    if not callable(method) and method not in ("bessel", "exponential"):
        raise InputError(f"decay method: {method!r}; choose bessel or exponential")
    d, u, w, warnings = _decay_points(d, u, sigma, method, radius_um)
    order = np.argsort(d)
    d, u = d[order], u[order]
    w = np.ones_like(d) if w is None else w[order]
    # start: log-linear fit of the exponential to the positive points
    pos = u > 0
    span = float(d.max() - d.min())
    if span <= 0:
        raise InputError(f"{DISTANCE}: all points at the same distance; no decay to fit")
    lp0 = span / 3.0
    if pos.sum() >= 2:
        slope = np.polyfit(d[pos], np.log(u[pos]), 1)[0]
        if slope < 0:
            lp0 = -1.0 / slope
    lp_lo, lp_hi = (1e-4 * span, 50.0 * max(span, radius_um or 0.0)) if lp_bounds_um is None else lp_bounds_um
    lp0 = float(np.clip(lp0, max(1e-3 * span, lp_lo), lp_hi / 2))
    a0 = float(u.max())

    def resid(p):
        return w * (decay_model(d, p[0], p[1], method, radius_um) - u)

    best = None
    for lp_start in (lp0, lp0 / 3.0, lp0 * 3.0):
        lp_start = float(np.clip(lp_start, max(1e-3 * span, lp_lo), lp_hi / 2))
        r = least_squares(resid, [a0, lp_start], bounds=([0.0, lp_lo], [np.inf, lp_hi]), x_scale=[a0, lp0])
        if best is None or r.cost < best.cost:
            best = r
    n = d.size
    rss = float(2.0 * best.cost)
    s2 = rss / (n - 2) if n > 2 else float("nan")
    cov, _ = stats.covariance(best.jac, s2)
    se = np.sqrt(np.diag(cov))
    warnings += stats.identifiability(["amplitude_um", "lp_um"], best.x, [0.0, lp_lo], [np.inf, lp_hi], se)
    for w in warnings:
        log.warning("decay fit: %s", w)
    return DecayFit(lp_um=float(best.x[1]), lp_stderr_um=float(se[1]), amplitude_um=float(best.x[0]),
                    amplitude_stderr_um=float(se[0]), method=method if isinstance(method, str) else "model", radius_um=radius_um, n_points=n, rss_um2=rss,
                    distance_um=d, displacement_um=u, warnings=tuple(warnings))


# --------------------------------------------------------------------------- background stress
@dataclass(frozen=True)
class BaselineFit:
    """σ_back from the pre-PA frames (and the l_p used)."""

    sigma_back_kPa: float
    sigma_back_stderr_kPa: float
    lp_um: Optional[float]
    lp_stderr_um: Optional[float]
    lp_source: str
    unit_energy_pJ: float  #: model U_s for σ_back = 1 kPa, mean over the pre-PA frames [pJ/kPa²]
    n_pre: int
    rss: float  #: weighted RSS of the pre-PA frames
    chi2_red: float
    law: Optional[str] = None
    decay: Optional[DecayFit] = None
    warnings: tuple = ()
    drift: Optional[object] = None  #: a :class:`~optocell.fit.drift.Drift` from the pre-PA frames, or None

    def to_dict(self) -> dict:
        return {
            "drift": None if self.drift is None else self.drift.to_dict(),
            "sigma_back_kPa": self.sigma_back_kPa, "sigma_back_stderr_kPa": self.sigma_back_stderr_kPa,
            "lp_um": self.lp_um, "lp_stderr_um": self.lp_stderr_um, "lp_source": self.lp_source,
            "unit_energy_pJ_per_kPa2": self.unit_energy_pJ, "n_pre_pa_points": self.n_pre,
            "rss": self.rss, "chi2_red": self.chi2_red, "model": self.law,
            "decay": None if self.decay is None else self.decay.to_dict(), "warnings": list(self.warnings),
        }


def fit_sigma_back(energy_pJ, unit_pJ, sigma_pJ=None) -> tuple[float, float, float, float]:
    """Closed-form σ_back from pre-PA energies and the model's unit energy U_unit (σ_back = 1 kPa).

    Returns ``(sigma_back_kPa, stderr_kPa, rss_weighted, chi2_red)``.
    """
    U = np.asarray(energy_pJ, float)
    Uu = np.broadcast_to(np.asarray(unit_pJ, float), U.shape)
    w = np.ones_like(U) if sigma_pJ is None else 1.0 / np.asarray(sigma_pJ, float) ** 2
    den = float(np.sum(w * Uu * Uu))
    if not den > 0:
        raise InputError("model: the model's baseline energy is zero before PA; it cannot fit a background stress")
    s = float(np.sum(w * U * Uu)) / den
    if not s > 0:
        raise InputError("strain_energy_pJ: the pre-PA energies are all zero; no background stress to fit")
    r = np.sqrt(w) * (s * Uu - U)
    n = U.size
    rss = float(np.sum(r * r))
    chi2 = rss / (n - 1) if n > 1 else float("nan")
    se_s = math.sqrt(chi2 / den) if n > 1 else float("nan")
    sb = math.sqrt(s)
    return sb, se_s / (2.0 * sb), rss, chi2


def fit_baseline(curve, forward, lp_um: Optional[float] = None, lp_stderr_um: Optional[float] = None,
                 lp_source: str = "given", decay: Optional[DecayFit] = None, drift: str = "none") -> BaselineFit:
    """σ_back of ``curve`` from its pre-PA frames with the forward model ``forward``
    (a :class:`~optocell.fit.forward.Forward`, which holds U_unit on the data times);
    ``drift="linear"``: σ_back² and a linear drift of U_s fitted together (:mod:`.drift`)."""
    from .drift import Drift, check_drift, fit_level_and_drift

    pre = curve.pre
    unit = forward.unit_data[pre]
    sig = None if curve.sigma_pJ is None else curve.sigma_pJ[pre]
    dr = None
    if check_drift(drift) == "linear":
        tau = curve.time_s[pre] - curve.pa_time_s
        sb, se, beta, beta_se, rss, chi2 = fit_level_and_drift(curve.strain_energy_pJ[pre], unit, tau, sig)
        dr = Drift(beta, beta_se, float(curve.pa_time_s), stage="baseline")
    else:
        sb, se, rss, chi2 = fit_sigma_back(curve.strain_energy_pJ[pre], unit, sig)
    warns = []
    if np.ptp(unit) > 1e-6 * abs(float(np.mean(unit))):
        warns.append(f"model {forward.law}: baseline energy not steady before PA (starts from rest); "
                     "sigma_back fitted to the transient")
    for w in warns:
        log.info("baseline: %s", w)
    log.info("baseline (%s): sigma_back = %.4g ± %.2g kPa from %d frames", forward.law, sb, se, int(pre.sum()))
    return BaselineFit(sigma_back_kPa=sb, sigma_back_stderr_kPa=se, lp_um=lp_um, lp_stderr_um=lp_stderr_um,
                       lp_source=lp_source, unit_energy_pJ=float(np.mean(unit)), n_pre=int(pre.sum()), rss=rss,
                       chi2_red=chi2, law=forward.law, decay=decay, warnings=tuple(warns), drift=dr)
