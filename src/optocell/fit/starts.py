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


#: proxy starts by content of their inputs (a selection's laws often share them exactly)
_CACHE: dict = {}
_CACHE_SIZE = 64


def proxy_starts(prob: Layout, n_polish: int, window: Optional[float]) -> list:
    """Stage 1: starts from the quasi-static stress estimate (no forward model).

    Quasi-statically U = unit (σb² + 2 σb σa r_ba + σa² r_aa) (global PA: r_ba = r_aa = 1, so
    σa = √(U/unit) - σb). When the PA stress has its own orientation or region the energy can
    first *fall* as σa grows (r_ba < 0): the inversion then has two branches, and the proxy
    is fitted in energy space from starts of both branches (and of the continuous path
    small → large → small root), so that it never depends on choosing one.

    The inputs (σ_back, U_unit, the drift's start) are rounded to 12 significant digits, and
    the starts are kept by the content of all inputs: the elastic and Kelvin-Voigt fits of a
    selection (the same static baseline, equal to the last digits) then share one stage 1, and
    a fit gives the same starts alone or inside a selection."""
    fwd, spec = prob.forward, prob.spec
    sb0, beta0 = _round(prob.sb0), _round(prob.beta0)
    unit = np.where(fwd.unit_data > 0, fwd.unit_data, np.nan)
    if not np.all(np.isfinite(unit)):
        unit = np.full_like(prob.U, float(np.nanmedian(unit)) if np.any(np.isfinite(unit)) else 1.0)
    unit = _round(unit)
    r_ba, r_aa = (_round(r) for r in fwd.pa_ratios())
    key_parts = (spec.name, spec.offsets, window, int(n_polish), prob.pa, fwd.dt_s, sb0, beta0, r_ba, r_aa)
    key = repr(key_parts).encode() + b"".join(np.ascontiguousarray(a, float).tobytes()
                                              for a in (fwd.time_s, prob.U, prob.s, unit))
    hit = _CACHE.get(key)
    if hit is None:
        proxy_spec = type(spec)(spec.cls, float(fwd.time_s[-1] - prob.pa), fwd.dt_s, sb0, spec.offsets)
        hit = _fit_proxy(prob, proxy_spec, sb0, beta0, unit, r_ba, r_aa, n_polish, window)
        if len(_CACHE) >= _CACHE_SIZE:
            _CACHE.clear()
        _CACHE[key] = hit
    return [(label, th.copy()) for label, th in hit]


