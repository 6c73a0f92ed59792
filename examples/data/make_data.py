"""Write the small example files that README.md and docs/*.md use (tests/test_docs_commands.py
runs those commands on them). Run from anywhere: ``python examples/data/make_data.py``.

All from one simulated curve: the default disc (1000 µm², l_p 3.75 µm, σ_back 3.91 kPa,
Kelvin-Voigt, double-sigmoid PA of Table 3) with 0.3 % deterministic noise, one frame per
minute for an hour, PA at 20 min (1200 s):

* ``cells.csv``       "Time (min)","Energy (J)" (a lab export of one cell)
* ``export.csv``      frame;strain_energy_fJ (semicolons, frame counter, 60 s per frame)
* ``nohead.txt``      time_min strain_energy_J without a header row (whitespace)
* ``pulses.csv``      time_s,strain_energy_pJ of two 50-ms pulses at 0 and 400 s
* ``cells_long.csv``  a long table of 4 cells in 2 conditions (cell_id, condition, time_s,
  strain_energy_pJ, pa_time_s) for ``optocell batch``
* ``my-pattern.geojson`` a pattern file (the 45-µm crossbow)
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def _simulate(tmp: Path, *extra) -> dict:
    out = tmp / f"run{len(list(tmp.iterdir()))}"
    subprocess.run([sys.executable, "-m", "optocell", "simulate", "--lp", "3.75", "--sigma-back", "3.91",
                    "--motor", "isotropic", "--no-plots", "--out", str(out), *extra], check=True, capture_output=True)
    rows = list(csv.DictReader(open(out / "energy.csv")))
    return {"t": np.array([float(r["time_s"]) for r in rows]), "u": np.array([float(r["strain_energy_pJ"]) for r in rows])}


def main() -> None:
    rng = np.random.default_rng(2023)
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        c = _simulate(tmp, "--t-start", "-1200", "--t-end", "2400", "--dt", "60")
        p = _simulate(tmp, "--preset", "disc-pulse-50ms", "--pulse-onsets", "0,400", "--t-start", "-120",
                      "--t-end", "900", "--dt", "10")
    minutes = (c["t"] + 1200.0) / 60.0
    u = c["u"] * (1 + 0.003 * rng.standard_normal(c["u"].size))
    with open(HERE / "cells.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["Time (min)", "Energy (J)"])
        w.writerows([f"{m:g}", f"{e * 1e-12:.6e}"] for m, e in zip(minutes, u))
    (HERE / "export.csv").write_text("frame;strain_energy_fJ\n" + "".join(
        f"{i};{e * 1e3:.5f}\n" for i, e in enumerate(u)))
    (HERE / "nohead.txt").write_text("".join(f"{m:g}  {e * 1e-12:.6e}\n" for m, e in zip(minutes, u)))
    up = p["u"] * (1 + 0.003 * rng.standard_normal(p["u"].size))
    (HERE / "pulses.csv").write_text("time_s,strain_energy_pJ\n" + "".join(f"{t:g},{e:.6g}\n" for t, e in zip(p["t"], up)))
    lines = ["cell_id,condition,time_s,strain_energy_pJ,pa_time_s"]
    for k, (cell, cond, scale) in enumerate((("c1", "control", 1.0), ("c2", "control", 1.05), ("c3", "treated", 0.8),
                                             ("c4", "treated", 0.85))):
        e = c["u"] * scale * (1 + 0.003 * rng.standard_normal(c["u"].size))
        lines += [f"{cell},{cond},{t + 1200:g},{x:.6g},1200" for t, x in zip(c["t"], e)]
    (HERE / "cells_long.csv").write_text("\n".join(lines) + "\n")
    subprocess.run([sys.executable, "-m", "optocell", "pattern", "export", "crossbow", "--size", "45", "--out",
                    str(HERE / "my-pattern.geojson")], check=True, capture_output=True)
    json.loads((HERE / "my-pattern.geojson").read_text())


if __name__ == "__main__":
    main()
