"""Command line of issue 12: lab exports, half-cell PA, pulses, drift, model options,
batch --select per condition; bad files give one line, exit 1, nothing written."""

from __future__ import annotations

import json

import numpy as np
import pytest

from optocell.activation import DoubleSigmoid
from optocell.cli import main
from optocell.fit.forward import build_trace
from optocell.mesh import HalfPlane

TRUTH = DoubleSigmoid(1.8, 79.0, 416.0, 33.0, 60.0)
SB, LP, PA = 2.23, 2.65, 1200.0
T = np.arange(0, 41) * 60.0  # one frame per minute, PA at 20 min
# area 600: a system of its own (the reduced model cache of the 500 µm² disc is shared with the engine tests)
BASE = ["--pattern", "disc", "--area", "600", "--lp", str(LP), "--mesh-size", "2.0", "--pa-time", str(PA)]


def _run(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def _curve(trace, profile=TRUTH, seed=0, drift=0.0):
    tg = np.arange(T[0], T[-1] + 0.5, 0.5)
    U = np.asarray(trace("kelvin-voigt", tg, SB, profile.with_onset(PA).sample(tg, 0.5)))
    u = np.interp(T, tg, U) + drift * (T - PA)
    return u * (1 + 0.02 * np.random.default_rng(seed).standard_normal(T.size))


@pytest.fixture(scope="module")
def lab_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("lab")
    from decimal import Decimal

    u = [Decimal(f"{e:.9g}") for e in _curve(build_trace("disc", 600.0, LP, "y", mesh_size_um=1.5))]
    (d / "cells.csv").write_text('"Time (min)","Energy (J)"\n' + "\n".join(f"{int(t // 60)},{e.scaleb(-12)}" for t, e in zip(T, u)))
    (d / "frames.csv").write_text("frame;strain_energy_fJ\n" + "\n".join(
        f"{int(t // 60)};{str(e.scaleb(3)).replace('.', ',')}" for t, e in zip(T, u)))
    (d / "plain.csv").write_text("time_s,strain_energy_pJ\n" + "\n".join(f"{int(t)},{e}" for t, e in zip(T, u)))
    uh = _curve(build_trace("disc", 600.0, LP, "y", mesh_size_um=1.5, pa_region=HalfPlane(0.0, 0.0)), seed=1)
    (d / "half.csv").write_text("time_min\tstrain_energy_pJ\n" + "\n".join(f"{int(t // 60)}\t{e:.9g}" for t, e in zip(T, uh)))
    return d


def test_natural_headers_and_frames_give_the_same_fit(capsys, lab_files, tmp_path):
    code, out, err = _run(capsys, ["fit", str(lab_files / "cells.csv"), "--time-col", "Time (min)", "--energy-col",
                                   "Energy (J)", *BASE, "--out", str(tmp_path / "a"), "--json"])
    assert code == 0, err
    a = json.loads(out)
    code, out, err = _run(capsys, ["fit", str(lab_files / "frames.csv"), "--frame-interval", "60", *BASE, "--json"])
    assert code == 0, err
    b = json.loads(out)
    code, out, err = _run(capsys, ["fit", str(lab_files / "plain.csv"), *BASE, "--json"])
    c = json.loads(out)
    for k in ("sigma_back_kPa", "sigma0_kPa", "sigma_max_kPa", "t_act_s", "t_rel_s", "tau_act_s", "tau_rel_s"):
        assert b[k] == pytest.approx(a[k], rel=1e-9) and c[k] == pytest.approx(a[k], rel=1e-9), k
    doc = json.loads((tmp_path / "a" / "fit.json").read_text())
    assert doc["data"]["file_name"] == "cells.csv" and len(doc["data"]["sha256"]) == 64
    assert [c["unit"] for c in doc["data"]["conversions"]] == ["min", "J"]
    assert doc["fit"]["residual_diagnostics"]["systematic"] is False
    assert {p.name for p in (tmp_path / "a").iterdir() if not p.name.startswith(".")} == {"fit.json", "fit.csv", "fit.png"}


def test_half_cell_pa_from_the_command_line(capsys, lab_files):
    code, out, err = _run(capsys, ["fit", str(lab_files / "half.csv"), *BASE, "--pa-region", "half:0,0", "--json"])
    assert code == 0, err
    r = json.loads(out)
    assert abs(r["sigma_max_kPa"] - TRUTH.sigma_max_kPa) <= 4 * r["stderr"]["sigma_max_kPa"], r
    code, out, err = _run(capsys, ["fit", str(lab_files / "half.csv"), *BASE, "--json"])
    g = json.loads(out)
    assert g["sigma0_kPa"] < 0.7 * r["sigma0_kPa"]  # fitted as global PA: far too low


def test_select_headline_is_aic_winner(capsys, lab_files):
    code, out, err = _run(capsys, ["fit", str(lab_files / "plain.csv"), *BASE, "--model", "elastic", "--profile",
                                   "rectangular", "--select", "--dt", "10"])
    assert code == 0, err
    assert "AIC winner" in out
    first = out.splitlines()[0]
    assert "headline" in first and "AIC winner" in first
    # the data were made with Kelvin-Voigt + double sigmoid: that generating model wins, the
    # headline and the summary report it, and the requested combination's rank is its row
    import re

    assert "AIC winner of 9 combinations (--select): kelvin-voigt + double-sigmoid;" in first, first
    summary = dict(ln.split(None, 1) for ln in out.splitlines()[1:4])
    assert summary["model"].strip() == "kelvin-voigt" and summary["profile"].strip() == "double-sigmoid"
    rank = int(re.search(r"requested elastic \+ rectangular ranks (\d) of 9", first).group(1))
    rows = {int(m.group(1)): m.group(2).split()[:2] for m in re.finditer(r"^\s+(\d)\. (.+)$", out, re.M)}
    assert sorted(rows) == list(range(1, 10)) and rows[1] == ["kelvin-voigt", "double-sigmoid"]
    assert rows[rank] == ["elastic", "rectangular"]


def test_substrate_option_changes_the_model(capsys, lab_files):
    _, out, _ = _run(capsys, ["fit", str(lab_files / "plain.csv"), *BASE, "--json"])
    code, out20, err = _run(capsys, ["fit", str(lab_files / "plain.csv"), *BASE, "--E-s", "20", "--json"])
    assert code == 0, err
    a, b = json.loads(out), json.loads(out20)
    # a stiffer substrate stores less energy per stress: the same energies need a larger σ_back
    assert b["sigma_back_kPa"] > 1.05 * a["sigma_back_kPa"]


def test_bad_files_one_line_exit_1_nothing_written(capsys, tmp_path):
    cases = {
        "empty.csv": "",
        "nocols.csv": "Zeit;Energie\n0;1\n",
        "ragged.csv": "time_s;strain_energy_pJ\n0;1\n60;1;2\n",
        "inf.csv": "time_s,strain_energy_pJ\n" + "\n".join(f"{t},{'inf' if t == 600 else 1}" for t in range(0, 2400, 60)),
        "dup.csv": "time_s,strain_energy_pJ\n" + "\n".join(f"{t},1" for t in [0, 60, 60] + list(range(120, 2400, 60))),
        "twice.csv": "time_s,strain_energy_pJ,time_s\n0,1,0\n",
        "frames.csv": "frame,strain_energy_pJ\n0,1\n",
        "nohead.csv": "0,1\n60,1\n",
    }
    for name, text in cases.items():
        p = tmp_path / name
        p.write_text(text)
        out_dir = tmp_path / f"out_{name}"
        code, out, err = _run(capsys, ["fit", str(p), *BASE, "--out", str(out_dir)])
        lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("WARNING")]
        assert code == 1 and len(lines) == 1 and name in lines[0], (name, err)
        assert not out_dir.exists() and out == ""
    u16 = tmp_path / "u16.csv"
    u16.write_bytes(("time_s,strain_energy_pJ\n" + "\n".join(f"{t},1" for t in range(0, 2400, 60))).encode("utf-16"))
    code, out, err = _run(capsys, ["fit", str(u16), *BASE, "--json"])
    assert code == 0, err


