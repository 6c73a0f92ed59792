"""``map fit --dynamic LAW --profile P``: the time-dependent model fitted to a stack (issue 18).

Which data, and why: every frame of the stack is first fitted as a map (l_p, the resolution
and the pattern shared, σ_back per frame: :func:`optocell.maps.fit.fit_maps`), so each frame's
stress uses every pixel of the map. Those σ(t) are turned into the model's own strain energy
U_s(t) = U_1 σ(t)² (Eq. 9 on the fitted pattern at the fitted l_p, U_1 the energy of 1 kPa;
error 2 U_1 σ δσ), and that curve goes through the very machinery of ``optocell fit``
(:func:`optocell.fit.photoactivation.fit_curve`: baseline σ_back, PA profile, statistics), on the
same system. So the outputs are those of ``fit`` and the curve is on the scale the fit's model
computes, not on the map-energy scale (½∫T·u of FTTC maps, which depends on the TFM's
resolution). Caveat: each frame's σ is the best static fit of that frame's traction shape; during
fast viscous transients the shape of the traction can differ from a static one.
"""

from __future__ import annotations

import logging

import numpy as np

from ..errors import InputError

log = logging.getLogger(__name__)

__all__ = ["fit_dynamic"]


def _motor_spec(result, mode_motor: str):
    p = result.params
    if mode_motor == "aic:free":
        return f"aic:{p['anisotropy_A']:.6g}"
    if mode_motor == "tensor:free":
        s = p["sigma_back_kPa"]
        return np.array([[p["stress_xx_kPa"], p["stress_xy_kPa"]], [p["stress_xy_kPa"], p["stress_yy_kPa"]]]) / s
    return "isotropic" if mode_motor == "isotropic" else mode_motor


def fit_dynamic(result, prep, maps, law: str, profile: str, pa_time_s=None) -> dict:
    """The ``dynamic`` block of map_fit.json (module docstring)."""
    from ..fit.data import curve_from_arrays
    from ..fit.photoactivation import build_trace, fit_curve
    from ..static import solve_static
    from ..system import build_system

    if maps.times_s is None:
        raise InputError("frame_interval: `dynamic` needs the frame times (a stack with times, or `frame_interval`)")
    lp = float(result.params.get("lp_um", prep.settings.lp_um))
    lp_err = result.errors.get("lp_um")
    sys0 = prep.system
    motor = _motor_spec(result, prep.settings.motor)
    model = sys0.model.with_lp(lp)
    system = build_system(sys0.pattern, model, motor, sys0.mesh.mesh_size_um)
    U1 = solve_static(system, 1.0).strain_energy_pJ
    sig = np.asarray(result.frames["sigma_back_kPa"], float)
    err = np.asarray(result.frames["sigma_back_kPa_err"], float)
    curve = curve_from_arrays(maps.times_s, U1 * sig**2, std_pJ=np.maximum(2 * U1 * np.abs(sig) * err, 1e-12),
                              pa_time_s=0.0 if pa_time_s is None else float(pa_time_s), source="map fit sigma_t")
    trace = build_trace(sys0.pattern, motor=system.ops.motor, mesh_size_um=sys0.mesh.mesh_size_um,
                        model=model)
    fit = fit_curve(curve, trace, law, profile, lp_um=lp, lp_stderr_um=lp_err, lp_source="map fit")
    out = fit.contract()
    out.update({"model": fit.law, "profile": fit.profile_name, "lp_um": lp,
                "curve": "U_s(t) = U_1 sigma_back(t)^2 of the per-frame map fits (Eq. 9, U_1 at 1 kPa)",
                "U_1_pJ_per_kPa2": float(U1), "statistics": fit.to_dict()["statistics"], "warnings": list(fit.warnings),
                "time_s": curve.time_s.tolist(), "strain_energy_pJ": curve.strain_energy_pJ.tolist()})
    return out
