"""'optocell fit' end to end: JSON contract, outputs, one-line exit-1 errors that write nothing."""

from __future__ import annotations

import csv
import hashlib
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from optocell import analytic
from optocell.activation import DoubleSigmoid
from optocell.cli import main
from optocell.fit.data import write_curve_csv

from test_fit_helpers import real_trace, synthetic_curve

KEYS = ["sigma_back_kPa", "sigma0_kPa", "sigma_max_kPa", "t_act_s", "t_rel_s", "tau_act_s", "tau_rel_s"]
TRUTH = DoubleSigmoid(1.8, 79.0, 416.0, 33.0, 60.0)
BASE = ["--pattern", "disc", "--area", "500", "--motor", "y", "--model", "kelvin-voigt", "--profile", "double-sigmoid",
        "--mesh-size", "2"]


@pytest.fixture(scope="module")
def data_csv(tmp_path_factory):
    d = tmp_path_factory.mktemp("fitdata")
    curve, _ = synthetic_curve(real_trace(mesh_size_um=1.5, area_um2=500.0), "kelvin-voigt", TRUTH, 2.23, seed=4, dt=0.25)
    p = d / "curve.csv"
    write_curve_csv(p, curve)
    return p


def _run(capsys, argv):
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse errors (exit status 1 via the CLI's parser)
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_json_contract_and_outputs(capsys, data_csv, tmp_path):
    out_dir = tmp_path / "out"
    code, out, err = _run(capsys, ["fit", str(data_csv), *BASE, "--lp", "2.65", "--pa-time", "0", "--out", str(out_dir), "--json"])
    assert code == 0, err
    res = json.loads(out)
    for k in KEYS:
        assert isinstance(res[k], float)
        assert isinstance(res["stderr"][k], float) and res["stderr"][k] > 0
    assert set(res["stderr"]) == set(KEYS)
    assert abs(res["sigma_max_kPa"] - TRUTH.sigma_max_kPa) < 4 * res["stderr"]["sigma_max_kPa"] + 0.01
    assert abs(res["sigma_back_kPa"] - 2.23) < 0.03
    assert "ranking" not in res
    files = sorted(p.name for p in out_dir.iterdir() if p.name != ".optocell-manifest.json")
    assert files == ["fit.csv", "fit.json", "fit.png"]
    doc = json.loads((out_dir / "fit.json").read_text())
    assert doc["data"]["sha256"] == hashlib.sha256(data_csv.read_bytes()).hexdigest()
    assert {"optocell", "numpy", "scipy", "python"} <= set(doc["software"])
    assert doc["fit"]["parameters"]["t_rel_s"]["stderr"] == res["stderr"]["t_rel_s"]
    assert {"rss", "chi2_red", "aic", "bic"} <= set(doc["fit"]["statistics"])
    with open(out_dir / "fit.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert {"time_s", "strain_energy_pJ", "model_strain_energy_pJ", "residual_pJ", "sigma_act_kPa"} <= set(rows[0])
    r = [float(x["strain_energy_pJ"]) - float(x["model_strain_energy_pJ"]) - float(x["residual_pJ"]) for x in rows]
    assert max(abs(v) for v in r) < 1e-12


def test_select_ranking(capsys, data_csv, tmp_path):
    out_dir = tmp_path / "sel"
    code, out, err = _run(capsys, ["fit", str(data_csv), *BASE, "--lp", "2.65", "--select", "--out", str(out_dir), "--json"])
    assert code == 0, err
    res = json.loads(out)
    rk = res["ranking"]
    assert len(rk) == 9 and all(set(r) == {"model", "profile", "aic"} for r in rk)
    assert (rk[0]["model"], rk[0]["profile"]) == ("kelvin-voigt", "double-sigmoid")
    assert [r["aic"] for r in rk] == sorted(r["aic"] for r in rk)
    assert res["excluded"][0]["model"] == "viscous"
    assert {"selection.csv", "selection.png", "fit.json", "fit.csv", "fit.png"} == {p.name for p in out_dir.iterdir() if p.name != ".optocell-manifest.json"}
    with open(out_dir / "selection.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert rows[0]["model"] == "kelvin-voigt" and "delta_aic" in rows[0]


def test_human_output_and_preset(capsys, data_csv):
    # preset disc500: pattern disc, area 500 µm², l_p 2.65 µm, motor y, KV + double sigmoid
    code, out, err = _run(capsys, ["fit", str(data_csv), "--preset", "disc500", "--mesh-size", "2"])
    assert code == 0, err
    assert "sigma_max_kPa" in out and "kelvin-voigt" in out and "2.65" in out
    code, out, err = _run(capsys, ["fit", str(data_csv), "--preset", "disc500", "--mesh-size", "2", "--json"])
    res = json.loads(out)
    assert res["preset"] == "disc500" and res["lp_um"] == 2.65 and res["area_um2"] == 500.0


def test_lp_from_decay_profile(capsys, data_csv, tmp_path):
    r0 = analytic.radius_from_area(500.0)
    d = np.linspace(0, 10, 21)
    u = np.abs(analytic.displacement(r0 - d, r0, 2.65, 2.23))
    p = tmp_path / "decay.csv"
    p.write_text("distance_um,displacement_um\n" + "\n".join(f"{a},{b}" for a, b in zip(d, u)))
    code, out, err = _run(capsys, ["fit", str(data_csv), *BASE, "--decay", str(p), "--json"])
    assert code == 0, err
    res = json.loads(out)
    assert res["lp_um"] == pytest.approx(2.65, rel=1e-4) and res["lp_source"].startswith("decay")


def _bad_cases(data_csv, tmp_path):
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    nocol = tmp_path / "nocol.csv"
    nocol.write_text("time_s,energy\n0,1\n")
    repeated = tmp_path / "repeated.csv"
    repeated.write_text("time_s,strain_energy_pJ\n" + "\n".join(f"{t},0.1" for t in [-30, -10, -10, 0, 10, 20, 30, 40, 50, 60]))
    d = str(data_csv)
    return [
        (["fit", d, *BASE, "--lp", "2.65", "--area", "-5"], "--area"),
        (["fit", d, *BASE, "--lp", "0"], "--lp"),
        (["fit", d, *BASE, "--lp", "2.65", "--mesh-size", "nan"], "--mesh-size"),
        (["fit", d, *BASE, "--lp", "2.65", "--model", "viscous"], "--model"),
        (["fit", d, *BASE, "--lp", "2.65", "--model", "plastic"], "--model"),
        (["fit", d, *BASE, "--lp", "2.65", "--profile", "gaussian"], "--profile"),
        (["fit", d, *BASE, "--preset", "disc2000"], "preset"),
        (["fit", d, *BASE], "lp"),
        (["fit", d, *BASE, "--lp", "2.65", "--decay", d], "--lp"),
        (["fit", d, *BASE, "--lp", "2.65", "--pa-time", "-1000"], "pa-time"),
        (["fit", str(empty), *BASE, "--lp", "2.65"], "empty.csv"),
        (["fit", str(nocol), *BASE, "--lp", "2.65"], "nocol.csv: missing column(s) or ambiguous ones: energy: column 'energy'"),
        (["fit", str(repeated), *BASE, "--lp", "2.65"], "time_s: time -10 s appears twice"),
        (["fit", str(tmp_path / "missing.csv"), *BASE, "--lp", "2.65"], "missing.csv: file not found"),
    ]


def test_bad_input_exit_1_one_line_nothing_written(capsys, data_csv, tmp_path):
    for argv, name in _bad_cases(data_csv, tmp_path):
        out_dir = tmp_path / f"out_{abs(hash(tuple(argv)))}"
        code, out, err = _run(capsys, [*argv, "--out", str(out_dir), "--json"])
        assert code == 1, (argv, err)
        lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("WARNING")]
        assert len(lines) == 1, err
        assert name in lines[0], (name, lines[0])
        assert out == ""
        assert not out_dir.exists(), argv


def test_out_is_a_file(capsys, data_csv, tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    code, out, err = _run(capsys, ["fit", str(data_csv), *BASE, "--lp", "2.65", "--out", str(f)])
    assert code == 1 and "--out" in err and f.read_text() == "x"


def test_subprocess_exit_code(data_csv, tmp_path):
    exe = Path(sys.executable).with_name("optocell")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "optocell.cli"]
    p = subprocess.run([*cmd, "fit", str(data_csv), *BASE, "--lp", "2.65", "--model", "viscous"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 1
    assert p.stderr.count("\n") == 1 and "steady state" in p.stderr and "Traceback" not in p.stderr


def test_long_table_through_the_cli(capsys, tmp_path):
    """A per-cell long table: population mean ± std is built and fitted."""

    tr = real_trace(mesh_size_um=2.0, area_um2=500.0)
    tg = np.linspace(-100.0, 900.0, 1001)
    t = np.arange(-100.0, 901.0, 10.0)
    rng = np.random.default_rng(0)
    rows = ["cell_id,condition,time_s,strain_energy_pJ,pa_time_s"]
    for k in range(5):
        sb = 2.23 * (1 + 0.05 * rng.standard_normal())
        U = np.interp(t, tg, tr("kelvin-voigt", tg, sb, TRUTH.sample(tg, 1.0)))
        U *= 1 + 0.03 * rng.standard_normal(t.size)
        rows += [f"cell{k},disc,{a},{b},0" for a, b in zip(t, U)]
    p = tmp_path / "cells.csv"
    p.write_text("\n".join(rows))
    code, out, err = _run(capsys, ["fit", str(p), *BASE, "--lp", "2.65", "--json"])
    assert code == 0, err
    res = json.loads(out)
    assert abs(res["sigma_back_kPa"] - 2.23) < 0.15
    assert abs(res["sigma_max_kPa"] - TRUTH.sigma_max_kPa) < 0.2