def test_analyze_energy_reads_lab_exports(capsys, tmp_path):
    rows = ["Cell;Condition;Time (min);Strain energy (fJ)"]
    for cond, k in (("ctrl", 1.0), ("drug", 1.5)):
        for c in range(3):
            rows += [f"{cond}{c};{cond};{m};{str(round(100 * k * (1 + (m >= 20) * (0.3 + 0.05 * c)), 3)).replace('.', ',')}"
                     for m in range(40)]
    p = tmp_path / "e.csv"
    p.write_text("\n".join(rows))
    code, out, err = _run(capsys, ["analyze", "energy", str(p), "--pa-time", "1200", "--json"])
    assert code == 0, err
    r = json.loads(out)
    cells = {c["cell_id"]: c for c in r["cells"]}
    assert len(cells) == 6
    # 100 fJ baseline = 0.1 pJ; increase 30 % (+5 % per cell index)
    assert cells["ctrl0"]["baseline_pJ"] == pytest.approx(0.1) and cells["ctrl1"]["increase_pJ"] == pytest.approx(0.035)


def test_analyze_decay_output_feeds_fit_decay(capsys, lab_files, tmp_path):
    """`analyze decay` writes signed distances (< 0 outside the cell); `fit --decay` takes the
    file as it is and finds the same l_p as the analysis' own model fit."""
    assert _run(capsys, ["analyze", "samples", "--out", str(tmp_path / "s")])[0] == 0
    code, out, err = _run(capsys, ["analyze", "decay", str(tmp_path / "s" / "displacement.csv"), "--pattern", "disc",
                                   "--area", "1000", "--out", str(tmp_path / "d"), "--json"])
    assert code == 0, err
    lp_analysis = json.loads(out)["model_lp_um"]
    profile = tmp_path / "d" / "decay_profile.csv"
    assert "-" in profile.read_text().splitlines()[1].split(",")[0]  # negative distances present
    argv = ["fit", str(lab_files / "plain.csv"), *[a for a in BASE if a not in ("--lp", str(LP))]]
    argv[argv.index("--area") + 1] = "1000"
    code, out, err = _run(capsys, [*argv, "--decay", str(profile), "--json"])
    assert code == 0, err
    r = json.loads(out)
    assert r["lp_source"].startswith("decay") and r["lp_um"] == pytest.approx(lp_analysis, rel=1e-5)


