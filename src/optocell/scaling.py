"""Scaling estimates of Section 9 and the effective-boundary argument of Section 10.

Section 9 (large-disc limit, Eqs. 35-37), evaluated with the model's parameters:

* σ_back ≈ F_tot / (2π r0 h_c) for a typical total force F_tot (1 µN);
* l_p = (E_c h_c / (Y (1-ν_c²)))^{1/2} with Y from the substrate and adhesion in series;
* U_s ≈ π (σ h_c)² r0 / (2 Y_s l_p).

The supplement quotes "≈ 10 kPa", "≈ 1 µm" and "≈ 1 pJ". With Table 1 and Section 8's Y_s, Y_a the
first comes out ≈ 9 kPa for a 1000 µm² cell, but l_p from Y_s and Y_a in series is ≈ 7 µm, not
≈ 1 µm (1 µm would need Y ≈ 13 nN/µm³, i.e. ~40× Y_s); this module reports what the formulas give.

Section 10: the hazard's "effective boundary" B = (3π/2 + 3) r0 against the disc circumference
2π r0 gives B/(2π r0) = 1.2275, to be compared with U_s^hazard / U_s^disc from the FE model.
"""

from __future__ import annotations

import math

from .params import DEFAULT_AREA_UM2, FJ_PER_PJ, Model

__all__ = ["section9", "effective_boundary"]


def section9(model: Model, area_um2: float = DEFAULT_AREA_UM2, total_force_nN: float = 1000.0, sigma_kPa: float | None = None) -> dict:
    r0 = math.sqrt(area_um2 / math.pi)
    h = model.cell.h_c
    sigma_est = total_force_nN / (2 * math.pi * r0 * h)
    Y_series = 1.0 / (1.0 / model.Y_s + 1.0 / model.adhesion.Y_a)
    lp_series = math.sqrt(model.cell.plane_modulus / Y_series)
    s = sigma_est if sigma_kPa is None else sigma_kPa
    lp = model.penetration_length
    U = math.pi * (s * h) ** 2 * r0 / (2 * model.Y_s * lp) / FJ_PER_PJ
    return {
        "radius_um": r0,
        "assumed_total_force_nN": total_force_nN,
        "sigma_back_estimate_kPa": sigma_est,
        "lp_from_substrate_and_adhesion_um": lp_series,
        "strain_energy_estimate_pJ": U,
        "strain_energy_estimate_inputs": {"sigma_kPa": s, "lp_um": lp},
        "supplement_quotes": {"sigma_back_kPa": 10.0, "lp_um": 1.0, "strain_energy_pJ": 1.0},
    }


def effective_boundary(R_um: float) -> dict:
    B = (1.5 * math.pi + 3.0) * R_um
    return {"effective_boundary_um": B, "disc_circumference_um": 2 * math.pi * R_um, "effective_boundary_ratio": B / (2 * math.pi * R_um)}


def static_comparison(system, result, sigma_back_kPa: float, mesh_size_um=None, mesh_grading=None) -> dict:
    """What ``optocell static`` adds to a solved pattern (keys of its summary):

    * isotropic disc: the closed form of Section 4 (:func:`optocell.analytic.strain_energy_pJ`)
      and the FE error against it (``analytic_strain_energy_pJ``, ``relative_error_vs_analytic``);
    * hazard: the effective boundary of Section 10 and U_s against the disc of the same cell
      area and parameters with the disc's default motor σ_yy (Eq. 30), solved on the same mesh
      options (``disc_y_strain_energy_pJ``, ``strain_energy_ratio_to_disc_y``).
    """
    from . import analytic

    pattern, model = system.pattern, system.model
    d: dict = {}
    if pattern.kind == "disc" and system.ops.motor.label == "isotropic":
        ua = analytic.strain_energy_pJ(pattern.param("R_um"), model.penetration_length, sigma_back_kPa,
                                       model.cell, model.substrate)
        d["analytic_strain_energy_pJ"] = ua
        d["relative_error_vs_analytic"] = (result.strain_energy_pJ - ua) / ua if ua else None
    if pattern.kind == "hazard":
        from .patterns import disc
        from .static import solve_static
        from .system import build_system

        d.update(effective_boundary(pattern.param("R_um")))
        ref = solve_static(build_system(disc(pattern.param("area_um2")), model, "y", mesh_size_um,
                                        mesh_grading=mesh_grading), sigma_back_kPa)
        d["disc_y_strain_energy_pJ"] = ref.strain_energy_pJ
        d["strain_energy_ratio_to_disc_y"] = result.strain_energy_pJ / ref.strain_energy_pJ
    return d
