"""Kill -9 and restart (issue 14, done-when): a killed ``batch --workers 2`` resumes to the
same results as an uninterrupted run, and a killed ``simulate --fields`` leaves either the
previous complete folder or nothing (never a torn file), its staging folder is removed by the
next run, and the rerun gives the same files."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from procutil import alive as _alive, children as _children

from optocell.io.outdir import MANIFEST

SRC = str(Path(__file__).resolve().parents[1] / "src")
ENV = dict(os.environ, PYTHONPATH=SRC, MPLBACKEND="Agg")
BATCH_OPTS = ["--area", "500", "--lp", "2.65", "--mesh-size", "2", "--no-plot", "--no-progress"]
SIM_OPTS = ["--mesh-size", "2", "--t-end", "400", "--fields", "--fields-every", "1", "--no-progress"]

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="SIGKILL and /proc")


def optocell(*argv, **kw):
    return subprocess.run([sys.executable, "-m", "optocell", *argv], env=ENV, capture_output=True, text=True,
                          timeout=600, **kw)


def start(*argv):
    return subprocess.Popen([sys.executable, "-m", "optocell", *argv], env=ENV, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)


def files(folder: Path) -> set:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()}


@pytest.fixture(scope="module")
def cells(tmp_path_factory):
    from optocell.batch.synthetic import write_synthetic_cells

    path = tmp_path_factory.mktemp("restart") / "cells.csv"
    write_synthetic_cells(path, n_cells=16, conditions=("ctrl", "drug"), mesh_size_um=3.0)
    return path


def test_batch_kill_9_and_resume(cells, tmp_path):
    ref = tmp_path / "ref"
    r = optocell("batch", str(cells), *BATCH_OPTS, "--workers", "2", "--out", str(ref))
    assert r.returncode == 0, r.stderr
    out = tmp_path / "out"
    p = start("batch", str(cells), *BATCH_OPTS, "--workers", "2", "--out", str(out))
    t0 = time.time()
    workers = set()
    while time.time() - t0 < 120:
        workers |= {k for k in _children(p.pid) if "spawn_main" in Path(f"/proc/{k}/cmdline").read_text(errors="replace")
                    } if _alive(p.pid) else set()
        done = list((out / "cells").glob("*.json")) if (out / "cells").is_dir() else []
        if len([f for f in done if not f.name.startswith(".")]) >= 4 or p.poll() is not None:
            break
        time.sleep(0.05)
    assert p.poll() is None, "the batch finished before it could be killed"
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    t1 = time.time()
    while any(_alive(w) for w in workers) and time.time() - t1 < 10:
        time.sleep(0.1)
    assert not [w for w in workers if _alive(w)], "workers outlived the killed batch"
    # what the kill left: whole per-cell JSON files only (written atomically), a resumable manifest
    kept = sorted(f for f in (out / "cells").glob("*.json") if not f.name.startswith("."))
    assert 4 <= len(kept) < 32
    for f in kept:
        json.loads(f.read_text())
    assert json.loads((out / MANIFEST).read_text())["complete"] is False
    # rerun: resumes, the folder ends exactly as the uninterrupted run's
    r = optocell("batch", str(cells), *BATCH_OPTS, "--workers", "2", "--out", str(out), "--json")
    assert r.returncode == 0, r.stderr
    js = json.loads(r.stdout)
    assert js["cells_reused"] >= len(kept) and js["cells_ok"] + js["cells_failed"] == 32
    assert files(out) == files(ref)
    for name in ("cells.csv", "conditions.csv"):
        assert (out / name).read_bytes() == (ref / name).read_bytes(), name  # identical results
    assert json.loads((out / MANIFEST).read_text())["complete"] is True
    assert not [q.name for q in tmp_path.iterdir() if q.name.startswith(".")]  # no staging, no lock left


def _kill_while_publishing(argv, out: Path):
    """Start ``optocell *argv --out out`` and SIGKILL it as soon as its staging folder exists."""
    p = start(*argv, "--out", str(out))
    t0 = time.time()
    seen = False
    while time.time() - t0 < 120 and p.poll() is None:
        if any(q.name.startswith(f".{out.name}.staging.") for q in out.parent.iterdir()):
            seen = True
            break
        time.sleep(0.002)
    if p.poll() is None:
        os.kill(p.pid, signal.SIGKILL)
    p.wait()
    return seen


def test_simulate_fields_kill_9_and_rerun(tmp_path):
    ref = tmp_path / "ref"
    r = optocell("simulate", *SIM_OPTS, "--out", str(ref))
    assert r.returncode == 0, r.stderr
    out = tmp_path / "out"
    seen = _kill_while_publishing(["simulate", *SIM_OPTS], out)
    assert seen, "the staging folder never appeared"
    assert not out.exists()  # nothing half-published
    stale = [q for q in tmp_path.iterdir() if q.name.startswith(".out.staging.")]
    r = optocell("simulate", *SIM_OPTS, "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert stale and not any(q.exists() for q in stale)  # the dead run's staging folder is gone
    assert files(out) == files(ref)
    for name in ("energy.csv", "fields.xdmf"):
        assert (out / name).read_bytes() == (ref / name).read_bytes(), name
    # killed while replacing a complete folder: the previous contents stay whole
    before = {f: (out / f).read_bytes() for f in files(out)}
    _kill_while_publishing(["simulate", *SIM_OPTS, "--sigma-back", "3", "--overwrite"], out)
    now = {f: (out / f).read_bytes() for f in files(out)}
    if now != before:  # the kill came after the one rename: then it is the new run, whole
        man = json.loads(now[MANIFEST])
        assert set(man["files"]) == set(now) - {MANIFEST}
        assert json.loads(now["summary.json"])["inputs"]["sigma_back_kPa"] == 3.0
    r = optocell("simulate", *SIM_OPTS, "--out", str(out), "--overwrite")
    assert r.returncode == 0, r.stderr
    assert (out / "fields.xdmf").read_bytes() == (ref / "fields.xdmf").read_bytes()
    assert not [q.name for q in tmp_path.iterdir() if q.name.startswith(".")]
