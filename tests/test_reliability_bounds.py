"""Bounds (issue 14, items 7, 8, 12): the default mesh resolves the boundary layer when l_p
is small; forced coarse meshes warn with the expected error; meshes, images and time
stepping are estimated first and refused beyond the machine (one line, estimate and limit)
unless --force; run-ins and structure-tensor windows that cannot finish are refused."""

from __future__ import annotations

import logging
import math
import time

import numpy as np
import pytest

from optocell import analytic, mesh, patterns
from optocell.cli import main
from optocell.errors import InputError
from optocell.params import Model
from optocell.resources import allow_large
from optocell.static import solve_static
from optocell.system import build_system

AREA, SIGMA = 1000.0, 4.0
R0 = math.sqrt(AREA / math.pi)


def one_line(capsys, *words):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    for w in words:
        assert w in err[0], err
    return err[0]


# ------------------------------------------------------------------ item 12: boundary layer
@pytest.mark.parametrize("ratio", [0.1, 1.0, 30.0, 100.0])
def test_default_mesh_resolves_small_lp(ratio, record_property):
    """Isotropic disc vs the closed form within 1e-3 for r0/l_p = 0.1 ... 100 (the 0.7 µm mesh
    gave +6.4 % at 100). Measured (benchmarks/boundary_layer.py): -5.1e-4, -4.2e-4, 1.3e-5,
    3.5e-5; 300: 3.9e-5, 1000: 3.9e-5 (559k DOFs)."""
    lp = R0 / ratio
    model = Model(lp=lp)
    sysm = build_system(patterns.disc(AREA), model, "isotropic", None)
    err = solve_static(sysm, SIGMA).strain_energy_pJ / analytic.strain_energy_pJ(R0, lp, SIGMA, model.cell,
                                                                                    model.substrate) - 1
    record_property("rel_err", err)
    assert abs(err) < 1e-3, err
    assert sysm.mesh.mesh_size_um == pytest.approx(min(0.7, mesh.LP_ELEMENT_FACTOR * lp))


@pytest.mark.parametrize("lp", [2.65, 2.97, 3.75, 4.0, 4.62])
def test_default_mesh_unchanged_for_the_papers_lp(lp):
    plain = mesh.build_mesh(patterns.disc(AREA), None)
    tied = mesh.build_mesh(patterns.disc(AREA), None, lp_um=lp)
    assert tied.key == plain.key and tied.refine is None and tied.n_triangles == plain.n_triangles


def test_forced_coarse_mesh_warns_with_the_expected_error(caplog):
    lp = R0 / 100
    with caplog.at_level(logging.WARNING, logger="optocell.mesh"):
        mesh.build_mesh(patterns.disc(AREA), 0.7, lp_um=lp)
    msg = " ".join(r.getMessage() for r in caplog.records)
    assert "coarse against l_p" in msg and "expected strain-energy error" in msg
    # measured: h/l_p = 3.9 gives +6.4 %; the table predicts the order
    assert 0.03 < mesh.expected_boundary_error(0.7, lp) < 0.1
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="optocell.mesh"):
        mesh.build_mesh(patterns.disc(AREA), 0.7, lp_um=4.0)  # resolved: no warning
    assert not caplog.records


def test_mesh_estimate_close_to_gmsh():
    for lp, h in ((4.0, None), (R0 / 30, None), (4.0, 1.5), (4.0, 0.35)):
        p = patterns.disc(AREA)
        m = mesh.build_mesh(p, h, lp_um=lp)
        est = mesh.estimate_mesh(p, m.mesh_size_um, m.grading, m.refine)
        assert 0.6 < est["n_triangles"] / m.n_triangles < 1.4, (lp, h, est, m.n_triangles)


# ---------------------------------------------------------------- item 8: memory estimates
def test_tiny_mesh_size_refused_before_meshing(capsys, monkeypatch):
    monkeypatch.setenv("OPTOCELL_MEMORY_LIMIT_GB", "16")  # as on a 20 GB machine (the estimate is ~85 GB)
    t0 = time.perf_counter()
    assert main(["static", "--mesh-size", "0.01", "--json"]) == 1  # was: 8 min of meshing to 6.4 GB
    assert time.perf_counter() - t0 < 5
    line = one_line(capsys, "--mesh-size", "GB", "estimate", "--force")
    assert "DOFs" in line


def test_memory_limit_and_force(monkeypatch, caplog):
    monkeypatch.setenv("OPTOCELL_MEMORY_LIMIT_GB", "0.001")
    with pytest.raises(InputError, match=r"^mesh_size: .* needs ~.* GB .* more than the 0.001 GB"):
        mesh.build_mesh(patterns.disc(300.0), 2.0, lp_um=4.0)
    with allow_large(), caplog.at_level(logging.WARNING):
        m = mesh.build_mesh(patterns.disc(300.0), 2.0, lp_um=4.0)
    assert "`force`" in caplog.text
    monkeypatch.delenv("OPTOCELL_MEMORY_LIMIT_GB")
    free = mesh.build_mesh(patterns.disc(300.0), 2.0, lp_um=4.0)  # force builds the very mesh asked for
    assert m.key == free.key and m.n_triangles == free.n_triangles > 50


def test_large_image_refused_before_reading(tmp_path, monkeypatch, capsys):
    from optocell.imagefiles import write_image

    img = (np.random.default_rng(0).random((64, 96)) * 255).astype(np.uint8)
    f = tmp_path / "a.tif"
    write_image(f, img)
    monkeypatch.setenv("OPTOCELL_MEMORY_LIMIT_GB", "1e-4")  # 100 kB: the 64 x 96 image needs ~0.8 MB
    import optocell.imagefiles

    monkeypatch.setattr(optocell.imagefiles, "_load_array", lambda *a, **k: pytest.fail("pixels read"))
    assert main(["analyze", "actin", str(f), "--json"]) == 1
    one_line(capsys, "IMAGE", "64 × 96", "GB", "--force")


# --------------------------------------------------------------------- item 7: run-ins, sigma
@pytest.mark.parametrize("argv", [
    ["--model", "maxwell", "--eta-c", "1e12"],
    ["--model", "viscous", "--eta-c", "1e12"],
    ["--model", "maxwell", "--run-in", "1e9"],
])
def test_runaway_run_in_refused(argv, capsys):
    t0 = time.perf_counter()
    assert main(["simulate", "--mesh-size", "3", "--no-progress", *argv]) == 1
    assert time.perf_counter() - t0 < 10
    one_line(capsys, "--run-in", "steps", "allowed")


def test_full_backend_time_bound(capsys):
    t0 = time.perf_counter()
    assert main(["simulate", "--no-progress", "--backend", "full", "--model", "maxwell", "--run-in", "1e6"]) == 1
    assert time.perf_counter() - t0 < 20
    one_line(capsys, "backend", "estimate", "--force")


def test_actin_sigma_bounded(tmp_path, capsys):
    from optocell.analysis.actin import analyze_actin

    img = np.random.default_rng(1).random((64, 64))
    with pytest.raises(InputError, match=r"^sigma: must be at most 16 px"):
        analyze_actin(img, sigma_px=1e6)
    assert analyze_actin(img, sigma_px=16).n_pixels == 64 * 64
    from optocell.imagefiles import write_image

    write_image(tmp_path / "a.tif", (img * 255).astype(np.uint8))
    t0 = time.perf_counter()
    assert main(["analyze", "actin", str(tmp_path / "a.tif"), "--sigma", "1e6", "--json"]) == 1
    assert time.perf_counter() - t0 < 5
    one_line(capsys, "sigma: must be at most 16 px")
