"""Integrity of output folders (issue 14, items 1-3 and 16): one run per --out at a time, the
folder holds exactly what the last run wrote, nothing half-written on a failed write, stale
staging folders of dead runs cleaned, --out checked before any work, strict JSON everywhere."""

from __future__ import annotations

import errno
import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from optocell.cli import main
from optocell.errors import InputError
from optocell.io import atomic, jsoncsv, outdir
from optocell.io.outdir import MANIFEST

ANALYTIC = ["analytic", "--area", "1000", "--lp", "4", "--sigma-back", "4"]
SIM = ["simulate", "--mesh-size", "3", "--t-end", "60", "--no-progress"]


def files(folder: Path) -> set:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()}


def one_error_line(capsys, option="--out"):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert option in err[0], err
    return err[0]


def no_hidden_leftovers(parent: Path):
    return [p.name for p in parent.iterdir() if p.name.startswith(".")]


# ----------------------------------------------------------------------------- item 1: lock
HOLDER = textwrap.dedent("""
    import sys, time
    from optocell.io.outdir import claim_output
    claim_output(sys.argv[1], "test")
    print("ready", flush=True)
    time.sleep(60)
""")


@pytest.fixture
def held_out(tmp_path):
    """An output folder locked by another live process (as a concurrent run would)."""
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1] / "src"))
    p = subprocess.Popen([sys.executable, "-c", HOLDER, str(out)], stdout=subprocess.PIPE, text=True, env=env)
    try:
        assert p.stdout.readline().strip() == "ready"
        yield out
    finally:
        p.kill()
        p.wait()


@pytest.mark.parametrize("argv", [
    ANALYTIC, SIM, ["static", "--mesh-size", "3"], ["fit", "data.csv", "--lp", "4"],
    ["batch", "cells.csv", "--lp", "4"], ["sweep", "sweep.toml"], ["analyze", "samples"], ["demo"],
])
def test_second_run_into_a_locked_out_is_refused(held_out, argv, capsys, monkeypatch):
    import optocell.system

    monkeypatch.setattr(optocell.system, "build_system", lambda *a, **k: pytest.fail("ran despite the lock"))
    assert main([*argv, "--out", str(held_out)]) == 1
    line = one_error_line(capsys)
    assert "in use by another optocell run" in line and "pid" in line
    assert not held_out.exists()


def test_lock_is_released_when_the_holder_dies(tmp_path, capsys):
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1] / "src"))
    p = subprocess.Popen([sys.executable, "-c", HOLDER, str(out)], stdout=subprocess.PIPE, text=True, env=env)
    assert p.stdout.readline().strip() == "ready"
    p.kill()  # kill -9: the kernel drops the flock, the stale lock file is reused
    p.wait()
    assert main([*ANALYTIC, "--out", str(out)]) == 0
    assert no_hidden_leftovers(tmp_path) == []


def test_claims_are_reentrant_in_one_process(tmp_path):
    out = tmp_path / "o"
    a = outdir.claim_output(out)
    b = outdir.claim_output(out)
    assert a == b
    atomic.release_output(out)
    assert a in atomic._LOCKS
    atomic.release_output(out)
    assert a not in atomic._LOCKS and not (tmp_path / ".o.optocell-lock").exists()


# ------------------------------------------------------------------ item 2: exactly this run
def test_simulate_fields_then_simulate_drops_fields_xdmf(tmp_path):
    out = tmp_path / "sim"
    assert main([*SIM, "--fields", "--out", str(out)]) == 0
    assert "fields.xdmf" in files(out)
    assert main([*SIM, "--out", str(out), "--overwrite"]) == 0
    assert files(out) == {"energy.csv", "energy.png", "summary.json", MANIFEST}
    man = json.loads((out / MANIFEST).read_text())
    assert man["command"] == "simulate" and man["complete"] and sorted(man["files"]) == man["files"]
    assert set(man["files"]) == files(out) - {MANIFEST}
    assert no_hidden_leftovers(tmp_path) == []


