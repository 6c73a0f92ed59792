"""The model on a grid (issue 18, item 1) and l_p trials on one reduced basis (item 2/5)."""

from __future__ import annotations

import numpy as np
import pytest

from optocell import Model, build_system, disc, hazard, solve_static
from optocell import gridmaps as gm
from optocell.linalg import factorize


@pytest.fixture(scope="module")
def system():
    return build_system(disc(600.0), Model(lp=4.0), "isotropic", mesh_size_um=2.0)


def test_unit_tensor_loads_combine_to_the_motor_load_of_any_constant_tensor():
    pat = disc(600.0)
    s = build_system(pat, Model(lp=4.0), "isotropic", mesh_size_um=2.0)
    F = gm.unit_tensor_loads(s.ops)
    assert np.allclose(F[:, 0] + F[:, 1], s.ops.f_motor, atol=1e-12)
    t = build_system(pat, Model(lp=4.0), "tensor:1,0.5,0.3", mesh_size_um=2.0)
    assert np.allclose(F @ [1.0, 0.5, 0.3], t.ops.f_motor, atol=1e-12)


def test_y_basis_solves_every_lp_of_the_range_exactly_without_factorising_per_trial(system, monkeypatch):
    F = gm.unit_tensor_loads(system.ops)
    basis = gm.YBasis(system.K, system.ops.M_adh, F, float(gm.y_of_lp(system.model.cell, 30.0)),
                      float(gm.y_of_lp(system.model.cell, 1.0)))
    assert basis.n_factorizations == len(basis.Ys) <= 24
    counted = []
    monkeypatch.setattr(gm, "factorize", lambda A: counted.append(1) or factorize(A))
    trials = [(lp, basis.unit(float(gm.y_of_lp(system.model.cell, lp)), check=True))
              for lp in np.geomspace(1.0, 30.0, 23)]
    assert counted == []  # every trial in the closed form, none refactorised
    for lp, U in trials:
        Y = float(gm.y_of_lp(system.model.cell, lp))
        direct = factorize((system.K + Y * system.ops.M_adh).tocsc()).solve(F)
        assert np.linalg.norm(U - direct) / np.linalg.norm(direct) <= 1e-8, lp
    # and a Y outside the range is checked and added, not returned inexactly
    Y_out = float(gm.y_of_lp(system.model.cell, 0.3))
    basis.ensure(Y_out)
    assert counted == [1] and basis.residual(Y_out) <= basis.rtol


def test_y_basis_is_cached_in_process_and_on_disk(system, monkeypatch):
    gm._BASES.cache_clear()
    b1 = gm.y_basis(system, system.ops.f_motor, (2.0, 20.0))
    assert gm.y_basis(system, system.ops.f_motor, (2.0, 20.0)) is b1
    gm._BASES.cache_clear()
    counted = []
    monkeypatch.setattr(gm, "factorize", lambda A: counted.append(1) or factorize(A))
    b2 = gm.y_basis(system, system.ops.f_motor, (2.0, 20.0))  # from the disk cache
    assert counted == [] and b2 is not b1
    Y = float(gm.y_of_lp(system.model.cell, 5.0))
    assert np.allclose(b2.unit(Y), b1.unit(Y), rtol=1e-9, atol=1e-14 * np.abs(b1.unit(Y)).max())


def test_static_solution_from_the_basis_equals_solve_static(system):
    b = gm.y_basis(system, system.ops.f_motor, (1.0, 30.0))
    u = -2.5 * system.tension_per_kPa * b.unit(system.Y)[:, 0]
    ref = solve_static(system, 2.5).u
    assert np.linalg.norm(u - ref) / np.linalg.norm(ref) < 1e-9


def test_grid_probes_match_displacement_at_and_traction_vanishes_off_the_adhesive_region():
    s = build_system(hazard(600.0), Model(lp=4.0), "isotropic", mesh_size_um=2.0)
    r = solve_static(s, 3.0)
    g = gm.Grid.centred(1.5, (24, 24))
    gp = gm.grid_probes(s.ops, g)
    xy = g.xy()[:, gp.inside]
    assert np.allclose(gp.sample(r.u), r.displacement_at(xy), atol=1e-13)
    assert s.pattern.in_cell(xy).all() and not s.pattern.in_cell(np.delete(g.xy(), gp.inside, axis=1)).any()
    assert 0 < gp.adhesive.sum() < gp.n_in  # the hazard's arms are adhesive, the rest of the disc is not
    # the mesh's chords of the curved arm edges move a few points across the edge
    assert np.mean(gp.adhesive == s.pattern.is_adhesive(xy)) > 0.97
    T = gp.to_maps(s.Y * gp.sample(r.u), adhesive_only=True)
    flat = T.reshape(2, -1)
    assert np.all(flat[:, np.setdiff1d(np.arange(flat.shape[1]), gp.inside[gp.adhesive])] == 0)
    assert gm.grid_probes(s.ops, g) is gp  # cached by content


def test_registration_moves_and_turns_the_sampled_field(system):
    r = solve_static(system, 2.0)
    g0 = gm.Grid.centred(1.0, (30, 30))
    reg = gm.Registration((3.0, -2.0), 30.0)
    g1 = gm.Grid.centred(1.0, (30, 30), centre_um=(3.0, -2.0))
    base = gm.grid_probes(system.ops, g0)
    # the same points in the pattern frame: grid g1 = R g0 + offset (R about the offset point)
    xy0 = g0.xy()
    R = reg.rotation
    pts_map = R @ xy0 + np.asarray(reg.offset_um)[:, None]
    back = reg.to_pattern(pts_map)
    assert np.allclose(back, xy0)
    moved = gm.grid_probes(system.ops, g1, gm.Registration((3.0, -2.0), 0.0))
    assert np.array_equal(moved.inside, base.inside)
    assert np.allclose(moved.sample(r.u), base.sample(r.u), atol=1e-12)
    turned = gm.grid_probes(system.ops, g0, gm.Registration((0.0, 0.0), 90.0))
    v = turned.sample(r.u)  # radial field of the disc: turning the pattern keeps |u| and radial direction
    xy = g0.xy()[:, turned.inside]
    radial = np.sum(v * xy, axis=0) / np.linalg.norm(xy, axis=0).clip(1e-9)
    assert np.allclose(np.linalg.norm(v, axis=0), np.abs(radial), rtol=1e-2, atol=1e-4)