def test_drift_option_on_the_command_line(capsys, lab_files):
    code, out, err = _run(capsys, ["fit", str(lab_files / "plain.csv"), *BASE, "--baseline-drift", "linear", "--json"])
    assert code == 0, err
    d = json.loads(out)["baseline_drift"]
    assert d["model"] == "linear" and abs(d["slope_pJ_per_s"]) <= 3 * d["stderr_pJ_per_s"]  # the data do not drift
    code, out, err = _run(capsys, ["fit", str(lab_files / "plain.csv"), *BASE, "--baseline-drift", "quadratic"])
    assert code == 1 and "--baseline-drift" in err and len(err.strip().splitlines()) == 1


def test_fit_select_builds_each_laws_forward_model_once(capsys, lab_files, monkeypatch):
    """`fit --select`: the fitted law's forward model is reused by the selection (one build per law)."""
    from optocell.fit.forward import Forward
    from optocell.laws import FIT_LAWS

    made = []
    init = Forward.__init__

    def counted(self, *a, **k):
        made.append(a[1] if len(a) > 1 else k.get("law"))
        init(self, *a, **k)

    monkeypatch.setattr(Forward, "__init__", counted)
    code, out, err = _run(capsys, ["fit", str(lab_files / "plain.csv"), *BASE, "--select", "--dt", "10", "--json"])
    assert code == 0, err
    assert sorted(made) == sorted(FIT_LAWS) and len(json.loads(out)["ranking"]) == 9
