"""Section 4 (and Fig. 2a of Section 5): the isotropic contractile disc, closed forms beside FE.

The example of the supplement (Section 10, listing of Section 11): σ0 = 4 kPa, l_p = 4 µm, a
1000 µm² disc, Table 1 otherwise. The paper prints formulas here, no numbers: the closed forms
are ``computed`` rows checked by an independent route (quadrature of the defining integral, the
FE solution), the asymptotes are checked as the limits the paper states.
"""

from __future__ import annotations

import math

import numpy as np

from .. import analytic
from ..params import Model
from ..patterns import disc
from ..static import solve_static
from ..system import build_system
from .base import DEFAULT_MESH, Figure, SectionResult
from .rows import Expect, judge

__all__ = ["section4", "SIGMA_KPA", "LP_UM", "AREA_UM2"]

SIGMA_KPA, LP_UM, AREA_UM2 = 4.0, 4.0, 1000.0


def _force_by_quadrature(r0: float, model: Model) -> float:
    """F_tot = Y ∫ |u_r| dA of Eq. 13's first line, by adaptive quadrature of Eq. 10."""
    from scipy.integrate import quad

    f = lambda r: 2 * math.pi * r * abs(float(analytic.displacement(r, r0, LP_UM, SIGMA_KPA, model.cell)))  # noqa: E731
    return model.Y * quad(f, 0.0, r0, epsabs=0, epsrel=1e-12, limit=200)[0]


def _closed_form_rows(r0: float, model: Model) -> list:
    U = analytic.strain_energy_pJ(r0, LP_UM, SIGMA_KPA)
    F = analytic.total_force_nN(r0, LP_UM, SIGMA_KPA)
    x = r0 / LP_UM
    beta = float(analytic.beta(x))
    U25 = analytic.strain_energy_large_pJ(r0, LP_UM, SIGMA_KPA)
    F26 = analytic.total_force_large_nN(r0, LP_UM, SIGMA_KPA)
    u_edge = float(analytic.displacement(r0, r0, LP_UM, SIGMA_KPA, model.cell))
    return [
        judge("4", "U_s, Eq. 11 (σ0 4 kPa, l_p 4 µm, 1000 µm²) [pJ]", None, U,
              note=f"r0/l_p = {x:.4g}, ζ = {float(analytic.zeta(x)):.5g}", figure="fig1_analytic.png"),
        judge("4", "F_tot, Eq. 13 (corrected) [nN]", None, F,
              Expect(reference=_force_by_quadrature(r0, model), reference_name="quadrature of Y∫|u_r|dA", ref_tol=1e-8)),
        judge("4", "F_tot / (2π σ0 h_c β(r0/l_p)), Eq. 13 prints 1/l_p [µm]", f"{1 / LP_UM:.2f}", F / (2 * math.pi * SIGMA_KPA * beta),
              Expect(deviation="Eq. 13 prints F_tot = 2π σ0 h_c β/l_p, which is not a force; the defining integral, "
                               "Eq. 19 and Eq. 26 give 2π σ0 h_c l_p β (README 'Corrections')", expected=f"{LP_UM:.3f}")),
        judge("4", "u_r(r0), Eq. 10, at the disc edge [µm]", None, u_edge, note="inward (negative)"),
        judge("4", "U_s, large-disc limit Eq. 25, same disc [pJ]", None, U25,
              note=f"{100 * (U25 / U - 1):+.0f} % from Eq. 11 at r0/l_p = {x:.3g} (tension-dominated regime)"),
        judge("4", "F_tot, large-disc limit Eq. 26, same disc [nN]", None, F26,
              note=f"{100 * (F26 / F - 1):+.0f} % from Eq. 13"),
    ]


