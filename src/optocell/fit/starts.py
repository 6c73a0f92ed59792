"""Stage 1 of the PA fit: starting values from a quasi-static inversion of the data (no
forward model runs).

Quasi-statically σ_est(t) = sqrt(U(t)/U_unit) - σ_back (exact for the elastic model, since
σ_act acts along the same tensor as σ_back, Section 7; a lagged approximation for the
viscoelastic ones). Each profile is fitted to σ_est from several starts (the profile class's
``fit_guesses``), and the best distinct candidates are returned for polishing with the full
model. A profile whose cost is piecewise constant in its duration (``fit_scan_duration``, the
rectangular one) has that duration also scanned over the data times (σ0 in closed form).
"""

from __future__ import annotations

import logging
from typing import Optional

import numpy as np

from .parameters import Layout

log = logging.getLogger(__name__)

__all__ = ["proxy_starts", "stress_features"]


def proxy_starts(prob: Layout, n_polish: int, window: Optional[float]) -> list:
    """Stage 1: starts from the quasi-static stress estimate (no forward model).

    Quasi-statically U = unit (σb² + 2 σb σa r_ba + σa² r_aa) (global PA: r_ba = r_aa = 1, so
    σa = √(U/unit) - σb). When the PA stress has its own orientation or region the energy can
    first *fall* as σa grows (r_ba < 0): the inversion then has two branches, and the proxy
    is fitted in energy space from starts of both branches (and of the continuous path
    small → large → small root), so that it never depends on choosing one."""
    from scipy.optimize import least_squares

    fwd, spec, pa, U, s = prob.forward, prob.spec, prob.pa, prob.U, prob.s
    t = fwd.time_s
    sb0 = prob.sb0
    unit = np.where(fwd.unit_data > 0, fwd.unit_data, np.nan)
    if not np.all(np.isfinite(unit)):
        unit = np.full_like(U, float(np.nanmedian(unit)) if np.any(np.isfinite(unit)) else 1.0)
    r_ba, r_aa = fwd.pa_ratios()
    Ud = np.maximum(U - prob.beta0 * prob.tau, 0.0)
    disc = np.maximum((sb0 * r_ba) ** 2 - r_aa * (sb0 ** 2 - Ud / unit), 0.0)
    root = np.sqrt(disc)
    s_est = (root - sb0 * r_ba) / r_aa
    s_err = s / (2.0 * unit * np.maximum(root, 1e-6 * max(sb0, 1e-3)))
    tr = t - pa
    feat_mask = tr <= window if window is not None else np.ones_like(tr, bool)
    variants = [s_est]
    two_branches = r_ba < 0
    if two_branches:
        small = np.maximum((-root - sb0 * r_ba) / r_aa, 0.0)
        variants += [small, _continuous_branch(tr, Ud, small, s_est)]

        def proxy_resid(th):
            sa = spec.profile(th, pa).sample(t, fwd.dt_s)
            return (unit * (sb0**2 + 2 * sb0 * sa * r_ba + sa * sa * r_aa) - Ud) / s
    else:
        def proxy_resid(th):
            return (spec.profile(th, pa).sample(t, fwd.dt_s) - s_est) / s_err

    cands = []
    for v in variants:
        for g in spec.guesses(stress_features(tr[feat_mask], v[feat_mask], fwd.dt_s)):
            try:
                r = least_squares(proxy_resid, g, bounds=(spec.lower, spec.upper), x_scale=spec.scale, max_nfev=200)
                cands.append((float(r.cost), spec.clip(r.x)))
            except Exception as exc:  # pragma: no cover - defensive: a proxy start failing is not fatal
                log.debug("proxy start failed: %s", exc)
    if spec.cls.fit_scan_duration and not two_branches:
        cands += _rectangular_scan(prob, s_est, s_err, proxy_resid, window)
    cands.sort(key=lambda c: c[0])
    starts: list = []
    for _, th in cands:
        if all(np.max(np.abs(th - o) / spec.scale) > 0.05 for _, o in starts):
            starts.append(("data", th))
        if len(starts) >= max(int(n_polish), 1):
            break
    return starts


def _continuous_branch(tr, U, small, large) -> np.ndarray:
    """σa on the small root until the post-PA energy's first minimum, on the large root until
    its last minimum after the maximum, then small again (a single rise and fall through the
    energy minimum of a non-monotonic U(σa))."""
    out = small.copy()
    post = np.flatnonzero(tr >= 0)
    if post.size < 3:
        return out
    u = np.convolve(np.pad(U[post], 1, mode="edge"), np.ones(3) / 3.0, mode="valid")
    i_max = int(np.argmax(u))
    i1 = int(np.argmin(u[: i_max + 1]))
    i2 = i_max + int(np.argmin(u[i_max:]))
    out[post[i1]:post[i2] + 1] = large[post[i1]:post[i2] + 1]
    return out


def _rectangular_scan(prob: Layout, s_est, s_err, proxy_resid, window) -> list:
    """The proxy cost is piecewise constant in the duration: scan it over the data times
    (σ0 in closed form for each duration), so the edge lands in the right sampling interval."""
    fwd, spec, pa = prob.forward, prob.spec, prob.pa
    t = fwd.time_s
    w = 1.0 / s_err**2
    tp = t - pa
    lim = window if window is not None else np.inf
    offsets = fwd.dt_s * np.array([-0.5, -0.25, 0.0, 0.25, 0.5])
    base = tp[(tp > 0) & (tp <= lim)]
    durations = np.unique(np.clip((base[:, None] + offsets[None, :]).ravel(), spec.lower[1], spec.upper[1]))
    out = []
    for D in durations:
        ind = spec.profile(np.array([1.0, float(D)]), pa).sample(t, fwd.dt_s)
        den = float(np.sum(w * ind * ind))
        if den <= 0:
            continue
        s0 = float(np.clip(np.sum(w * ind * s_est) / den, spec.lower[0], spec.upper[0]))
        th = spec.clip(np.array([s0, D]))
        out.append((0.5 * float(np.sum(proxy_resid(th) ** 2)), th))
    return out




def stress_features(t_rel: np.ndarray, s: np.ndarray, dt: float) -> dict:
    """Peak, half-rise, half-fall times of an estimated σ_act (times from onset)."""
    post = t_rel >= 0
    tp, sp = t_rel[post], np.nan_to_num(s[post], nan=0.0, posinf=0.0, neginf=0.0)
    if tp.size == 0:
        return {"peak": 1e-3, "t_up": 0.0, "t_peak": 0.0, "t_down": dt, "t_end": 2 * dt, "dt": max(dt, 1e-3), "span": 1.0}
    if sp.size >= 3:  # light smoothing against noise
        ss = np.convolve(np.pad(sp, 1, mode="edge"), np.ones(3) / 3.0, mode="valid")
    else:
        ss = sp
    i = int(np.argmax(ss))
    P = float(max(ss[i], 1e-3))
    half = ss >= 0.5 * P
    half[i] = True
    i_up = int(np.flatnonzero(half)[0])
    after = np.flatnonzero(half[i:])
    i_dn = i + int(after[-1])
    tenth = np.flatnonzero(ss[i:] >= 0.1 * P)
    i_end = i + int(tenth[-1]) if tenth.size else i_dn
    T = float(tp[-1]) if tp.size else 1.0
    return {"peak": P, "t_up": float(tp[i_up]), "t_peak": float(tp[i]), "t_down": float(tp[i_dn]),
            "t_end": float(max(tp[i_end], tp[i_dn] + dt)), "dt": max(dt, 1e-3), "span": T}
