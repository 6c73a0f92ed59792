"""Command-line contracts (issue 21): every README subcommand against stored outputs.

The golden files in ``tests/data/contracts/`` were written by this module on the code before the
assembly refactor (git b4ecc97): for each case the ``--json`` printout, the file list of
``--out``, every CSV header (and its numbers, sampled) and every JSON file written. A rerun must
give the same keys, file names and headers, and the same numbers (rtol 1e-9; fits 1e-6), with
times, paths, versions and dates masked.

Regenerate (only when a contract is meant to change, and say so in the commit)::

    OPTOCELL_CONTRACTS_REGEN=1 python -m pytest -q tests/test_contracts.py
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
from pathlib import Path

import pytest

from optocell.cli import main

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = Path(__file__).parent / "data" / "contracts"
EX = "examples/data"
REGEN = os.environ.get("OPTOCELL_CONTRACTS_REGEN") == "1"

#: keys whose values vary between runs or machines (times, records of the call, versions)
MASKED = {"command_line", "argv", "working_directory", "software", "versions", "optocell", "python", "wall_s",
          "fit_time_s", "run_time_s", "time_s_wall", "created", "created_utc", "date", "timestamp", "host",
          "hostname", "pid", "mesher", "elapsed_s", "seconds", "timings", "timing", "engine", "numpy", "scipy",
          "platform", "started", "finished", "started_utc", "finished_utc", "cache", "record", "solve_time_s",
          "assembly_time_s", "mesh_time_s", "build_time_s", "reduced_time_s", "out", "config", "file"}
#: CSV columns that vary between runs
MASKED_COLUMNS = {"run_time_s", "fit_time_s", "wall_s"}
MAX_ROWS = 40

SWEEP = """
[sweep]
mode = "list"
[base]
pattern = "disc"
sigma_back = 3.0
motor = "isotropic"
profile = "none"
mesh_size = 3.0
[[runs]]
area = 500
[[runs]]
area = 800
lp = 2.5
"""

FIT = ["fit", f"{EX}/cells.csv", "--time-col", "Time (min)", "--energy-col", "Energy (J)", "--pa-time", "1200",
       "--mesh-size", "3", "--dt", "10"]

#: name → (argv with {out} / {tmp} placeholders, rtol)
CASES = {
    "analytic": (["analytic", "--area", "1000", "--lp", "4", "--sigma-back", "4", "--json"], 1e-9),
    "static_disc": (["static", "--pattern", "disc", "--area", "1000", "--lp", "4", "--sigma-back", "4", "--motor",
                     "isotropic", "--mesh-size", "3", "--json", "--no-plot", "--out", "{out}"], 1e-9),
    "static_hazard": (["static", "--pattern", "hazard", "--area", "1000", "--lp", "4", "--sigma-back", "4",
                       "--mesh-size", "3", "--json"], 1e-9),
    "simulate": (["simulate", "--preset", "disc1000", "--mesh-size", "3", "--t-start", "-100", "--t-end", "600",
                  "--json", "--no-plot", "--out", "{out}"], 1e-9),
    "simulate_series": (["simulate", "--pattern", "disc", "--lp", "series", "--E-s", "20", "--mesh-size", "3",
                         "--profile", "none", "--t-start", "-50", "--t-end", "50", "--json"], 1e-9),
    "fit": (FIT + ["--lp", "3.75", "--json", "--no-plot", "--out", "{out}"], 1e-6),
    "fit_preset": (FIT + ["--preset", "disc1000", "--json"], 1e-6),
    "fit_series": (FIT + ["--lp", "series", "--json"], 1e-6),
    "fit_select": (FIT + ["--lp", "3.75", "--select", "--json", "--no-plot", "--out", "{out}"], 1e-6),
    "batch": (["batch", "{tmp}/cells3.csv", "--lp", "3.75", "--mesh-size", "3", "--workers", "1", "--json",
               "--no-plot", "--out", "{out}"], 1e-6),
    "sweep": (["sweep", "{tmp}/sweep.toml", "--workers", "1", "--json", "--no-plot", "--out", "{out}"], 1e-9),
    "demo": (["demo", "--mesh-size", "3", "--json", "--out", "{out}"], 1e-6),
    "map_info": (["map", "info", f"{EX}/pytfm_example/stack.npz", "--json"], 1e-9),
    "map_energy": (["map", "energy", f"{EX}/pytfm_example/stack.npz", "--E-s", "49", "--nu-s", "0.49", "--h-s", "300",
                    "--json", "--out", "{out}"], 1e-9),
    "map_fit": (["map", "fit", f"{EX}/map_fit_synthetic/maps.npz", "--mask", f"{EX}/map_fit_synthetic/mask.npy",
                 "--E-s", "10", "--nu-s", "0.49", "--h-s", "50", "--map-kernel", "box", "--mesh-size", "3",
                 "--json", "--no-plot", "--out", "{out}"], 1e-6),
}


def _inputs(tmp: Path) -> None:
    """The batch table (three cells of the shipped long table) and the two-run sweep config."""
    lines = (ROOT / EX / "cells_long.csv").read_text().splitlines()
    keep = [lines[0]] + [ln for ln in lines[1:] if ln.split(",")[0] in ("c1", "c2", "c3")]
    (tmp / "cells3.csv").write_text("\n".join(keep) + "\n")
    (tmp / "sweep.toml").write_text(SWEEP)


def _masked(key: str, value) -> bool:
    """Times of day, wall times (a scalar ``time_s`` is a duration; a list is data) and records."""
    return key in MASKED or key.endswith("_utc") or (key == "time_s" and isinstance(value, (int, float)))


def _mask(x, subs):
    if isinstance(x, dict):
        return {k: ("<masked>" if _masked(k, v) else _mask(v, subs)) for k, v in x.items()}
    if isinstance(x, list):
        return [_mask(v, subs) for v in x]
    if isinstance(x, str):
        for a, b in subs:
            x = x.replace(a, b)
    return x


def _csv(path: Path) -> dict:
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    head, body = rows[0], rows[1:]
    step = max(1, math.ceil(len(body) / MAX_ROWS))
    keep = [i for i, c in enumerate(head) if c not in MASKED_COLUMNS]
    return {"header": head, "n_rows": len(body), "rows": [[r[i] for i in keep] for r in body[::step]]}


def _record(name: str, tmp: Path) -> dict:
    argv, _ = CASES[name]
    out = tmp / "out"
    argv = [a.replace("{out}", str(out)).replace("{tmp}", str(tmp)) for a in argv]
    buf = io.StringIO()
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        with contextlib.redirect_stdout(buf):
            code = main(argv)
    finally:
        os.chdir(cwd)
    subs = [(str(tmp), "<TMP>"), (str(ROOT), "<ROOT>")]
    rec = {"exit": code, "json": _mask(json.loads(buf.getvalue()), subs)}
    if out.is_dir():
        files = sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file())
        rec["files"] = files
        rec["csv"] = {f: _csv(out / f) for f in files if f.endswith(".csv")}
        rec["json_files"] = {f: _mask(json.loads((out / f).read_text()), subs) for f in files
                             if f.endswith(".json")}
    return rec


def _num(s):
    if isinstance(s, bool) or s is None:
        return None
    if isinstance(s, (int, float)):
        return float(s)
    try:
        return float(s)
    except (TypeError, ValueError):
        return None


def _compare(got, want, rtol: float, where: str = "") -> list:
    """Differences between two records (keys, lengths, strings, numbers to rtol)."""
    if isinstance(want, dict):
        if not isinstance(got, dict):
            return [f"{where}: not an object"]
        diffs = [f"{where}: keys differ: missing {sorted(set(want) - set(got))}, "
                 f"extra {sorted(set(got) - set(want))}"] if set(got) != set(want) else []
        for k in want:
            if k in got:
                diffs += _compare(got[k], want[k], rtol, f"{where}.{k}")
        return diffs
    if isinstance(want, list):
        if not isinstance(got, list) or len(got) != len(want):
            return [f"{where}: list length {len(got) if isinstance(got, list) else '-'} != {len(want)}"]
        return [d for i, (g, w) in enumerate(zip(got, want)) for d in _compare(g, w, rtol, f"{where}[{i}]")]
    a, b = _num(got), _num(want)
    if got == want:
        return []
    if a is None or b is None:
        return [f"{where}: {got!r} != {want!r}"]
    if math.isnan(a) and math.isnan(b):
        return []
    ok = abs(a - b) <= rtol * max(abs(a), abs(b)) + 1e-14
    return [] if ok else [f"{where}: {got!r} != {want!r}"]


#: a --select combination this many AIC units behind the winner is decisively rejected: its least
#: squares optimum is flat (on the example, Maxwell fits a curve with a steady baseline: ΔAIC > 600),
#: so a faster search (issue 22) may stop elsewhere on the flat valley; such rows are compared
#: at this rtol (measured: 4e-3 in σ_max, 1.3e-5 in AIC), everything else at the case's own
REJECTED_DELTA_AIC, REJECTED_RTOL = 100.0, 1e-2


def _rejected_rows(want) -> set:
    table = (want.get("json_files", {}).get("fit.json", {}).get("selection") or {}).get("table") or []
    return {i for i, r in enumerate(table) if (r.get("delta_aic") or 0) > REJECTED_DELTA_AIC}


def _rejected_fit(diff: str, got, want) -> bool:
    """True if ``diff`` is a number of a decisively rejected --select row, equal at REJECTED_RTOL."""
    import re

    rows = _rejected_rows(want)
    m = re.match(r"(\S*?(?:selection\.table|ranking|selection\.csv\.rows)\[(\d+)\]\S*): (.*) != (.*)$", diff)
    if not m or int(m.group(2)) not in rows:
        return False
    a, b = _num(m.group(3).strip("'")), _num(m.group(4).strip("'"))
    return a is not None and b is not None and abs(a - b) <= REJECTED_RTOL * max(abs(a), abs(b))


@pytest.mark.parametrize("name", sorted(CASES))
def test_contract(name, tmp_path):
    _inputs(tmp_path)
    rec = _record(name, tmp_path)
    path = GOLDEN / f"{name}.json"
    if REGEN:
        GOLDEN.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(rec, indent=1, sort_keys=True, default=str) + "\n")
        return
    want = json.loads(path.read_text())
    rec = json.loads(json.dumps(rec, default=str))
    assert rec["exit"] == want["exit"] == 0
    assert rec.get("files") == want.get("files"), "the --out file list changed"
    for f, c in want.get("csv", {}).items():
        assert rec["csv"][f]["header"] == c["header"], f"{f}: CSV header changed"
    diffs = _compare(rec, want, CASES[name][1])
    diffs = [d for d in diffs if not _rejected_fit(d, rec, want)]
    assert not diffs, f"{name}: {len(diffs)} difference(s):\n" + "\n".join(diffs[:20])
