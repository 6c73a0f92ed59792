"""Section 9 (the scaling estimates, Eqs. 35-37) and Section 10 (hazard vs disc at equal parameters).

Section 9 prints one-digit estimates ("≈ 10 kPa", "≈ 1 µm", "≈ 1 pJ"): their printed precision
is one significant digit (``1e1``: ± 5 kPa; ``1``: ± 0.5). The inputs are the printed ones: a
typical total force of 1 µN, Table 1, Section 8's Y_s and Y_a, and a 1000 µm² disc for r0 (the
cell the paper compares shapes on, Fig. S1c; the supplement does not say which r0 it used).

Section 10: σ_back = 4 kPa, l_p = 4 µm, 1000 µm², default mesh; the hazard with its Eq. 31 motor,
the disc with σ_yy (Eq. 30). The U_s values are what ``optocell static --pattern hazard --area 1000
--lp 4 --sigma-back 4`` prints (``strain_energy_pJ``, ``disc_y_strain_energy_pJ``,
``strain_energy_ratio_to_disc_y``); the printed values are 0.29 / 0.24 pJ, 1.21 and 1.23.
"""

from __future__ import annotations

from .. import analytic, scaling
from ..params import Model
from ..patterns import disc, hazard
from ..static import solve_static
from ..system import build_system
from .base import DEFAULT_MESH, Figure, SectionResult
from .rows import Expect, judge

__all__ = ["section9", "section10", "section10_values"]

AREA_UM2, F_TOT_NN = 1000.0, 1000.0


def _eq37_pJ(sigma_kPa: float, r0: float, lp: float, model: Model) -> float:
    """Eq. 37, U_s ≈ π (σ h_c)² r0 / (2 Y_s l_p) [pJ] (the large-disc limit, Eq. 25)."""
    return analytic.strain_energy_large_pJ(r0, lp, sigma_kPa, model.cell, model.substrate)


def section9() -> SectionResult:
    m = Model(lp=None)  # Y from Y_s and Y_a in series (Section 8)
    est = scaling.section9(m, AREA_UM2, F_TOT_NN)
    r0, s35, lp36 = est["radius_um"], est["sigma_back_estimate_kPa"], est["lp_from_substrate_and_adhesion_um"]
    Y_for_1um = m.cell.plane_modulus / 1.0**2
    U37 = _eq37_pJ(s35, r0, lp36, m)
    U11 = analytic.strain_energy_pJ(r0, lp36, s35, m.cell, m.substrate)
    U37_printed = _eq37_pJ(10.0, r0, 1.0, m)
    rows = [
        judge("9", "σ_back, Eq. 35 (F_tot 1 µN, r0 of 1000 µm²) [kPa]", "1e1", s35,
              note=f"F_tot / (2π r0 h_c), r0 = {r0:.4g} µm; the paper: 'in very good agreement' with Table 2 (2.2-5.3 kPa)"),
        judge("9", "l_p, Eq. 36, Y from Y_s and Y_a in series [µm]", "1", lp36,
              Expect(deviation=f"Eq. 36 with Table 1 and Section 8's Y_s, Y_a gives {lp36:.2f} µm, not ≈ 1 µm; "
                               f"1 µm needs Y = {Y_for_1um:.3g} nN/µm³ = {Y_for_1um / m.Y_s:.0f} Y_s "
                               "(README 'Corrections', optocell.scaling)", expected="6.95"),
              note="Table 2's fitted l_p are 2.65-4.62 µm"),
        judge("9", "U_s, Eq. 37 with Eq. 35's σ and Eq. 36's l_p (series value) [pJ]", "1", U37,
              note=f"σ {s35:.3g} kPa, l_p {lp36:.3g} µm, r0 {r0:.4g} µm"),
        judge("9", "U_s, Eq. 37 with the printed σ ≈ 10 kPa and l_p ≈ 1 µm [pJ]", "1", U37_printed,
              Expect(deviation="with the inputs it prints, Eq. 37 gives ≈ 9 pJ; ≈ 1 pJ follows only with the "
                               "series l_p ≈ 7 µm (previous row)", expected="9.02")),
        judge("9", "U_s exact (Eq. 11) at Eq. 37's inputs (series l_p) [pJ]", None, U11,
              note=f"r0/l_p = {r0 / lp36:.3g} is not ≫ 1: the large-disc estimate overshoots by "
                   f"{100 * (U37 / U11 - 1):.0f} %"),
    ]
    return SectionResult("9", "Section 9: scaling estimates (Eqs. 35-37)", tuple(rows),
                         inputs={"area_um2": AREA_UM2, "total_force_nN": F_TOT_NN, "model": m.describe()})


