"""Issue 19 item 2: one message per finding, naming the fit it is about; advice never names an
option already in use; an exact fit skips the residual diagnostics; RSS without error bars is
labelled as such (the old ``chi2_red`` key kept)."""

from __future__ import annotations

import csv
import json
import logging

import numpy as np
import pytest

from optocell.cli import main

BASE = ["--lp", "4", "--pa-time", "0", "--mesh-size", "3", "--no-plots"]


@pytest.fixture(scope="module")
def curve(tmp_path_factory):
    """A noise-free double-sigmoid curve of the default disc (every 10 s)."""
    d = tmp_path_factory.mktemp("curve")
    assert main(["simulate", "--mesh-size", "3", "--lp", "4", "--t-start", "-100", "--t-end", "600", "--dt", "1",
                 "--no-plots", "--out", str(d / "sim")]) == 0
    rows = list(csv.DictReader(open(d / "sim" / "energy.csv")))[::10]
    p = d / "c.csv"
    p.write_text("time_s,strain_energy_pJ\n" + "\n".join(f"{r['time_s']},{r['strain_energy_pJ']}" for r in rows))
    return p


def _warnings(caplog):
    return [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]


def test_exact_fit_skips_the_residual_diagnostics(curve, tmp_path, capsys, caplog):
    assert main(["fit", str(curve), *BASE, "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "exact fit (round-off level; diagnostics skipped)" in out and "SYSTEMATIC" not in out
    assert "warning:" not in out and not _warnings(caplog)
    doc = json.loads((tmp_path / "o" / "fit.json").read_text())
    assert doc["residual_diagnostics"]["exact"] is True and doc["residual_diagnostics"]["systematic"] is False
    st = doc["statistics"]
    assert doc["fit"]["statistics"] == st
    assert st["weighted"] is False and st["rss_per_dof_pJ2"] == st["chi2_red"] and st["rss_pJ2"] == st["rss"]
    assert st["noise_estimate_pJ"] == pytest.approx(st["chi2_red"] ** 0.5)
    assert "rss_per_dof_pJ2" in out and "(unweighted: no std/sem column)" in out and "chi2_red" not in out


def test_a_systematic_misfit_is_reported_once_naming_its_fit(curve, capsys, caplog):
    assert main(["fit", str(curve), *BASE, "--profile", "rectangular"]) == 0
    out = capsys.readouterr().out
    lines = [ln for ln in out.splitlines() if "systematic misfit" in ln]
    assert len(lines) == 1 and lines[0].startswith("warning: kelvin-voigt + rectangular fit: residuals: systematic")
    assert lines[0].endswith("try --baseline-drift linear or another --model/--profile (--select)")
    assert not [w for w in _warnings(caplog) if "systematic" in w]  # not again on stderr


def test_json_mode_logs_the_finding_once(curve, capsys, caplog):
    assert main(["fit", str(curve), *BASE, "--profile", "rectangular", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    logged = [w for w in _warnings(caplog) if "systematic" in w]
    assert len(logged) == 1 and logged[0].startswith("kelvin-voigt + rectangular fit: residuals")
    assert [w for w in doc["warnings"] if "systematic" in w]


def test_advice_never_names_an_option_in_use(curve, capsys, caplog):
    from optocell.fit.diagnostics import advice

    assert "--baseline-drift" not in advice(("baseline_drift",)) and "--select" in advice(("baseline_drift",))
    assert "--select" not in advice(("select",)) and "--baseline-drift linear" in advice(("select",))
    both = advice(("select", "baseline_drift"))
    assert "--select" not in both and "--baseline-drift" not in both
    assert main(["fit", str(curve), *BASE, "--profile", "rectangular", "--baseline-drift", "linear"]) == 0
    out = capsys.readouterr().out
    lines = [ln for ln in out.splitlines() if "systematic misfit" in ln]
    assert lines and all("--baseline-drift" not in ln for ln in lines)
