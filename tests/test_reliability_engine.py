"""Hangs and orphans of the task engines (issue 14, item 9): workers die with their parent
(kill -9), Ctrl-C stops a run at once with one line (also during the submission of a huge
sweep), the local engine submits lazily."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest
from procutil import alive as _alive, children as _children, cmdline as _cmdline

SRC = str(Path(__file__).resolve().parents[1] / "src")

HELPER = textwrap.dedent("""
    import os, time

    def slow(task):
        time.sleep(task.get("sleep", 60))
        return {"pid": os.getpid()}

    def fast(task):
        return {"i": task["i"]}
""")

RUNNER = textwrap.dedent("""
    import signal, sys
    signal.signal(signal.SIGINT, signal.default_int_handler)  # as from a terminal, even if pytest's worker ignores it
    sys.path.insert(0, sys.argv[1])
    from optocell.batch.engine import LocalEngine
    n = int(sys.argv[2])
    print("parent", flush=True)
    eng = LocalEngine(2)
    for i, r in eng.run(__import__("helper_tasks").slow, [{"sleep": 60}] * n):
        print(i, r, flush=True)
""")


def _start(tmp_path, n_tasks: int, **kw):
    (tmp_path / "helper_tasks.py").write_text(HELPER)
    env = dict(os.environ, PYTHONPATH=SRC)
    p = subprocess.Popen([sys.executable, "-c", RUNNER, str(tmp_path), str(n_tasks)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=env, **kw)
    assert p.stdout.readline().strip() == "parent"
    kids = set()
    t0 = time.time()
    while len(kids) < 2 and time.time() - t0 < 30:  # the two spawned workers (and the resource tracker)
        kids = {k for k in _children(p.pid) if "multiprocessing" in _cmdline(k) and "resource_tracker" not in _cmdline(k)}
        time.sleep(0.1)
    assert len(kids) >= 2, kids
    time.sleep(1.0)  # the workers are inside their (60 s) task
    return p, kids


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc")
def test_workers_exit_when_the_parent_is_killed(tmp_path):
    p, kids = _start(tmp_path, 4)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    t0 = time.time()
    while any(_alive(k) for k in kids) and time.time() - t0 < 10:
        time.sleep(0.1)
    left = [k for k in kids if _alive(k)]
    for k in left:
        os.kill(k, signal.SIGKILL)
    assert not left, "workers outlived their killed parent"
    assert time.time() - t0 < 5


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc")
def test_ctrl_c_stops_workers_at_once_without_tracebacks(tmp_path):
    p, kids = _start(tmp_path, 10_000, start_new_session=True)
    t0 = time.time()
    os.killpg(p.pid, signal.SIGINT)  # as the terminal does: the whole process group
    try:
        _, err = p.communicate(timeout=15)
    finally:
        p.kill()
    assert time.time() - t0 < 10, "Ctrl-C waited for the running tasks"
    assert p.returncode == -signal.SIGINT, (p.returncode, err)  # the runner died of its own KeyboardInterrupt
    # exactly the parent's traceback; no worker printed one (its frames are in helper_tasks.py)
    assert err.count("Traceback") == 1 and "\nKeyboardInterrupt" in err, err
    frames = [ln for ln in err.splitlines() if ln.lstrip().startswith("File ")]
    assert frames and not [ln for ln in frames if "helper_tasks" in ln], err
    assert "Process SpawnProcess" not in err, err
    t1 = time.time()
    while any(_alive(k) for k in kids) and time.time() - t1 < 5:
        time.sleep(0.1)
    assert not [k for k in kids if _alive(k)]


def test_local_engine_submits_lazily_and_stops_at_once(tmp_path, monkeypatch):
    """A huge task list starts at once (no up-front submission of every task) and closing the
    run (what Ctrl-C does to the generator) returns without waiting for the queue."""
    from optocell.batch.engine import LocalEngine

    (tmp_path / "helper_tasks.py").write_text(HELPER)
    monkeypatch.syspath_prepend(str(tmp_path))
    import helper_tasks

    tasks = [{"sleep": 0}] * 20 + [{"sleep": 60}] * 200_000
    eng = LocalEngine(2)
    t0 = time.perf_counter()
    gen = eng.run(helper_tasks.slow, tasks)
    got = [next(gen) for _ in range(10)]
    assert all(i < 20 for i, _ in got)
    time.sleep(0.5)
    gen.close()  # two workers are now inside 60 s tasks: they are stopped, not waited for
    assert time.perf_counter() - t0 < 20


def test_local_engine_results_complete_and_in_order_of_index(tmp_path, monkeypatch):
    from optocell.batch.engine import LocalEngine, run_tasks

    (tmp_path / "helper_tasks.py").write_text(HELPER)
    monkeypatch.syspath_prepend(str(tmp_path))
    import helper_tasks

    res = run_tasks(helper_tasks.fast, [{"i": i} for i in range(25)], LocalEngine(2))
    assert [r["i"] for r in res] == list(range(25))


def _descendants(pid: int) -> set:
    out, todo = set(), [pid]
    while todo:
        k = _children(todo.pop())
        out |= k
        todo += list(k)
    return out


@pytest.fixture(scope="module")
def cells40(tmp_path_factory):
    from optocell.batch.synthetic import write_synthetic_cells

    path = tmp_path_factory.mktemp("cells40") / "cells.csv"
    write_synthetic_cells(path, n_cells=40, conditions=("c",), mesh_size_um=3.0)
    return path


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="process groups")
def test_ctrl_c_with_dask_local_cluster_prints_one_line(tmp_path, cells40):
    """``optocell batch --scheduler local``: Ctrl-C gives one line and exit 2 (it printed a
    traceback per Dask worker)."""
    pytest.importorskip("distributed")
    env = dict(os.environ, PYTHONPATH=SRC)
    argv = [sys.executable, "-m", "optocell", "-v", "batch", str(cells40), "--area", "500", "--lp", "2.65",
            "--mesh-size", "0.7", "--scheduler", "local", "--workers", "2", "--out", str(tmp_path / "out"),
            "--no-plot", "--no-progress"]
    p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                         start_new_session=True)
    lines = []
    reader = threading.Thread(target=lambda: lines.extend(iter(p.stderr.readline, "")), daemon=True)
    reader.start()
    try:
        t0 = time.time()
        while not any("dask client:" in x for x in lines) and time.time() - t0 < 90:  # the cluster is up
            time.sleep(0.2)
        time.sleep(2.0)  # the workers are fitting
        assert p.poll() is None, "the batch finished before it could be interrupted"
        os.killpg(p.pid, signal.SIGINT)
        p.wait(timeout=120)  # closing the cluster takes a few seconds (more on a loaded machine)
        reader.join(timeout=10)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    err = "".join(lines)
    assert p.returncode == 2
    # no worker saw the Ctrl-C (it printed "Process Dask Worker process ... KeyboardInterrupt" per
    # worker); -v shows the scheduler's own INFO logs of closing connections, which may quote one
    assert "KeyboardInterrupt" not in err and "Dask Worker process" not in err, err
    assert err.strip().splitlines()[-1] == "optocell: interrupted", err