def _solve10(area_um2: float, lp_um: float, sigma_kPa: float) -> tuple:
    """Static results of hazard (Eq. 31) and disc (σ_yy, Eq. 30) on the default mesh (cached systems)."""
    model = Model(lp=lp_um)
    res_h = solve_static(build_system(hazard(area_um2), model, "default", None), sigma_kPa)
    res_d = solve_static(build_system(disc(area_um2), model, "y", None), sigma_kPa)
    return res_h, res_d


def section10_values(area_um2: float = AREA_UM2, lp_um: float = 4.0, sigma_kPa: float = 4.0) -> dict:
    """U_s of hazard (Eq. 31) and disc (σ_yy, Eq. 30) on the default mesh, as ``optocell static``."""
    res_h, res_d = _solve10(area_um2, lp_um, sigma_kPa)
    B = scaling.effective_boundary(res_h.system.pattern.param("R_um"))["effective_boundary_ratio"]
    return {"hazard_pJ": res_h.strain_energy_pJ, "disc_y_pJ": res_d.strain_energy_pJ,
            "ratio": res_h.strain_energy_pJ / res_d.strain_energy_pJ, "boundary_ratio": B,
            "n_dofs": (res_h.system.n_dofs, res_d.system.n_dofs)}


def _figure10() -> Figure:
    def draw():
        from ..plot.common import new_figure
        from ..plot.static import traction_map

        axes = new_figure(1, 2, figsize=(11.0, 4.5), layout="constrained")[1]
        for ax, res, name in zip(axes, _solve10(AREA_UM2, 4.0, 4.0), ("hazard, Eq. 31", "disc, σ_yy (Eq. 30)")):
            traction_map(res, ax)
            ax.set_title(f"Section 10: traction, {name}")
            ax.set_xlabel("x [µm]")
            ax.set_ylabel("y [µm]")
            ax.set_aspect("equal")
        return axes

    return Figure("section10_traction.png", "Section 10: traction of hazard and disc", draw)


def section10() -> SectionResult:
    v = section10_values()
    mesh = f"{DEFAULT_MESH}; hazard {v['n_dofs'][0]}, disc {v['n_dofs'][1]} DOFs"
    why = ("optocell's value is mesh-converged (U_s hazard 0.3024 / 0.3026 / 0.3026 pJ at 2 / 0.7 / 0.5 µm, "
           "measured 2026-12-21); neither the hull outline (0.2988 pJ) nor another motor gives 0.29; the "
           "supplement's FEniCS mesh and region split are not published, so the difference stays unexplained")
    rows = [
        judge("10", "U_s hazard, σ_back 4 kPa, l_p 4 µm, 1000 µm² [pJ]", "0.29", v["hazard_pJ"],
              Expect(deviation=why, expected="0.3026"), mesh=mesh, figure="section10_traction.png"),
        judge("10", "U_s disc, motor σ_yy (Eq. 30) [pJ]", "0.24", v["disc_y_pJ"], mesh=mesh),
        judge("10", "U_s hazard / U_s disc", "1.21", v["ratio"], Expect(deviation=why, expected="1.250"), mesh=mesh),
        judge("10", "B_hazard / (2π r0), effective-boundary ratio", "1.23", v["boundary_ratio"],
              note="B = (3π/2 + 3) r0"),
        judge("10", "(U_s hazard / U_s disc) / (B_hazard / (2π r0))", None, v["ratio"] / v["boundary_ratio"],
              Expect(reference=1.0, reference_name="'this very minimal consideration could explain' (ratio 1)",
                     ref_tol=0.05),
              note="the paper's own pair gives 1.21/1.23 = 0.98; stated tolerance 5 %"),
    ]
    return SectionResult("10", "Section 10: adhesion geometry at equal parameters", tuple(rows), (_figure10(),),
                         inputs={"area_um2": AREA_UM2, "lp_um": 4.0, "sigma_back_kPa": 4.0, "mesh_size_um": None,
                                 "motor_hazard": "default (Eq. 31)", "motor_disc": "y (Eq. 30)"})

