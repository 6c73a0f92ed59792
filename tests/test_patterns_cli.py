"""Issue 11 from the command line: the H pattern with an anisotropic motor, pattern files,
pattern show/export, --pa-motor, configs and sweeps; bad input is one line, exit 1, nothing written."""

from __future__ import annotations

import json

import pytest

from optocell.cli import main as _main

DONE = ["static", "--pattern", "h", "--size", "45", "--arm-width", "5", "--motor", "aic:0.4", "--lp", "3.2574",
        "--E-s", "20", "--h-s", "1e9", "--L-c", "50", "--sigma-back", "6.5"]
FAST = ["--mesh-size", "1.5"]


def main(argv) -> int:
    try:
        return _main(argv)
    except SystemExit as exc:  # argparse errors
        return int(exc.code)


def run_json(capsys, argv):
    code = main(argv + ["--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out)


@pytest.fixture(scope="module")
def h_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("h")
    assert main(["pattern", "export", "h", "--size", "45", "--arm-width", "5", "--out", str(d / "h.geojson")]) == 0
    return d / "h.geojson"


def test_done_command_and_pattern_file(capsys, h_file):
    named = run_json(capsys, DONE + FAST)
    fromfile = run_json(capsys, ["static", "--pattern-file", str(h_file)] + DONE[7:] + FAST)
    assert named["adhesive_area_um2"] == pytest.approx(625.0, abs=1e-9)
    assert named["motor"] == "aic:0.4" and named["motor_tensor"] == [[1.0, 0.0], [0.0, pytest.approx(0.6 / 1.4)]]
    assert named["pa_motor_tensor"] == named["motor_tensor"]
    for k in ("strain_energy_pJ", "cell_area_um2", "adhesive_area_um2", "total_force_nN"):
        assert fromfile[k] == pytest.approx(named[k], rel=1e-9, abs=0), k
    assert fromfile["n_dofs"] == named["n_dofs"]


def test_cli_tensors_equal_named_motors(capsys):
    base = ["static", "--pattern", "h", "--size", "45", "--lp", "3", "--sigma-back", "4"] + FAST
    U = {m: run_json(capsys, base + ["--motor", m])["strain_energy_pJ"] for m in
         ("x", "tensor:1,0,0", "y", "tensor:0,1,0", "isotropic", "tensor:0.5,0.5,0", "aic:0")}
    assert U["tensor:1,0,0"] == pytest.approx(U["x"], rel=1e-12)
    assert U["tensor:0,1,0"] == pytest.approx(U["y"], rel=1e-12)
    assert U["tensor:0.5,0.5,0"] == pytest.approx(U["isotropic"] / 4, rel=1e-12)
    assert U["aic:0"] == pytest.approx(U["isotropic"], rel=1e-12)


@pytest.mark.parametrize("argv, word", [
    (["--motor", "tensor:1,1,2"], "motor"),
    (["--motor", "tensor:1,nan,0"], "motor"),
    (["--motor", "aic:1"], "motor"),
    (["--pa-motor", "tensor:-1,0,0"], "pa_motor"),
    (["--size", "-3"], "size"),
    (["--arm-width", "30"], "arm_width"),
])
def test_bad_tensors_and_sizes_exit_1_nothing_written(tmp_path, capsys, argv, word):
    out = tmp_path / "out"
    code = main(["static", "--pattern", "h", "--size", "45"] + argv + ["--out", str(out)])
    err = capsys.readouterr().err
    assert code == 1
    assert len(err.strip().splitlines()) == 1 and word in err and "Traceback" not in err
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_bad_geometry_exit_1_nothing_written(tmp_path, capsys):
    bad = tmp_path / "bow.geojson"
    bad.write_text(json.dumps({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {"role": "adhesive"},
        "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [10, 10], [10, 0], [0, 10], [0, 0]]]}}]}))
    for argv in (["static", "--pattern-file", str(bad), "--out", str(tmp_path / "o")],
                 ["pattern", "show", str(bad), "--out", str(tmp_path / "o")],
                 ["pattern", "export", str(bad), "--out", str(tmp_path / "o.geojson")]):
        code = main(argv)
        err = capsys.readouterr().err
        assert code == 1 and len(err.strip().splitlines()) == 1 and "pattern_file" in err.replace("-", "_") and "invalid" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bow.geojson"]


def test_pattern_show_and_export(tmp_path, capsys, h_file):
    d = run_json(capsys, ["pattern", "show", "h", "--size", "45", "--arm-width", "5", "--mesh-size", "1.5",
                          "--out", str(tmp_path / "show")])
    assert sorted(p.name for p in (tmp_path / "show").iterdir() if not p.name.startswith(".")) == ["pattern.json", "pattern.png"]
    assert d["adhesive_area_um2"] == pytest.approx(625.0) and d["mesh_adhesive_area_um2"] == pytest.approx(625.0)
    # the mesh shown is the mesh a run uses: the same triangles and P2 unknowns as static's
    st = run_json(capsys, ["static", "--pattern", "h", "--size", "45", "--arm-width", "5", "--mesh-size", "1.5"])
    assert (d["n_triangles"], d["n_dofs"]) == (st["n_triangles"], st["n_dofs"]) and d["n_triangles"] > 100
    f = run_json(capsys, ["pattern", "show", str(h_file), "--mesh-size", "1.5", "--out", str(tmp_path / "show2")])
    assert f["adhesive_area_um2"] == pytest.approx(625.0) and f["n_triangles"] == d["n_triangles"]
    e = run_json(capsys, ["pattern", "export", "crossbow", "--area", "1200", "--out", str(tmp_path / "cb.geojson")])
    assert e["outline_area_um2"] == pytest.approx(1200.0)
    assert json.loads((tmp_path / "cb.geojson").read_text())["type"] == "FeatureCollection"


def test_pa_motor_in_simulate_and_config(tmp_path, capsys):
    sim = ["simulate", "--pattern", "h", "--size", "45", "--motor", "aic:0.4", "--lp", "3.2574", "--sigma-back", "6.5",
           "--t-start", "-50", "--t-end", "400", "--dt", "2"] + FAST
    a = run_json(capsys, sim + ["--pa-motor", "isotropic"])
    b = run_json(capsys, sim)
    sa, sb = a["system"], b["system"]
    assert sa["pa_motor"] == "isotropic" and sa["pa_motor_tensor"] == [[1.0, 0.0], [0.0, 1.0]]
    assert sb["pa_motor"] == "aic:0.4"
    (tmp_path / "c.toml").write_text('[simulate]\npattern = "h"\nsize_um = 45\nmotor = "aic:0.4"\npa_motor = "isotropic"\n'
                                     'lp_um = 3.2574\nsigma_back_kPa = 6.5\nt_start_s = -50\nt_end_s = 400\ndt_s = 2\n'
                                     'mesh_size_um = 1.5\n')
    c = run_json(capsys, ["simulate", str(tmp_path / "c.toml")])
    assert c["system"]["pa_motor"] == "isotropic"
    for k in ("baseline_strain_energy_pJ", "peak_strain_energy_pJ"):
        assert c[k] == pytest.approx(a[k], rel=1e-12)
    # isotropic PA on the anisotropic background differs from aic PA
    assert abs(a["peak_strain_energy_pJ"] - b["peak_strain_energy_pJ"]) > 1e-4 * b["peak_strain_energy_pJ"]
    assert a["baseline_strain_energy_pJ"] == pytest.approx(b["baseline_strain_energy_pJ"], rel=1e-9)


def _h_curve(path):
    import numpy as np

    import optocell as oc

    p = oc.make_pattern("h", size_um=45.0, arm_width_um=5.0)
    s = oc.build_system(p, oc.Model(lp=3.2574), "aic:0.4", 1.5, pa_motor="isotropic")
    tc = oc.simulate(s, oc.Protocol(6.5, oc.DoubleSigmoid(1.8, 79, 416, 33, 60), "kelvin-voigt", -100, 800, 1.0))
    return tc.time_s[::10], tc.strain_energy_pJ[::10]


def test_fit_and_batch_on_h_with_pa_motor(tmp_path, capsys):
    t, U = _h_curve(tmp_path)
    with open(tmp_path / "h.csv", "w") as f:
        f.write("time_s,strain_energy_pJ\n" + "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(t, U)))
    opts = ["--pattern", "h", "--size", "45", "--arm-width", "5", "--motor", "aic:0.4", "--pa-motor", "isotropic",
            "--lp", "3.2574", "--mesh-size", "1.5"]
    d = run_json(capsys, ["fit", str(tmp_path / "h.csv")] + opts)
    assert d["sigma0_kPa"] == pytest.approx(1.8, rel=1e-6) and d["sigma_back_kPa"] == pytest.approx(6.5, rel=1e-6)
    assert d["pa_motor"] == "isotropic" and d["motor_tensor"][1][1] == pytest.approx(0.6 / 1.4)
    # the same curve fitted with the PA along the background's tensor gives another σ0
    d2 = run_json(capsys, ["fit", str(tmp_path / "h.csv")] + opts[:-6] + ["--lp", "3.2574", "--mesh-size", "1.5"])
    assert abs(d2["sigma0_kPa"] - 1.8) > 1e-3
    with open(tmp_path / "cells.csv", "w") as f:
        f.write("cell_id,condition,time_s,strain_energy_pJ\n" + "".join(f"c1,h,{float(a)!r},{float(b)!r}\n" for a, b in zip(t, U)))
    assert main(["batch", str(tmp_path / "cells.csv")] + opts + ["--out", str(tmp_path / "b"), "--workers", "1",
                                                                 "--no-plot", "--no-progress"]) == 0
    capsys.readouterr()
    import csv

    rows = list(csv.DictReader(open(tmp_path / "b" / "cells.csv")))
    assert rows[0]["status"] == "ok" and float(rows[0]["sigma0_kPa"]) == pytest.approx(1.8, rel=1e-5)
    # the same options per condition, from a --conditions map (keys with units)
    (tmp_path / "map.toml").write_text('[conditions.h]\npattern = "h"\nsize_um = 45\narm_width_um = 5\n'
                                       'motor = "aic:0.4"\npa_motor = "isotropic"\nlp_um = 3.2574\nmesh_size_um = 1.5\n')
    assert main(["batch", str(tmp_path / "cells.csv"), "--lp", "4", "--conditions", str(tmp_path / "map.toml"),
                 "--out", str(tmp_path / "b2"), "--workers", "1", "--no-plot", "--no-progress"]) == 0
    capsys.readouterr()
    rows2 = list(csv.DictReader(open(tmp_path / "b2" / "cells.csv")))
    assert float(rows2[0]["sigma0_kPa"]) == pytest.approx(float(rows[0]["sigma0_kPa"]), rel=1e-9)


def test_sweep_over_motor_tensors_on_h(tmp_path, capsys):
    (tmp_path / "s.toml").write_text('[sweep]\nmode = "list"\n[base]\npattern = "h"\nsize_um = 45\narm_width_um = 5\n'
                                     'sigma_back = 4.0\nlp = 3\nprofile = "none"\nmesh_size = 1.5\n'
                                     '[[runs]]\nmotor = "isotropic"\n[[runs]]\nmotor = "tensor:0.5,0.5,0"\n'
                                     '[[runs]]\nmotor = "aic:0.4"\npa_motor = "isotropic"\n')
    assert main(["sweep", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o"), "--workers", "1", "--no-plot"]) == 0
    capsys.readouterr()
    import csv

    rows = list(csv.DictReader(open(tmp_path / "o" / "sweep.csv")))
    assert [r["status"] for r in rows] == ["ok"] * 3
    U = [float(r["baseline_strain_energy_pJ"]) for r in rows]
    assert U[1] == pytest.approx(U[0] / 4, rel=1e-12)
    assert float(rows[0]["adhesive_area_um2"]) == pytest.approx(625.0)
    (tmp_path / "bad.toml").write_text('[sweep]\nmode = "list"\n[base]\npattern = "h"\n[[runs]]\nmotor = "tensor:1,1,5"\n')
    assert main(["sweep", str(tmp_path / "bad.toml"), "--out", str(tmp_path / "o2"), "--workers", "1"]) == 1
    err = capsys.readouterr().err
    assert "motor" in err and "positive semi-definite" in err and not (tmp_path / "o2").exists()
