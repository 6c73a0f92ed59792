"""Shared helpers for the fit tests (no tests here).

``toy_trace`` is a one-mode stand-in for ``optocell.timecourse.energy_trace`` with the same
call signature: U(t) = c · x(t)², with

* elastic:       x = σ_back + σ_act(t)
* kelvin-voigt:  τ x' + x = σ_back + σ_act(t), x(t_start) = σ_back + σ_act(t_start) (static equilibrium)
* maxwell:       one Maxwell layer on an elastic foundation, x = σ + p with
                 (1 + a) p' + p/τ = -a σ', p(t_start) = -σ(t_start) (from rest: x = 0)

discretised with backward Euler on the given grid (like the paper's listing).
``real_trace`` builds the real model when ``optocell.timecourse`` exists.
"""

from __future__ import annotations

import importlib.util

import numpy as np
from scipy.signal import lfilter

TOY_C = 0.1  # pJ per kPa²
TOY_TAU = 10.0  # s
TOY_A = 0.5


def toy_trace(law, t_grid_s, sigma_back_kPa, sigma_act_kPa, c=TOY_C, tau=TOY_TAU, a=TOY_A):
    t = np.asarray(t_grid_s, float)
    sig = float(sigma_back_kPa) + np.asarray(sigma_act_kPa, float)
    dt = (t[-1] - t[0]) / (t.size - 1)
    if law == "elastic":
        x = sig
    elif law == "kelvin-voigt":
        al = dt / (tau + dt)
        # x_k = (1-al) x_{k-1} + al σ_k, x_0 = σ_0
        x, _ = lfilter([al], [1.0, -(1.0 - al)], sig[1:], zi=[(1.0 - al) * sig[0]])
        x = np.concatenate([[sig[0]], x])
    elif law == "maxwell":
        g = (1.0 + a) / dt + 1.0 / tau
        ds = np.diff(sig)
        # p_k = ((1+a)/dt p_{k-1} - a/dt Δσ_k) / g
        p, _ = lfilter([-(a / dt) / g], [1.0, -((1.0 + a) / dt) / g], ds, zi=[((1.0 + a) / dt) / g * (-sig[0])])
        p = np.concatenate([[-sig[0]], p])
        x = sig + p
    else:
        raise ValueError(law)
    return c * x * x


def have_real_model() -> bool:
    try:
        return importlib.util.find_spec("optocell.timecourse") is not None
    except Exception:
        return False


def real_trace(mesh_size_um=2.0, area_um2=500.0, lp_um=2.65, motor="y", pattern="disc"):
    from optocell.fit.forward import build_trace

    return build_trace(pattern, area_um2, lp_um, motor, mesh_size_um=mesh_size_um)


def synthetic_curve(trace, law, profile, sigma_back, t_first=-100.0, t_last=900.0, every=10.0, dt=0.25,
                    noise=0.02, seed=0, pa_time_s=0.0, with_std=True):
    """Energy curve simulated on a fine grid (dt) and sampled every ``every`` s with relative noise."""
    from optocell.fit.data import curve_from_arrays

    n = int(round((t_last - t_first) / dt)) + 1
    tg = np.linspace(t_first, t_last, n)
    U = np.asarray(trace(law, tg, sigma_back, profile.sample(tg, dt)), float)
    ts = np.arange(t_first, t_last + 1e-9, every)
    Us = np.interp(ts, tg, U)
    rng = np.random.default_rng(seed)
    Un = Us * (1.0 + noise * rng.standard_normal(ts.size))
    std = noise * Us if with_std else None
    return curve_from_arrays(ts, Un, sem_pJ=std, pa_time_s=pa_time_s), Us