def _round(x, digits: int = 12):
    """x rounded to ``digits`` significant decimal digits (arrays elementwise; 0 stays 0)."""
    a = np.asarray(x, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.where((a != 0) & np.isfinite(a), np.floor(np.log10(np.abs(a))), 0.0)
    out = np.round(a / 10.0 ** e, digits - 1) * 10.0 ** e
    out = np.where(np.isfinite(a), out, a)
    return float(out) if np.ndim(x) == 0 else out


def _fit_proxy(prob: Layout, spec, sb0, beta0, unit, r_ba, r_aa, n_polish: int, window) -> list:
    """The proxy fits of :func:`proxy_starts` from every guess; the best distinct candidates."""
    from scipy.optimize import least_squares

    fwd, pa, U, s = prob.forward, prob.pa, prob.U, prob.s
    t, dt = fwd.time_s, fwd.dt_s
    Ud = np.maximum(U - beta0 * prob.tau, 0.0)
    root = np.sqrt(np.maximum((sb0 * r_ba) ** 2 - r_aa * (sb0 ** 2 - Ud / unit), 0.0))
    s_est = (root - sb0 * r_ba) / r_aa
    s_err = s / (2.0 * unit * np.maximum(root, 1e-6 * max(sb0, 1e-3)))
    tr = t - pa
    feat_mask = tr <= window if window is not None else np.ones_like(tr, bool)
    variants = [s_est]
    two_branches = r_ba < 0
    if two_branches:
        small = np.maximum((-root - sb0 * r_ba) / r_aa, 0.0)
        variants += [small, _continuous_branch(tr, Ud, small, s_est)]

        def resid_rows(TH):  # (k, n): the proxy residuals of k parameter rows
            sa = spec.sample_batch(TH, pa, t, dt)
            return (unit * (sb0**2 + 2 * sb0 * sa * r_ba + sa * sa * r_aa) - Ud) / s
    else:
        def resid_rows(TH):
            return (spec.sample_batch(TH, pa, t, dt) - s_est) / s_err

    def proxy_resid(th):
        return resid_rows(np.asarray(th, float)[None, :])[0]

    def jac(th):
        return _batch_jacobian(resid_rows, np.asarray(th, float), spec.lower, spec.upper)

    cands = []
    for v in variants:
        for g in spec.guesses(stress_features(tr[feat_mask], v[feat_mask], dt)):
            try:
                r = least_squares(proxy_resid, g, jac=jac, bounds=(spec.lower, spec.upper), x_scale=spec.scale,
                                  max_nfev=200)
                cands.append((float(r.cost), spec.clip(r.x)))
            except Exception as exc:  # pragma: no cover - defensive: a proxy start failing is not fatal
                log.debug("proxy start failed: %s", exc)
    if spec.cls.fit_scan_duration and not two_branches:
        cands += _rectangular_scan(prob, spec, s_est, s_err, resid_rows, window)
    return _distinct(cands, spec.scale, n_polish)


def _batch_jacobian(resid_rows, th: np.ndarray, lower, upper) -> np.ndarray:
    """Forward differences of the proxy residuals, all columns in one vectorised evaluation
    (steps √eps · max(1, |θ_i|), as scipy's "2-point", away from the nearer bound)."""
    h = np.sqrt(np.finfo(float).eps) * np.maximum(1.0, np.abs(th))
    h = np.where(th + h > upper, -h, h)
    TH = np.repeat(th[None, :], th.size + 1, axis=0)
    TH[1:][np.diag_indices(th.size)] += h
    R = resid_rows(TH)
    steps = TH[1:].diagonal() - th  # the steps as represented
    return ((R[1:] - R[0]) / steps[:, None]).T


def _distinct(cands: list, scale, n_polish: int) -> list:
    """The best candidates, at least 5 % of a scale apart, at most ``n_polish`` (≥ 1)."""
    cands.sort(key=lambda c: c[0])
    starts: list = []
    for _, th in cands:
        if all(np.max(np.abs(th - o) / scale) > 0.05 for _, o in starts):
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


def _rectangular_scan(prob: Layout, spec, s_est, s_err, resid_rows, window) -> list:
    """The proxy cost is piecewise constant in the duration: scan it over the data times
    (σ0 in closed form for each duration, all durations in one vectorised evaluation), so the
    edge lands in the right sampling interval."""
    fwd, pa = prob.forward, prob.pa
    t = fwd.time_s
    w = 1.0 / s_err**2
    tp = t - pa
    lim = window if window is not None else np.inf
    offsets = fwd.dt_s * np.array([-0.5, -0.25, 0.0, 0.25, 0.5])
    base = tp[(tp > 0) & (tp <= lim)]
    durations = np.unique(np.clip((base[:, None] + offsets[None, :]).ravel(), spec.lower[1], spec.upper[1]))
    if not durations.size:
        return []
    ind = spec.sample_batch(np.column_stack([np.ones_like(durations), durations]), pa, t, fwd.dt_s)
    den = np.sum(w * ind * ind, axis=1)
    ok = den > 0
    s0 = np.clip(np.sum(w * ind * s_est, axis=1)[ok] / den[ok], spec.lower[0], spec.upper[0])
    TH = spec.clip(np.column_stack([s0, durations[ok]]))
    cost = 0.5 * np.sum(resid_rows(TH) ** 2, axis=1)
    return [(float(c), th) for c, th in zip(cost, TH)]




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
