"""End-to-end tests of the core subcommands: analytic, static, simulate, init, validate-config, demo."""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from optocell import analytic
from optocell.cli import main

H = "1.5"  # coarse mesh for speed where accuracy is not the point


def run_json(capsys, argv):
    code = main(argv)
    out = capsys.readouterr().out
    assert code == 0, out
    return json.loads(out)


def test_analytic_contract(capsys):
    d = run_json(capsys, ["analytic", "--area", "1000", "--lp", "4", "--sigma-back", "4", "--json"])
    r0 = math.sqrt(1000 / math.pi)
    assert d["strain_energy_pJ"] == pytest.approx(analytic.strain_energy_pJ(r0, 4, 4), rel=1e-12)
    assert d["strain_energy_pJ"] == pytest.approx(0.331009, rel=1e-5)
    assert d["total_force_nN"] == pytest.approx(364.159, rel=1e-5)
    # large-disc limits bracket the exact values from above (Fig. 1)
    assert d["strain_energy_large_limit_pJ"] > d["strain_energy_pJ"]
    assert d["total_force_large_limit_nN"] > d["total_force_nN"]
    assert d["section9"]["sigma_back_estimate_kPa"] == pytest.approx(1000 / (2 * math.pi * r0), rel=1e-12)


def test_static_disc_isotropic_matches_analytic(capsys):
    d = run_json(capsys, ["static", "--pattern", "disc", "--area", "1000", "--lp", "4", "--sigma-back", "4",
                          "--motor", "isotropic", "--json"])
    for key in ("strain_energy_pJ", "total_force_nN", "adhesive_area_um2", "n_dofs"):
        assert key in d
    assert abs(d["relative_error_vs_analytic"]) < 1e-3
    assert d["adhesive_area_um2"] == pytest.approx(1000, rel=1e-3)


def test_static_hazard_section10(capsys):
    d = run_json(capsys, ["static", "--pattern", "hazard", "--area", "1000", "--lp", "4", "--sigma-back", "4",
                          "--mesh-size", "1.0", "--json"])
    assert d["motor"].startswith("hazard")
    assert d["effective_boundary_ratio"] == pytest.approx((1.5 * math.pi + 3) / (2 * math.pi), rel=1e-12)
    # hazard (Eq. 31 motor) stores more energy than the disc with σ_yy, roughly by the
    # effective-boundary ratio (Section 10); measured 1.250 vs 1.227
    assert 1.1 < d["strain_energy_ratio_to_disc_y"] < 1.4
    assert 400 < d["adhesive_area_um2"] < 700


def test_static_out_writes_fields_and_figures(tmp_path, capsys):
    out = tmp_path / "st"
    assert main(["static", "--pattern", "donut", "--mesh-size", H, "--out", str(out)]) == 0
    names = sorted(p.name for p in out.iterdir() if p.name != ".optocell-manifest.json")
    assert names == ["fields.xdmf", "mesh.msh", "radial.csv", "static.png", "summary.json"]
    import meshio

    with meshio.xdmf.TimeSeriesReader(str(out / "fields.xdmf")) as r:
        points, cells = r.read_points_cells()
        t, pd, cd = r.read_data(0)
    assert pd["displacement_um"].shape == (len(points), 2)
    assert "stress_nN_per_um" in cd
    s = json.loads((out / "summary.json").read_text())
    assert s["pattern"] == "donut" and s["strain_energy_pJ"] > 0
    assert not any(p.name.startswith(".") for p in tmp_path.iterdir())  # no staging left behind


@pytest.mark.parametrize("argv, needle", [
    (["static", "--area", "-5"], "area"),
    (["static", "--pattern", "star"], "--pattern"),
    (["static", "--lp", "abc"], "--lp"),
    (["static", "--nu-c", "0.7"], "nu_c"),
    (["static", "--pattern", "donut", "--inner-radius", "50"], "inner_radius"),
    (["simulate", "--dt", "0"], "dt"),
    (["simulate", "--t-end", "-400"], "t_end"),
    (["simulate", "--model", "plastic"], "--model"),
    (["simulate", "--preset", "nope"], "preset"),
    (["simulate", "--pa-region", "disc:1,2"], "--pa-region"),
])
def test_bad_input_one_line_exit_1_no_files(tmp_path, argv, needle):
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-m", "optocell.cli", *argv, "--out", str(out)],
                       capture_output=True, text=True, env={**os.environ, "PYTHONWARNINGS": "ignore"})
    assert p.returncode == 1, p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, p.stderr
    assert needle in lines[0]
    assert "Traceback" not in p.stderr
    assert not out.exists()


