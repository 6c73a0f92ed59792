"""P2 finite elements vs the analytic isotropic disc (Section 5, Fig. 2), convergence, scaling
laws and symmetries of the static problem."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optocell import analytic, patterns
from optocell.mesh import DEFAULT_MESH_SIZE_UM
from optocell.params import Model
from optocell.static import solve_static
from optocell.system import build_system

AREA, LP, SIGMA = 1000.0, 4.0, 4.0
R0 = math.sqrt(AREA / math.pi)
MODEL = Model(lp=LP)


@pytest.fixture(scope="module")
def disc():
    return patterns.disc(AREA)


@pytest.fixture(scope="module")
def iso_default(disc):
    return build_system(disc, MODEL, "isotropic", None)  # the library's default mesh


@pytest.fixture(scope="module")
def iso_uniform1(disc):
    return build_system(disc, MODEL, "isotropic", 1.0, mesh_grading=1.0)  # uniform 1 µm


@pytest.fixture(scope="module")
def analytic_ref():
    return (analytic.strain_energy_pJ(R0, LP, SIGMA, MODEL.cell, MODEL.substrate),
            analytic.total_force_nN(R0, LP, SIGMA, MODEL.cell))


@pytest.mark.parametrize("which", ["default", "uniform1"])
def test_energy_and_force_within_1e3(which, iso_default, iso_uniform1, analytic_ref, record_property):
    """Default mesh (0.7 µm at the boundary, graded ×3 inside) and a uniform 1 µm mesh.

    Measured: default U_s -1.5e-4, F_tot -1.7e-4; uniform 1 µm U_s -3.1e-4, F_tot -3.5e-4."""
    sysm = iso_default if which == "default" else iso_uniform1
    if which == "default":
        assert sysm.mesh.mesh_size_um == DEFAULT_MESH_SIZE_UM
    res = solve_static(sysm, SIGMA)
    Ua, Fa = analytic_ref
    eU = res.strain_energy_pJ / Ua - 1
    eF = res.total_force_nN / Fa - 1
    record_property(f"rel_err_U_s_{which}", eU)
    record_property(f"rel_err_F_tot_{which}", eF)
    assert abs(eU) < 1e-3, eU
    assert abs(eF) < 1e-3, eF
    if which == "default":  # mesh.py documents "U_s within ~2e-4" for the default mesh
        assert abs(eU) < 2.5e-4 and abs(eF) < 2.5e-4
    # the polygonal disc is slightly smaller than the circle: both come out a little low
    assert eU < 0 and eF < 0


def _radial_profile_error(res, R_ref, rmax_frac=0.985):
    """max over five radial lines of |u_r^FE - u_r^Eq.10(R_ref)| / max|u| (probing inside the mesh)."""
    umax = abs(float(analytic.displacement(R0, R0, LP, SIGMA, MODEL.cell)))
    r = np.linspace(0.02, rmax_frac, 40) * R0
    worst = 0.0
    for ang in (0.0, 37.0, 90.0, 200.0, 301.0):
        c, s = math.cos(math.radians(ang)), math.sin(math.radians(ang))
        u = res.displacement_at(np.stack([r * c, r * s]))  # (2, n)
        ur = u[0] * c + u[1] * s
        ref = analytic.displacement(r, R_ref, LP, SIGMA, MODEL.cell)
        worst = max(worst, float(np.max(np.abs(ur - ref))))
    return worst / umax


def test_displacement_profile_along_radii(disc, iso_default, iso_uniform1, record_property):
    """u_r(r) on five radial lines vs Eq. 10.

    The error is dominated by the polygonal boundary: the meshed disc is smaller than the circle
    by δ ≈ h²/(12 R0) (4.6e-3 µm at h = 1), which raises |u| in the interior by ≈ δ/l_p.
    Measured (of max|u|): default mesh 4.9e-4; uniform 1 µm 1.07e-3 against the nominal
    radius but 9e-5 against the Eq. 10 solution for the mesh's equal-area radius; uniform
    0.5 µm 2.4e-4.
    """
    umax = abs(float(analytic.displacement(R0, R0, LP, SIGMA, MODEL.cell)))
    res = solve_static(iso_default, SIGMA)
    e_default = _radial_profile_error(res, R0)
    record_property("u_r_err_default_nominal", e_default)
    assert e_default < 1e-3, e_default
    uv = np.linalg.norm(res.displacement_vertices(), axis=1)
    assert uv.max() == pytest.approx(umax, rel=1e-3)  # the rim displacement
    R_eq = math.sqrt(iso_default.mesh.cell_area_um2 / math.pi)
    assert _radial_profile_error(res, R_eq) < 3e-4

    u1 = solve_static(iso_uniform1, SIGMA)
    e_nominal = _radial_profile_error(u1, R0)
    e_equal_area = _radial_profile_error(u1, math.sqrt(iso_uniform1.mesh.cell_area_um2 / math.pi))
    record_property("u_r_err_uniform1_nominal", e_nominal)
    record_property("u_r_err_uniform1_equal_area", e_equal_area)
    assert e_nominal < 1.5e-3, e_nominal
    assert e_equal_area < 2e-4, e_equal_area
    assert _radial_profile_error(u1, R0, rmax_frac=0.9) < 1e-3  # away from the rim

    fine = solve_static(build_system(disc, MODEL, "isotropic", 0.5, mesh_grading=1.0), SIGMA)
    e_fine = _radial_profile_error(fine, R0)
    record_property("u_r_err_uniform05_nominal", e_fine)
    assert e_fine < 4e-4, e_fine


@pytest.mark.parametrize("which", ["default", "uniform1"])
def test_equal_area_disc_agreement(which, iso_default, iso_uniform1):
    """Against the analytic disc of the mesh's own area the P2 solution is ~40-100x closer than
    against the nominal disc: the boundary approximation is the error budget."""
    sysm = iso_default if which == "default" else iso_uniform1
    res = solve_static(sysm, SIGMA)
    R_eq = math.sqrt(sysm.mesh.cell_area_um2 / math.pi)
    assert 0 < R0 - R_eq < 0.01
    assert res.strain_energy_pJ == pytest.approx(analytic.strain_energy_pJ(R_eq, LP, SIGMA), rel=2e-5)
    assert res.total_force_nN == pytest.approx(analytic.total_force_nN(R_eq, LP, SIGMA), rel=5e-6)


@pytest.mark.parametrize("grading", [None, 1.0], ids=["graded", "uniform"])
def test_convergence_order(disc, analytic_ref, grading, record_property):
    Ua, Fa = analytic_ref
    hs = (2.0, 1.0, 0.5)
    eU, eF = [], []
    for h in hs:
        res = solve_static(build_system(disc, MODEL, "isotropic", h, mesh_grading=grading), SIGMA)
        eU.append(abs(res.strain_energy_pJ / Ua - 1))
        eF.append(abs(res.total_force_nN / Fa - 1))
    pU = [math.log2(eU[i] / eU[i + 1]) for i in range(2)]
    pF = [math.log2(eF[i] / eF[i + 1]) for i in range(2)]
    record_property("U_s_rel_errors_h2_1_05", eU)
    record_property("U_s_orders", pU)
    record_property("F_tot_orders", pF)
    assert eU[0] > eU[1] > eU[2] and eF[0] > eF[1] > eF[2]
    # ~2: the straight-sided boundary (area deficit ∝ h²) dominates the P2 error
    assert all(1.8 <= p <= 2.3 for p in pU), pU
    assert all(1.8 <= p <= 2.3 for p in pF), pF
    assert eU[2] < 1.5e-4


def test_energy_scales_with_sigma_squared_and_u_linear(disc):
    sysm = build_system(disc, MODEL, "isotropic", 2.0)
    r1, r2, r3 = (solve_static(sysm, s) for s in (1.0, 2.5, 4.0))
    assert r2.strain_energy_pJ / r1.strain_energy_pJ == pytest.approx(2.5**2, rel=1e-12)
    assert r3.strain_energy_pJ / r1.strain_energy_pJ == pytest.approx(16.0, rel=1e-12)
    assert r3.total_force_nN / r1.total_force_nN == pytest.approx(4.0, rel=1e-12)
    np.testing.assert_allclose(r2.u + r3.u - solve_static(sysm, 6.5).u, 0.0, atol=1e-12 * np.abs(r3.u).max())
    zero = solve_static(sysm, 0.0)
    assert zero.strain_energy_pJ == 0.0 and zero.total_force_nN == 0.0 and not np.any(zero.u)
    # a negative (extensile) stress gives the same energy and the mirrored field
    neg = solve_static(sysm, -4.0)
    assert neg.strain_energy_pJ == pytest.approx(r3.strain_energy_pJ, rel=1e-14)
    np.testing.assert_allclose(neg.u, -r3.u, rtol=0, atol=1e-15)


def test_energy_scaling_with_lp(disc):
    """U_s(l_p) follows the analytic ζ(r0/l_p)/(...) on the same mesh (Y ∝ 1/l_p² reused mesh)."""
    for lp in (2.5, 8.0):
        m = Model(lp=lp)
        res = solve_static(build_system(disc, m, "isotropic", 1.0), SIGMA)
        Ua = analytic.strain_energy_pJ(R0, lp, SIGMA, m.cell, m.substrate)
        assert res.strain_energy_pJ == pytest.approx(Ua, rel=1e-3)


def test_isotropic_disc_field_is_radial(iso_default):
    res = solve_static(iso_default, SIGMA)
    p = iso_default.mesh.points
    U = res.displacement_vertices()
    r = np.hypot(p[:, 0], p[:, 1])
    ok = r > 1e-9
    er = p[ok] / r[ok, None]
    ur = np.sum(U[ok] * er, axis=1)
    ut = U[ok, 1] * er[:, 0] - U[ok, 0] * er[:, 1]
    assert np.max(np.abs(ut)) < 2e-4 * np.max(np.abs(ur)), np.max(np.abs(ut)) / np.max(np.abs(ur))
    assert np.all(ur <= 1e-12)  # everything pulls inwards
    # traction = Y u is radial and inward too, with zero net force and torque
    P, w = iso_default.ops.adhesive_quadrature
    vals = P @ res.u
    n = len(w)
    net = iso_default.Y * np.array([w @ vals[:n], w @ vals[n:]])
    assert np.linalg.norm(net) < 1e-10 * res.total_force_nN


@pytest.mark.parametrize("h, grading, tol", [(None, None, 2e-6), (1.0, 1.0, 2e-6), (2.0, None, 5e-5), (2.0, 1.0, 5e-5)])
def test_uniaxial_motor_orientation_invariance_on_disc(disc, h, grading, tol):
    """On a disc every fibre direction is equivalent. The gmsh mesh is not exactly rotation
    invariant, so U_s for x vs y (and 30° vs 120°) differ at the discretisation level: measured
    ≤ 3e-7 on the default mesh, ≤ 9e-7 uniform 1 µm, ≤ 2.2e-5 at h = 2 µm (graded or uniform);
    the discretisation error itself is ~1.5e-4, ~3e-4 and ~1.2e-3."""
    U = {spec: solve_static(build_system(disc, MODEL, spec, h, mesh_grading=grading), SIGMA).strain_energy_pJ
         for spec in ("x", "y", 30.0, 120.0)}
    ref = U["y"]
    for spec, val in U.items():
        assert val == pytest.approx(ref, rel=tol), (spec, val / ref - 1)
    # uniaxial motors carry half the trace of the isotropic one: U_s is lower but of the same order
    Uiso = solve_static(build_system(disc, MODEL, "isotropic", h, mesh_grading=grading), SIGMA).strain_energy_pJ
    assert 0.5 < ref / Uiso < 0.9


def test_uniaxial_y_disc_field_symmetries(disc):
    """Motor y on a disc: the field is mirror symmetric about both axes (u_x odd in x, u_y odd in y)."""
    res = solve_static(build_system(disc, MODEL, "y", 1.0), SIGMA)
    rng = np.random.default_rng(3)
    rr = R0 * np.sqrt(rng.uniform(0.0, 0.95**2, 30))
    th = rng.uniform(0, 2 * math.pi, 30)
    xy = np.stack([rr * np.cos(th), rr * np.sin(th)])
    u = res.displacement_at(xy)
    umax = np.max(np.abs(res.displacement_vertices()))
    um = res.displacement_at(np.stack([-xy[0], xy[1]]))
    assert np.max(np.abs(um[0] + u[0])) < 1e-3 * umax and np.max(np.abs(um[1] - u[1])) < 1e-3 * umax
    um = res.displacement_at(np.stack([xy[0], -xy[1]]))
    assert np.max(np.abs(um[0] - u[0])) < 1e-3 * umax and np.max(np.abs(um[1] + u[1])) < 1e-3 * umax
    # contraction along the fibres dominates: |u_y| > |u_x| at the rim on the y axis vs x axis
    ends = res.displacement_at(np.array([[0.0, 0.97 * R0], [0.97 * R0, 0.0]]).T)
    assert abs(ends[1, 0]) > abs(ends[0, 1])
