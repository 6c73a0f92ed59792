"""SIGTERM on ``batch --workers 2`` (issue 20 item 16): was exit -15 with a multiprocessing
resource_tracker warning; now the run unwinds like Ctrl-C: exit 143, one line, workers gone."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

SRC = str(Path(__file__).resolve().parents[1] / "src")


def _cells(path):
    rows = ["condition,cell_id,time_s,strain_energy_pJ"]
    for cond in ("a", "b"):
        for cell in range(80):  # ~10 s of fitting: the workers are still busy at the signal
            for i in range(40):
                t = 10.0 * i - 100
                rows.append(f"{cond},c{cell},{t},{0.3 + (0.2 * math.exp(-t / 100) if t > 0 else 0)!r}")
    path.write_text("\n".join(rows) + "\n")
    return path


def test_sigterm_on_batch_with_two_workers_exits_cleanly(tmp_path):
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": SRC, "OPTOCELL_CACHE_DIR": str(tmp_path / "cache")}
    argv = [sys.executable, "-m", "optocell", "batch", str(_cells(tmp_path / "cells.csv")), "--lp", "3", "--area",
            "500", "--mesh-size", "4", "--model", "elastic", "--profile", "rectangular", "--no-plots",
            "--workers", "2", "--no-progress", "--out", str(out)]
    p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    t0 = time.time()
    while not (out / ".optocell-manifest.json").exists() and p.poll() is None and time.time() - t0 < 60:
        time.sleep(0.05)
    time.sleep(0.5)  # the workers are up and fitting
    assert p.poll() is None, p.communicate()
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 143, err
    lines = [ln for ln in err.strip().splitlines() if not ln.startswith("WARNING optocell.mesh")]
    assert lines == ["optocell batch: terminated (SIGTERM); nothing half-written was published"], err
    assert "resource_tracker" not in err and "leaked" not in err and "Traceback" not in err
    assert not [q.name for q in tmp_path.iterdir() if ".staging." in q.name]
