"""Same results whichever engine runs them: serial, local processes, Dask LocalCluster (issue 7).

Four small synthetic cells on a coarse 500 µm² disc (mesh 2 µm) and a six-run sweep; every
number must agree bit for bit (tolerance 1e-10 relative, as in the issue).
"""

from __future__ import annotations

import math

import pytest

from optocell.batch.cells import run_batch
from optocell.batch.synthetic import write_synthetic_cells
from optocell.batch.task import PARAMETERS, STATISTICS
from optocell.batch.engine import (DaskEngine, LocalEngine, SerialEngine, TaskError, check_scheduler, make_engine,
                                   run_tasks)
from optocell.batch.sweep import SUMMARY_COLUMNS, run_sweep
from optocell.errors import InputError

OPTS = dict(pattern="disc", area_um2=500.0, lp_um=2.65, motor="y", mesh_size_um=2.0)
SWEEP = {
    "sweep": {"mode": "grid", "parameters": {"area": [300, 500], "lp": [2.0, 3.0, 4.0]}},
    "base": {"pattern": "disc", "sigma_back": 2.0, "mesh_size": 2.0, "profile": "double-sigmoid", "sigma0": 1.0,
             "t_act": 40.0, "t_rel": 250.0, "tau_act": 12.0, "tau_rel": 40.0, "t_start": -50.0, "t_end": 400.0},
}
NUMERIC = PARAMETERS + tuple(f"{p}_stderr" for p in PARAMETERS) + STATISTICS

try:
    import distributed  # noqa: F401

    HAVE_DASK = True
except ImportError:  # pragma: no cover
    HAVE_DASK = False


def _close(a, b, rtol=1e-10):
    if a is None or b is None:
        return a is b
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    if math.isnan(a) and math.isnan(b):
        return True
    return abs(a - b) <= rtol * max(abs(a), abs(b), 1e-300)


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    d = tmp_path_factory.mktemp("engines")
    write_synthetic_cells(d / "cells.csv", n_cells=2, conditions=("a", "b"), seed=7)
    engines = {"serial": SerialEngine(), "local": LocalEngine(2)}
    if HAVE_DASK:
        engines["dask"] = DaskEngine("local", 2)
    out = {}
    for name, eng in engines.items():
        with eng:
            batch = run_batch(d / "cells.csv", d / name, OPTS, engine=eng, plot=False)
            sweep = run_sweep(SWEEP, d / f"sweep_{name}", engine=eng, plot=False)
        out[name] = (batch, sweep)
    return out


def test_batch_same_on_every_engine(results):
    ref = {r["cell_id"]: r for r in results["serial"][0].rows}
    assert len(ref) == 4 and all(r["status"] == "ok" for r in ref.values())
    for name, (batch, _) in results.items():
        assert batch.engine["engine"] == {"serial": "serial", "local": "local", "dask": "dask"}[name]
        rows = {r["cell_id"]: r for r in batch.rows}
        assert rows.keys() == ref.keys()
        for cid, r in rows.items():
            for k in NUMERIC:
                assert _close(r[k], ref[cid][k]), (name, cid, k, r[k], ref[cid][k])


def test_sweep_same_on_every_engine(results):
    ref = results["serial"][1].rows
    assert len(ref) == 6 and all(r["status"] == "ok" for r in ref)
    for name, (_, sweep) in results.items():
        for a, b in zip(sweep.rows, ref):
            for k in SUMMARY_COLUMNS:
                assert _close(a[k], b[k]), (name, a["run"], k, a[k], b[k])


@pytest.mark.skipif(not HAVE_DASK, reason="dask not installed")
def test_dask_engine_describes_itself(results):
    assert results["dask"][0].engine["scheduler"] == "local"


def _boom(task):
    if task["x"] == 2:
        raise ValueError("two is bad")
    return {"y": task["x"] ** 2}


def test_failing_task_does_not_stop_the_others():
    res = run_tasks(_boom, [{"x": i} for i in range(4)], SerialEngine())
    assert [r["y"] for r in res if isinstance(r, dict)] == [0, 1, 9]
    assert isinstance(res[2], TaskError) and res[2].reason == "ValueError: two is bad"


def test_engine_choice_and_validation():
    assert isinstance(make_engine(None, 1), SerialEngine)
    assert isinstance(make_engine(None, 2), LocalEngine)
    assert isinstance(make_engine("processes", 1), LocalEngine)
    assert isinstance(make_engine("serial"), SerialEngine)
    assert check_scheduler("tcp://10.0.0.1:8786") == "tcp://10.0.0.1:8786"
    with pytest.raises(InputError, match=r"^scheduler: "):
        check_scheduler("somewhere")
    with pytest.raises(InputError, match=r"^workers: "):
        make_engine(None, 0)


def test_unreachable_scheduler_is_a_runtime_error(tmp_path):
    if not HAVE_DASK:
        pytest.skip("dask not installed")
    eng = DaskEngine("tcp://127.0.0.1:9", 1, timeout_s=1.0)
    with pytest.raises(RuntimeError, match="cannot reach the Dask scheduler"):
        list(eng.run(_boom, [{"x": 1}]))
    eng.close()
