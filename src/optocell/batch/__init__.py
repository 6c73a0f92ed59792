"""Many fits and many simulations: batch fits of cell populations and parameter sweeps.

* :mod:`.cells` — ``run_batch``: fit every cell of a data set, resumable per-cell results;
* :mod:`.sweep` — ``run_sweep``: a grid or list of simulation parameter sets → one table;
* :mod:`.engine` — where the tasks run: serial, local processes, or Dask distributed.

Attributes are imported lazily: the local engine's spawned workers import
:mod:`optocell.batch.engine` before numpy, to limit BLAS to one thread first.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "run_batch": "cells", "BatchResult": "cells", "read_cells": "celldata", "resolve_options": "conditions",
    "read_conditions": "conditions", "synthetic_cells": "synthetic", "write_synthetic_cells": "synthetic",
    "run_sweep": "sweep", "load_sweep_config": "sweep", "check_sweep_config": "sweep", "SweepResult": "sweep",
    "make_engine": "engine", "SerialEngine": "engine", "LocalEngine": "engine", "DaskEngine": "engine",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f".{mod}", __name__), name)