def test_other_command_replaces_the_folder_as_a_whole(tmp_path, capsys):
    out = tmp_path / "o"
    assert main([*SIM, "--out", str(out)]) == 0
    capsys.readouterr()
    assert main([*ANALYTIC, "--out", str(out)]) == 1  # issue 19 item 4: kept unless --overwrite
    assert "earlier `optocell simulate` run" in one_error_line(capsys) and "summary.json" in files(out)
    assert main([*ANALYTIC, "--out", str(out), "--overwrite"]) == 0
    assert files(out) == {"analytic.json", "profile.csv", "fig1.png", MANIFEST}


def test_foreign_folder_refused_and_untouched(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes")
    assert main([*ANALYTIC, "--out", str(out)]) == 1
    assert "not written by optocell" in one_error_line(capsys)
    assert files(out) == {"notes.txt"}
    # an optocell folder with a file the manifest does not list: refused, naming the file
    out2 = tmp_path / "o2"
    assert main([*ANALYTIC, "--out", str(out2)]) == 0
    (out2 / "extra.csv").write_text("x")
    capsys.readouterr()
    assert main([*ANALYTIC, "--out", str(out2)]) == 1
    assert "extra.csv" in one_error_line(capsys)


def test_overwrite_keeps_unknown_files(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes")
    with outdir.staged_dir(out, "test", overwrite=True) as tmp:
        atomic.write_text(tmp / "a.txt", "new")
    assert files(out) == {"notes.txt", "a.txt", MANIFEST}
    assert (out / "notes.txt").read_text() == "my notes"
    assert json.loads((out / MANIFEST).read_text())["files"] == ["a.txt"]


def test_empty_out_name_refused(capsys):
    assert main([*ANALYTIC, "--out", ""]) == 1
    assert "empty folder name" in one_error_line(capsys)


# --------------------------------------------------------------- item 3: failed writes
def _disk_full(*a, **k):
    raise OSError(errno.ENOSPC, "No space left on device")


def test_disk_full_during_plot_leaves_previous_output(tmp_path, monkeypatch, capsys):
    out = tmp_path / "o"
    assert main([*ANALYTIC, "--out", str(out)]) == 0
    before = {f: (out / f).read_bytes() for f in files(out)}
    import optocell.plot.common

    monkeypatch.setattr(optocell.plot.common, "save", _disk_full)
    assert main([*ANALYTIC, "--sigma-back", "5", "--out", str(out), "--overwrite"]) == 2
    assert "No space left" in capsys.readouterr().err
    assert {f: (out / f).read_bytes() for f in files(out)} == before
    assert no_hidden_leftovers(tmp_path) == []


def test_disk_full_in_a_new_folder_leaves_nothing(tmp_path, monkeypatch):
    import optocell.plot.common

    monkeypatch.setattr(optocell.plot.common, "save", _disk_full)
    samples = tmp_path / "s"
    assert main(["analyze", "samples", "--out", str(samples)]) == 0
    out = tmp_path / "decay"
    assert main(["analyze", "decay", str(samples / "displacement.csv"), "--pattern", "disc", "--area", "1000",
                 "--out", str(out)]) == 2
    assert not out.exists() and no_hidden_leftovers(tmp_path) == []


def test_target_name_taken_by_a_folder(tmp_path):
    out = tmp_path / "o"
    assert main([*SIM, "--out", str(out)]) == 0
    (out / "summary.json").unlink()
    (out / "summary.json").mkdir()  # listed in the manifest, now a folder: replaced as a whole
    assert main([*SIM, "--out", str(out), "--overwrite"]) == 0
    assert (out / "summary.json").is_file()
    # a file where the folder should be: refused before any work
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(InputError, match=r"^out: .* is not a folder"):
        outdir.claim_output(f)


def test_kill_during_staging_is_cleaned_by_next_run(tmp_path):
    out = tmp_path / "o"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f".o.staging.{dead.pid}.abc123"
    stale.mkdir()
    (stale / "fields.xdmf").write_text("half")
    live = tmp_path / f".o.staging.{os.getppid()}.def456"  # a live process: not touched
    live.mkdir()
    assert main([*ANALYTIC, "--out", str(out)]) == 0
    assert not stale.exists() and live.exists()


# ------------------------------------------------------------- item 16: --out checked first
def test_unwritable_out_refused_before_any_work(monkeypatch, capsys):
    import optocell.system

    monkeypatch.setattr(optocell.system, "build_system", lambda *a, **k: pytest.fail("computed before checking --out"))
    t0 = time.perf_counter()
    assert main(["simulate", "--out", "/sys/optocell-cannot-write-here"]) == 1
    assert time.perf_counter() - t0 < 5
    assert "cannot write" in one_error_line(capsys)


def test_out_under_a_file_refused(tmp_path, capsys):
    (tmp_path / "f").write_text("x")
    assert main([*ANALYTIC, "--out", str(tmp_path / "f" / "sub")]) == 1
    assert "is a file" in one_error_line(capsys)


# ----------------------------------------------------------------------- strict JSON
def test_strict_json_names_the_key():
    with pytest.raises(jsoncsv.NonFiniteResult, match=r"^a\.b\[1\]: the result is not a finite number"):
        jsoncsv.dumps_json({"a": {"b": [1.0, float("nan")]}})
    import numpy as np

    assert json.loads(jsoncsv.dumps_json({"x": np.float64(2.5), "n": np.int64(3), "ok": np.bool_(True)})) == \
        {"x": 2.5, "n": 3, "ok": True}


def test_non_finite_result_is_exit_1_and_nothing_written(tmp_path, capsys, monkeypatch):
    out = tmp_path / "o"
    # (--E-c 1e-300 gave NaN; it is now outside the option's physical limits)
    assert main(["static", "--mesh-size", "3", "--E-c", "1e-300", "--json", "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--E-c" in err[-1] and "physical range" in err[-1]
    assert not out.exists()
    # a NaN result that gets through anyway is refused by the strict JSON writer, naming its key
    import optocell.specs.assemble as cs

    real = cs.solve_static_run

    def nan_result(v):
        res, d = real(v)
        return res, {**d, "strain_energy_pJ": float("nan")}

    monkeypatch.setattr(cs, "solve_static_run", nan_result)
    assert main(["static", "--mesh-size", "3", "--json", "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "strain_energy_pJ: the result is not a finite number" in err[0], err
    assert not out.exists()


SWEEP = """
[sweep]
mode = "grid"
[sweep.parameters]
area = [300, 600]
[base]
pattern = "disc"
motor = "isotropic"
profile = "none"
mesh_size = 3
"""


def _curve(path):
    import math

    t = [10.0 * i - 100 for i in range(40)]
    path.write_text("time_s,strain_energy_pJ\n" + "".join(
        f"{a},{0.3 + (0.2 * math.exp(-a / 100) if a > 0 else 0)!r}\n" for a in t))
    return path


@pytest.mark.parametrize("command, writer", [("fit", "write_csv"), ("sweep", "write_bytes")])
def test_disk_full_in_fit_and_sweep_leaves_the_previous_folder(tmp_path, monkeypatch, capsys, command, writer):
    """The trial: on a full disk fit left json+csv without the PNG, sweep its CSV and two PNGs."""
    if command == "fit":
        argv = ["fit", str(_curve(tmp_path / "c.csv")), "--lp", "3", "--area", "500", "--mesh-size", "4",
                "--model", "elastic", "--profile", "rectangular"]
    else:
        (tmp_path / "s.toml").write_text(SWEEP)
        argv = ["sweep", str(tmp_path / "s.toml"), "--workers", "1", "--no-progress"]
    out = tmp_path / "out"
    assert main([*argv, "--out", str(out)]) == 0
    before = {f: (out / f).read_bytes() for f in files(out)}
    assert len(before) >= 3
    monkeypatch.setattr(jsoncsv if writer == "write_csv" else atomic, writer, _disk_full)
    assert main([*argv, "--out", str(out), "--overwrite"]) == 2
    assert "No space left" in capsys.readouterr().err
    assert {f: (out / f).read_bytes() for f in files(out)} == before
    assert no_hidden_leftovers(tmp_path) == []
