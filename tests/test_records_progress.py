"""Issue 19 item 7: progress on stderr for long work (fit, --select, batch start-up), off with
--quiet/--no-progress, with --json and when stderr is not a terminal."""

from __future__ import annotations

import numpy as np
import pytest

import optocell.cli.common as common
from optocell.cli import main

T = np.arange(-60.0, 400.0, 10.0)


@pytest.fixture
def data(tmp_path):
    u = 0.3 + 0.2 * np.exp(-((T - 120) / 90) ** 2) * (T > 0)
    p = tmp_path / "c.csv"
    p.write_text("time_s,strain_energy_pJ\n" + "\n".join(f"{t:g},{e:.10g}" for t, e in zip(T, u)))
    return p


FIT = ["--lp", "4", "--pa-time", "0", "--mesh-size", "3", "--profile", "rectangular", "--no-plots"]


def test_fit_shows_its_stages_on_a_terminal(data, capsys, monkeypatch):
    monkeypatch.setattr(common, "is_terminal", lambda stream=None: True)
    assert main(["fit", str(data), *FIT]) == 0
    err = capsys.readouterr().err
    assert "fit: " in err and "mesh and operators" in err and "kelvin-voigt + rectangular" in err
    for flags in (["--quiet"], ["--no-progress"], ["--json"]):
        assert main(["fit", str(data), *FIT, *flags]) == 0
        assert "fit: " not in capsys.readouterr().err, flags


def test_fit_select_counts_every_combination(data, capsys, monkeypatch):
    monkeypatch.setattr(common, "is_terminal", lambda stream=None: True)
    assert main(["fit", str(data), *FIT, "--select", "--model", "elastic"]) == 0
    err = capsys.readouterr().err
    assert "/10 " in err and "--select: maxwell + double-sigmoid done" in err and "10/10" in err


def test_no_bar_when_stderr_is_not_a_terminal(data, capsys):
    assert main(["fit", str(data), *FIT]) == 0  # pytest's captured stderr is no terminal
    assert "fit: " not in capsys.readouterr().err
    assert not common.Progress("cell").enabled


def test_batch_bar_starts_before_the_first_cell(tmp_path, data):
    from optocell.batch.cells import run_batch

    rows = ["cell_id,condition,time_s,strain_energy_pJ"] + [f"a,x,{line}" for line in data.read_text().splitlines()[1:]]
    (tmp_path / "cells.csv").write_text("\n".join(rows))
    calls = []
    run_batch(tmp_path / "cells.csv", tmp_path / "out", {"lp": 4.0, "pa_time": 0.0, "mesh_size": 3.0,
                                                          "profile": "rectangular"},
              progress=lambda d, n: calls.append((d, n)), plot=False)
    assert calls == [(0, 1), (1, 1)]


def test_map_fit_shows_its_stages_on_a_terminal(tmp_path, capsys, monkeypatch):
    """A cold map fit (mesh + l_p basis, several seconds) shows its stages; --quiet/--json do not."""
    from pathlib import Path

    ex = Path(__file__).resolve().parents[1] / "examples" / "data" / "map_fit_synthetic"
    argv = ["map", "fit", str(ex / "maps.npz"), "--mask", str(ex / "mask.npy"), "--E-s", "10", "--nu-s", "0.49",
            "--h-s", "50", "--map-kernel", "box", "--mesh-size", "2", "--lp", "6"]
    monkeypatch.setattr(common, "is_terminal", lambda stream=None: True)
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "map fit: " in err and "pattern, mesh and l_p basis" in err and "fitting 1 map(s)" in err and "/4 " in err
    for flags in (["--quiet"], ["--json"]):
        assert main(argv + flags) == 0
        assert "map fit: " not in capsys.readouterr().err, flags