def test_simulate_contract_and_outputs(tmp_path, capsys):
    out = tmp_path / "sim"
    argv = ["simulate", "--pattern", "disc", "--area", "1000", "--lp", "3.75", "--sigma-back", "3.91",
            "--motor", "isotropic", "--model", "kelvin-voigt", "--profile", "double-sigmoid", "--sigma0", "1.8",
            "--t-act", "79", "--t-rel", "416", "--tau-act", "33", "--tau-rel", "60", "--t-start", "-300",
            "--t-end", "1000", "--dt", "1", "--mesh-size", H, "--out", str(out), "--json"]
    d = run_json(capsys, argv)
    for key in ("baseline_strain_energy_pJ", "peak_strain_energy_pJ", "peak_time_s", "relative_increase"):
        assert key in d
    assert d["relative_increase"] == pytest.approx(d["peak_strain_energy_pJ"] / d["baseline_strain_energy_pJ"] - 1)
    assert 150 < d["peak_time_s"] < 300
    assert d["sigma_max_kPa"] == pytest.approx(1.711, abs=2e-3)  # Table 3 prints 1.7
    with open(out / "energy.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == ["time_s", "sigma_act_kPa", "strain_energy_pJ", "total_force_nN"]
    assert len(rows) == 1301
    U = np.array([float(r["strain_energy_pJ"]) for r in rows])
    assert np.ptp(U[:300]) < 1e-12 * U[0]  # exact static baseline, no drift
    s = json.loads((out / "summary.json").read_text())
    assert s["inputs"]["sigma_back_kPa"] == 3.91 and "software" in s and "numpy" in s["software"]
    assert (out / "energy.png").stat().st_size > 1000


def test_simulate_full_and_reduced_agree(capsys):
    base = ["simulate", "--preset", "hazard", "--mesh-size", H, "--t-start", "-20", "--t-end", "300", "--json"]
    a = run_json(capsys, base + ["--backend", "full", "--no-progress"])
    b = run_json(capsys, base + ["--backend", "reduced"])
    assert b["peak_strain_energy_pJ"] == pytest.approx(a["peak_strain_energy_pJ"], rel=1e-9)
    assert b["baseline_strain_energy_pJ"] == pytest.approx(a["baseline_strain_energy_pJ"], rel=1e-9)


def test_simulate_fields_pulses_local(tmp_path, capsys):
    out = tmp_path / "s"
    d = run_json(capsys, ["simulate", "--preset", "disc-pulse-50ms", "--pulse-onsets", "0,400", "--pa-region",
                          "half:0,0", "--mesh-size", H, "--t-start", "-10", "--t-end", "800", "--dt", "2",
                          "--fields", "--fields-every", "100", "--out", str(out), "--json"])
    assert d["numerics"]["local_pa"] is True
    import meshio

    with meshio.xdmf.TimeSeriesReader(str(out / "fields.xdmf")) as r:
        r.read_points_cells()
        assert r.num_steps == len(range(0, 406, 100))


def test_viscous_reports_missing_steady_state(capsys):
    d = run_json(capsys, ["simulate", "--model", "viscous", "--profile", "none", "--mesh-size", H,
                          "--t-start", "-300", "--t-end", "10", "--json"])
    assert d["baseline_drift_relative"] > 0.1
    assert "no steady state" in d["baseline_treatment"]


def test_init_validate_and_run_config(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    assert main(["init", str(cfg)]) == 0
    assert main(["init", str(cfg)]) == 1  # refuses to overwrite
    assert main(["validate-config", str(cfg)]) == 0
    text = cfg.read_text().replace("sigma_back_kPa = 4.0", "sigma_back_kPa = 2.0").replace("t_end_s = 1000.0", "t_end_s = 100.0")
    text = text.replace("# mesh_size_um =", f"mesh_size_um = {H} #")
    cfg.write_text(text)
    capsys.readouterr()
    d = run_json(capsys, ["simulate", str(cfg), "--json"])
    assert d["inputs"]["sigma_back_kPa"] == 2.0 and d["inputs"]["t_end_s"] == 100.0
    d2 = run_json(capsys, ["simulate", str(cfg), "--sigma-back", "4", "--json"])  # flags override the file
    assert d2["baseline_strain_energy_pJ"] == pytest.approx(4 * d["baseline_strain_energy_pJ"], rel=1e-9)  # U ∝ σ²
    bad = tmp_path / "bad.toml"
    bad.write_text("[simulate]\nsigma_back_kPa = 'high'\n")
    assert main(["validate-config", str(bad)]) == 1
    bad.write_text("[simulate]\nsigmaback = 1\n")
    assert main(["validate-config", str(bad)]) == 1
    assert "unknown key 'sigmaback'" in capsys.readouterr().err


def test_demo_end_to_end(tmp_path):
    out = tmp_path / "demo"
    p = subprocess.run([sys.executable, "-m", "optocell.cli", "demo", "--out", str(out), "--mesh-size", "1.2", "--json"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert abs(d["static"]["relative_error"]) < 2e-3
    f, t = d["fit"]["fitted"], d["fit"]["truth"]
    assert f["sigma_back_kPa"] == pytest.approx(t["sigma_back_kPa"], rel=0.02)
    assert f["sigma0_kPa"] == pytest.approx(t["sigma0_kPa"], rel=0.1)
    for sub in ("static_disc_isotropic", "static_hazard", "timecourse", "fit"):
        assert (out / sub).is_dir()


def test_mesh_msh_has_named_physical_groups(tmp_path):
    from optocell.mesh import write_msh
    from optocell.patterns import hazard

    p = write_msh(hazard(1000), tmp_path / "h.msh", 1.5)
    text = p.read_text()
    for name in ("adhesive", "non_adhesive", "motor_Omega1", "motor_Omega2", "motor_Omega3"):
        assert f'"{name}"' in text


def test_image_driven_disc_reproduces_motor_y(tmp_path, capsys):
    """A disc mask + an actin image of fibres along y reproduce --motor y (issue 6) within 1 %."""
    pytest.importorskip("skimage")
    from optocell.imagefiles import write_image

    px = 0.25
    n = 200
    yy, xx = np.mgrid[0:n, 0:n]
    c = (n - 1) / 2
    R = math.sqrt(1000 / math.pi) / px
    write_image(tmp_path / "mask.png", (((xx - c) ** 2 + (yy - c) ** 2 <= R**2) * 255).astype(np.uint8))
    write_image(tmp_path / "actin.tif", (128 + 100 * np.cos(2 * np.pi * xx / 8)).astype(np.uint16))
    img = run_json(capsys, ["static", "--pattern-image", str(tmp_path / "mask.png"), "--pixel-size", str(px),
                            "--actin", str(tmp_path / "actin.tif"), "--lp", "4", "--sigma-back", "4", "--json"])
    ref = run_json(capsys, ["static", "--pattern", "disc", "--motor", "y", "--lp", "4", "--sigma-back", "4", "--json"])
    assert img["strain_energy_pJ"] == pytest.approx(ref["strain_energy_pJ"], rel=0.01)
    assert img["adhesive_area_um2"] == pytest.approx(1000, rel=0.01)


def test_top_level_api_docstring_example():
    import optocell as oc

    system = oc.build_system(oc.disc(1000), oc.Model(lp=3.75), motor="y", mesh_size_um=1.5)
    U = oc.solve_static(system, 3.91).strain_energy_pJ
    tc = oc.simulate(system, oc.Protocol(3.91, oc.DoubleSigmoid(1.8, 79, 416, 33, 60), "kelvin-voigt"))
    s = tc.summary()
    assert s["baseline_strain_energy_pJ"] == pytest.approx(U, rel=1e-10)
    assert s["peak_strain_energy_pJ"] > 2 * U
    with pytest.raises(AttributeError):
        oc.not_a_thing  # noqa: B018
