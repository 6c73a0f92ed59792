"""`simulate --fields` as XDMF with HDF5 heavy data (issue 22.4): the file opens in meshio and
holds the same arrays as the previous inline-XML writer (its code is kept here as the
reference: per snapshot, the observables of optocell.observables), for global PA, local PA,
a PA stress with its own orientation and the Maxwell fluid (passive stress from the history
field); the CLI writes fields.xdmf + fields.h5 and shows progress only on a terminal."""

from __future__ import annotations

import meshio
import numpy as np
import pytest

from optocell import activation as act
from optocell import observables as obs
from optocell import patterns
from optocell.io.fields import write_time_series
from optocell.mesh import HalfPlane
from optocell.params import Model
from optocell.system import build_system
from optocell.timecourse import Protocol, simulate

H = 3.0
PROFILE = act.DoubleSigmoid(1.8, 20.0, 60.0, 5.0, 10.0)


def _old_writer(path, system, snapshots):
    """The inline-XML writer this change replaced (optocell 0.1, io/fields.write_time_series)."""
    mesh, ops = system.mesh, system.ops
    lam, mu = system.lame
    own_pa = getattr(ops, "pa_motor", None) is not None
    with meshio.xdmf.TimeSeriesWriter(str(path), data_format="XML") as w:
        w.write_points_cells(mesh.points, [("triangle", mesh.triangles)])
        for t, u, hist, tens in snapshots:
            tens = np.atleast_1d(tens)
            T_pa = None
            if own_pa:
                T_el, T_pa = np.full(mesh.n_triangles, tens[0]), tens[1] * mesh.pa
            elif ops.pa_separate:
                T_el = tens[0] + tens[1] * mesh.pa
            else:
                T_el = np.full(mesh.n_triangles, tens[0])
            S = obs.stress_per_element(ops, lam, mu, u, T_el, w_hist=hist, pa_tension_nN_per_um=T_pa)
            w.write_data(t, point_data={"displacement_um": obs.nodal_displacement(ops, u),
                                        "traction_kPa": obs.traction_kPa(ops, system.Y, u)},
                         cell_data={"stress_nN_per_um": [np.stack([S[:, 0, 0], S[:, 1, 1], S[:, 0, 1]], axis=1)]})


def _read(path):
    steps = []
    with meshio.xdmf.TimeSeriesReader(str(path)) as r:
        points, cells = r.read_points_cells()
        for k in range(r.num_steps):
            t, pd, cd = r.read_data(k)
            steps.append((t, {n: np.asarray(v) for n, v in pd.items()}, {n: np.asarray(v[0]) for n, v in cd.items()}))
    return points, cells[0].data, steps


CASES = {
    "global-kv": dict(motor="y", law="kelvin-voigt"),
    "half-cell": dict(motor="y", law="kelvin-voigt", pa_region=HalfPlane(0.0, 0.0)),
    "pa-motor": dict(motor="isotropic", law="elastic", pa_motor="y"),
    "maxwell": dict(motor="isotropic", law="maxwell"),
}


@pytest.mark.parametrize("case", CASES)
def test_hdf5_fields_equal_the_inline_xml_writer(tmp_path, case):
    kw = dict(CASES[case])
    law = kw.pop("law")
    system = build_system(patterns.disc(500.0), Model(lp=3.0), kw.pop("motor"), H, **kw)
    tc = simulate(system, Protocol(2.0, PROFILE, law, -10.0, 100.0, 1.0), snapshot_every=7)
    assert len(tc.snapshots) == len(range(0, tc.time_s.size, 7))
    new, old = tmp_path / "fields.xdmf", tmp_path / "old.xdmf"
    seen = []
    assert write_time_series(new, system, tc.snapshots, progress=lambda n, N: seen.append((n, N))) == new
    _old_writer(old, system, tc.snapshots)
    assert (tmp_path / "fields.h5").is_file() and "fields.h5:/" in new.read_text()
    assert seen[-1] == (len(tc.snapshots), len(tc.snapshots)) and len(seen) == len(tc.snapshots)
    p1, c1, s1 = _read(new)
    p0, c0, s0 = _read(old)
    np.testing.assert_array_equal(p1, p0)
    np.testing.assert_array_equal(c1, c0)
    assert [s[0] for s in s1] == [s[0] for s in s0]
    for (t, pd1, cd1), (_, pd0, cd0) in zip(s1, s0):
        assert set(pd1) == set(pd0) == {"displacement_um", "traction_kPa"} and set(cd1) == set(cd0)
        for name in pd0:  # the XML text rounds to 1e-16 relative; the HDF5 data are the doubles
            np.testing.assert_allclose(pd1[name], pd0[name], rtol=1e-12, atol=1e-14 * np.abs(pd0[name]).max())
        S0 = cd0["stress_nN_per_um"]
        np.testing.assert_allclose(cd1["stress_nN_per_um"], S0, rtol=1e-10, atol=1e-12 * np.abs(S0).max())
    # the stress carries the motor and PA tension (not only C ε): it changes with σ_act
    assert np.abs(s1[-1][2]["stress_nN_per_um"] - s1[0][2]["stress_nN_per_um"]).max() > 0


def test_hdf5_pair_moves_together(tmp_path):
    system = build_system(patterns.disc(500.0), Model(lp=3.0), "isotropic", H)
    tc = simulate(system, Protocol(2.0, PROFILE, "kelvin-voigt", -5.0, 30.0, 1.0), snapshot_every=10)
    a = tmp_path / "a"
    a.mkdir()
    write_time_series(a / "fields.xdmf", system, tc.snapshots)
    assert sorted(p.name for p in a.iterdir()) == ["fields.h5", "fields.xdmf"]  # no temporary left
    b = tmp_path / "b"
    a.rename(b)
    _, _, steps = _read(b / "fields.xdmf")
    assert len(steps) == len(tc.snapshots)


def test_cli_simulate_fields_writes_xdmf_and_h5(tmp_path, capsys):
    from optocell.cli import main

    out = tmp_path / "s"
    assert main(["simulate", "--pattern", "disc", "--area", "500", "--mesh-size", str(H), "--t-start", "-10",
                 "--t-end", "60", "--fields", "--fields-every", "5", "--no-plots", "--out", str(out)]) == 0
    names = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    assert names == ["energy.csv", "fields.h5", "fields.xdmf", "summary.json"]
    _, _, steps = _read(out / "fields.xdmf")
    assert len(steps) == len(range(0, 71, 5))
    err = capsys.readouterr().err
    assert "fields" not in err  # not a terminal: no progress bar