def _asymptote_rows() -> list:
    nu = 0.5
    xs, xl = 1e-2, 1e4
    rel = lambda f, g, x: float(f(x, nu)) / float(g(x, nu))  # noqa: E731
    return [
        judge("4", f"ζ(x) / (x⁴/(2(1+ν_c)²)) at x = {xs:g} (Eq. 16)", "1", rel(analytic.zeta, analytic.zeta_small, xs),
              Expect(rel_tol=1e-4), note="the small-disc limit; the stated tolerance covers the O(x²) remainder"),
        judge("4", f"β(x) / (x³/(3(1+ν_c))) at x = {xs:g} (Eq. 17)", "1", rel(analytic.beta, analytic.beta_small, xs),
              Expect(rel_tol=1e-4)),
        judge("4", f"ζ(x) / x at x = {xl:g} (Eq. 23)", "1", rel(analytic.zeta, analytic.zeta_large, xl), Expect(rel_tol=1e-6),
              note="ζ(x) - x = O(1/x) (the supplement writes O(x²))"),
        judge("4", f"β(x) / x at x = {xl:g} (Eq. 24)", "1", rel(analytic.beta, analytic.beta_large, xl), Expect(rel_tol=1e-4)),
        judge("4", f"β(x) - x at x = {xl:g} (remainder of Eq. 24)", None, float(analytic.beta(xl, nu)) - xl,
              Expect(reference=-nu, reference_name="-ν_c", ref_tol=1e-3),
              note="β(x) → x - ν_c: the remainder is O(1), not O(x²) as printed"),
    ]


def _fe_rows(r0: float, res) -> list:
    U = analytic.strain_energy_pJ(r0, LP_UM, SIGMA_KPA)
    F = analytic.total_force_nN(r0, LP_UM, SIGMA_KPA)
    r = np.linspace(0.0, 0.98 * r0, 60)
    xy = np.stack([r, np.zeros_like(r)])
    u_fe = res.displacement_at(xy)[0]
    u_an = analytic.displacement(r, r0, LP_UM, SIGMA_KPA, res.system.model.cell)
    err = float(np.max(np.abs(u_fe - u_an)) / np.max(np.abs(u_an)))
    mesh = f"{DEFAULT_MESH}, {res.system.n_dofs} DOFs"
    tol = "FE error of the default mesh (docs/validation.md: -1.5e-4)"
    return [
        judge("4", "U_s, FE isotropic disc [pJ]", None, res.strain_energy_pJ,
              Expect(reference=U, reference_name="Eq. 11", ref_tol=1e-3), note=tol, mesh=mesh),
        judge("4", "F_tot, FE isotropic disc [nN]", None, res.total_force_nN,
              Expect(reference=F, reference_name="Eq. 13 (corrected)", ref_tol=1e-3), mesh=mesh),
        judge("4", "max |u_r FE - Eq. 10| / max |u_r| on the +x radius (Fig. 2a)", None, err,
              Expect(upper=1e-3, bound_name="Fig. 2a: 'agree very well'; docs/validation.md: 4.9e-4"), mesh=mesh, figure="fig2a_radial.png"),
    ]


def _figures(res) -> tuple:
    def fig1():
        from ..plot.common import new_figure
        from ..plot.static import analytic_curves

        axes = new_figure(1, 2, figsize=(10, 4), layout="constrained")[1]
        analytic_curves(0.5, x_mark=math.sqrt(AREA_UM2 / math.pi) / LP_UM, axes=axes)
        axes[0].set_title("Fig. 1: U_s of the isotropic disc (ζ, Eq. 12)")
        axes[1].set_title("Fig. 1: F_tot of the isotropic disc (β, Eq. 14)")
        return axes

    def fig2a():
        from ..plot.static import radial_profile

        ax = radial_profile(res)
        ax.set_title("Fig. 2a: u_r(r), FE vs Eq. 10 (σ0 4 kPa, l_p 4 µm, 1000 µm²)")
        return ax

    return (Figure("fig1_analytic.png", "Fig. 1: ζ and β with their asymptotes", fig1),
            Figure("fig2a_radial.png", "Fig. 2a: FE vs analytic u_r(r)", fig2a))


def section4() -> SectionResult:
    model = Model(lp=LP_UM)
    r0 = analytic.radius_from_area(AREA_UM2)
    res = solve_static(build_system(disc(AREA_UM2), model, "isotropic", None), SIGMA_KPA)
    rows = _closed_form_rows(r0, model) + _fe_rows(r0, res) + _asymptote_rows()
    return SectionResult("4", "Section 4: the isotropic contractile disc (Eqs. 10-26, Figs. 1, 2a)", tuple(rows),
                         _figures(res), inputs={"sigma0_kPa": SIGMA_KPA, "lp_um": LP_UM, "area_um2": AREA_UM2,
                                                "motor": "isotropic", "mesh_size_um": None})
