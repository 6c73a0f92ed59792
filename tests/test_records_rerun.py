"""Issue 19 "done when": a record alone reruns what wrote it (``optocell rerun fit.json``), in
its recorded folder, with the same numbers; a record without a command line is refused."""

from __future__ import annotations

import json
import logging

import numpy as np
import pytest

from optocell.cli import main

T = np.arange(-60.0, 400.0, 10.0)
NUMBERS = ("sigma_back_kPa", "sigma0_kPa", "sigma_max_kPa", "t_act_s", "tau_act_s", "stderr", "statistics",
           "area_um2", "adhesive_area_um2", "lp_um")


def test_rerun_fit_json_gives_the_same_numbers_from_another_folder(tmp_path, capsys, monkeypatch, caplog):
    work = tmp_path / "work"
    work.mkdir()
    u = 0.3 + 0.2 * np.exp(-((T - 120) / 90) ** 2) * (T > 0)
    (work / "c.csv").write_text("time_s,strain_energy_pJ\n" + "\n".join(f"{t:g},{e:.10g}" for t, e in zip(T, u)))
    monkeypatch.chdir(work)  # relative paths in the command line
    assert main(["fit", "c.csv", "--lp", "4", "--pa-time", "0", "--mesh-size", "3", "--profile", "rectangular",
                 "--pattern", "h", "--size", "45", "--no-plots", "--out", "a"]) == 0
    first = json.loads((work / "a" / "fit.json").read_text())
    monkeypatch.chdir(tmp_path)
    capsys.readouterr()
    assert main(["rerun", str(work / "a" / "fit.json"), "--out", "b"]) == 0
    assert "sigma0_kPa" in capsys.readouterr().out  # the fit's own printout
    again = json.loads((tmp_path / "b" / "fit.json").read_text())
    for k in NUMBERS:
        assert again[k] == first[k], k
    assert again["command_line"][:2] == ["optocell", "fit"] and again["command_line"][-2:] == ["--out",
                                                                                             str(tmp_path / "b")]
    assert again["working_directory"] == str(work)
    assert not [r for r in caplog.records if "changed" in r.getMessage()]
    (work / "c.csv").write_text((work / "c.csv").read_text() + "\n")  # the data file changes: said, run goes on
    assert main(["rerun", str(work / "a" / "fit.json"), "--out", str(tmp_path / "c")]) == 0
    assert [r for r in caplog.records if "data file 'c.csv' changed since the record was written" in r.getMessage()]


def test_rerun_simulate_summary(tmp_path, capsys):
    argv = ["simulate", "--mesh-size", "3", "--t-start", "-20", "--t-end", "100", "--dt", "2", "--no-plots",
            "--out", str(tmp_path / "s")]
    assert main(argv) == 0
    first = json.loads((tmp_path / "s" / "summary.json").read_text())
    assert main(["rerun", str(tmp_path / "s" / "summary.json"), "--out", str(tmp_path / "t")]) == 0
    again = json.loads((tmp_path / "t" / "summary.json").read_text())
    for k in ("baseline_strain_energy_pJ", "peak_strain_energy_pJ", "peak_time_s", "sigma_max_kPa"):
        assert again[k] == first[k], k


def test_rerun_refuses_a_record_without_command_line(tmp_path, capsys):
    rec = tmp_path / "old.json"
    rec.write_text(json.dumps({"command": "fit", "sigma0_kPa": 1.0}))
    assert main(["rerun", str(rec)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("optocell rerun: error: record:") and "command_line" in err[0]
    assert main(["rerun", str(tmp_path / "missing.json")]) == 1
    assert capsys.readouterr().err.strip().endswith("missing.json' not found")
