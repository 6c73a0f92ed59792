"""Static solve and observables (Eqs. 1, 9, 27): no pinning needed, force/torque balance,
energy and force integrals, reported areas."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optocell import observables as obs
from optocell import patterns
from optocell.params import Model
from optocell.static import solve_static
from optocell.system import build_system

MODEL = Model(lp=4.0)


@pytest.fixture(scope="module", params=["hazard", "donut", "disc"])
def solved(request):
    pat = patterns.make_pattern(request.param, 1000.0)
    s = build_system(pat, MODEL, "default", 2.0)
    return s, solve_static(s, 4.0)


def _rigid_modes(s):
    b = s.ops.basis
    ix, iy = b.split_indices()
    # P2 DOF coordinates of each component
    xy = b.doflocs  # (2, n_dofs)
    tx = np.zeros(s.n_dofs)
    ty = np.zeros(s.n_dofs)
    rot = np.zeros(s.n_dofs)
    tx[ix] = 1.0
    ty[iy] = 1.0
    rot[ix] = -xy[1, ix]
    rot[iy] = xy[0, iy]
    return tx, ty, rot


def test_no_pinning_needed(solved):
    s, res = solved
    assert np.all(np.isfinite(res.u)) and np.abs(res.u).max() > 0
    # K has the three rigid modes in its kernel; the foundation removes them from A = K + M_Y
    for v in _rigid_modes(s):
        kv = s.K @ v
        assert np.linalg.norm(kv) < 1e-10 * np.linalg.norm(s.K.data) * np.linalg.norm(v)
        assert float(v @ (s.A @ v)) > 0
    tx, ty, _ = _rigid_modes(s)
    # translation energy: v·M_Y v = Y × adhesive area
    assert float(tx @ (s.M_Y @ tx)) == pytest.approx(MODEL.Y * s.mesh.adhesive_area_um2, rel=1e-12)
    # the solve satisfies (K + M_Y) u = -T f
    r = s.A @ res.u + 4.0 * s.ops.f_motor
    assert np.linalg.norm(r) < 1e-9 * np.linalg.norm(4.0 * s.ops.f_motor)


def test_net_force_and_torque_vanish(solved):
    """Internal stresses exert no net force or torque: ∫ T dA = 0 and ∫ x × T dA = 0."""
    s, res = solved
    tx, ty, rot = _rigid_modes(s)
    Mu = s.M_Y @ res.u  # nodal work-conjugate of the traction Y u
    F = res.total_force_nN
    assert abs(tx @ Mu) < 1e-10 * F and abs(ty @ Mu) < 1e-10 * F
    R = math.sqrt(1000.0 / math.pi)
    assert abs(rot @ Mu) < 1e-10 * F * R


def test_energy_and_force_integrals(solved):
    s, res = solved
    P, w = s.ops.adhesive_quadrature
    vals = P @ res.u
    n = len(w)
    u2 = vals[:n] ** 2 + vals[n:] ** 2
    # Eq. 9: U_s = ½ ∫_adh (Y²/Y_s)|u|² dA [fJ → pJ]
    U = 0.5 * MODEL.Y**2 / MODEL.Y_s * float(w @ u2) / 1000.0
    assert res.strain_energy_pJ == pytest.approx(U, rel=1e-11)
    assert res.total_force_nN == pytest.approx(MODEL.Y * float(w @ np.sqrt(u2)), rel=1e-12)
    assert float(w.sum()) == pytest.approx(s.mesh.adhesive_area_um2, rel=1e-12)
    # block evaluation over columns equals the single-vector one
    block = np.column_stack([res.u, 2 * res.u])
    Ub = obs.strain_energy_pJ(s.ops, s.energy_coeff, block)
    assert Ub[0] == pytest.approx(res.strain_energy_pJ, rel=1e-14) and Ub[1] == pytest.approx(4 * res.strain_energy_pJ, rel=1e-14)
    # U_s = (Y/Y_s) × (elastic energy stored in the foundation springs ½ u·M_Y u)
    assert res.strain_energy_pJ == pytest.approx(MODEL.Y / MODEL.Y_s * 0.5 * float(res.u @ (s.M_Y @ res.u)) / 1000, rel=1e-12)


def test_reported_adhesive_area(solved):
    s, res = solved
    assert res.adhesive_area_um2 == s.mesh.adhesive_area_um2
    summ = res.summary()
    assert summ["adhesive_area_um2"] == s.mesh.adhesive_area_um2
    assert summ["strain_energy_pJ"] == res.strain_energy_pJ
    assert summ["cell_area_um2"] == pytest.approx(1000.0, rel=1e-2)
    assert summ["max_traction_kPa"] == pytest.approx(MODEL.Y * summ["max_displacement_um"], rel=1e-12)


def test_traction_zero_off_adhesive():
    s = build_system(patterns.hazard(1000.0), MODEL, "default", 2.0)
    res = solve_static(s, 4.0)
    T = res.traction_vertices_kPa()
    adh_v = np.zeros(len(s.mesh.points), dtype=bool)
    adh_v[s.mesh.triangles[s.mesh.adhesive].ravel()] = True
    assert np.all(T[~adh_v] == 0.0)
    np.testing.assert_allclose(T[adh_v], MODEL.Y * res.displacement_vertices()[adh_v], rtol=1e-14)
    # the cell still deforms where there is no adhesion (the layer is continuous)
    assert np.abs(res.displacement_vertices()[~adh_v]).max() > 0


def test_stress_field_matches_analytic_disc():
    """Element-mean total stress σ = C ε(u) + T N vs Eq. 10's σ_rr = (λ+2μ)u' + λu/r + T,
    σ_θθ = λu' + (λ+2μ)u/r + T at the element centroids (isotropic disc); σ_rr → 0 at the rim."""
    from optocell import analytic

    s = build_system(patterns.disc(1000.0), MODEL, "isotropic", 1.0)
    res = solve_static(s, 4.0)
    sig = res.stress_elements_nN_per_um()  # (M, 2, 2)
    assert sig.shape == (s.mesh.n_triangles, 2, 2)
    np.testing.assert_allclose(sig[:, 0, 1], sig[:, 1, 0], atol=1e-12)
    c = s.mesh.points[s.mesh.triangles].mean(axis=1)
    r = np.hypot(c[:, 0], c[:, 1])
    er = c / r[:, None]
    et = np.stack([-er[:, 1], er[:, 0]], axis=1)
    s_rr = np.einsum("ei,eij,ej->e", er, sig, er)
    s_tt = np.einsum("ei,eij,ej->e", et, sig, et)
    R0 = math.sqrt(1000.0 / math.pi)
    lam, mu = MODEL.cell.lame
    h = 1e-6

    def u(x):
        return analytic.displacement(x, R0, 4.0, 4.0, MODEL.cell)

    du = (u(r) - u(r - h)) / h  # one-sided: Eq. 10 is cut at r0
    inner = np.ones_like(r, dtype=bool)
    T = 4.0
    a_rr = (lam + 2 * mu) * du + lam * u(r) / r + T
    a_tt = lam * du + (lam + 2 * mu) * u(r) / r + T
    assert np.max(np.abs(s_rr - a_rr)[inner]) < 0.05 * T
    assert np.max(np.abs(s_tt - a_tt)[inner]) < 0.05 * T
    assert np.sqrt(np.mean(((s_rr - a_rr)[inner]) ** 2)) < 0.01 * T
    # free edge: σ_rr → 0 at the rim while σ_θθ stays tensile
    rim = r > R0 - 0.5
    assert np.median(np.abs(s_rr[rim])) < 0.25 * np.median(np.abs(s_tt[rim]))
    assert np.all(s_tt[rim] > 0.3 * T)
