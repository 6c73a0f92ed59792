"""Batch fits: every cell of a data set fitted with the same options (:func:`run_batch`).

The batch, by concept: the cells (:mod:`.celldata`), their fit options
(:mod:`.conditions`), one cell's fit (:mod:`.task`), resuming (:mod:`.resume`), the tables
(:mod:`.tables`), synthetic data (:mod:`.synthetic`); the engines in :mod:`.engine`. Their
names are imported from those modules (``optocell.batch`` offers the main ones).

Options: those of ``optocell fit`` apply to every cell; a small TOML map can override some of
them per condition (:mod:`optocell.batch.conditions`).

Output folder::

    DIR/cells/<cell_id>.json   one small result per cell (written atomically as it finishes)
    DIR/cells.csv              one row per cell, rebuilt from the JSON files
    DIR/conditions.csv         mean ± std of every parameter per condition
    DIR/parameters.png         parameter distributions per condition
    DIR/batch.json             the options, engine, counts and software versions of the run

Resuming: see :mod:`.resume` (a cell is refitted only if its options or data changed).

A cell whose data are invalid (all NaN, negative energies, too few frames before/after PA, ...)
or whose fit raises is recorded with ``status = "failed"`` and the one-line ``reason``; the
other cells go on.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

from ..errors import InputError
from .celldata import read_cells
from .conditions import check_conditions, options_for_conditions
from .resume import cell_record, load_json, plan_batch
from .tables import write_cell_outputs, write_tables
from .task import cell_task, failed_result

__all__ = ["BatchResult", "run_batch"]

log = logging.getLogger(__name__)


@dataclass
class BatchResult:
    out: Path
    rows: list  #: per-cell result dicts, in input order
    cells_fitted: int
    cells_reused: int
    wall_s: float
    engine: dict = field(default_factory=dict)
    written: list = field(default_factory=list)

    @property
    def cells_ok(self) -> int:
        return sum(r["status"] == "ok" for r in self.rows)

    @property
    def cells_failed(self) -> int:
        return sum(r["status"] != "ok" for r in self.rows)

    def summary(self) -> dict:
        return {"cells_ok": self.cells_ok, "cells_failed": self.cells_failed, "out": str(self.out),
                "cells_fitted": self.cells_fitted, "cells_reused": self.cells_reused}


def run_batch(source, out, base_options: Optional[dict] = None, conditions_map: Optional[dict] = None,
              engine=None, condition: Optional[str] = None, retry_failed: bool = False,
              progress: Optional[Callable[[int, int], None]] = None, plot: bool = True,
              time_axis: str = "s", page_progress: Optional[Callable[[int, int], None]] = None) -> BatchResult:
    """Fit every cell of ``source`` into the folder ``out`` (see the module docstring).

    ``base_options``: the ``optocell fit`` options by name or key with unit (see
    :func:`optocell.batch.conditions.resolve_options`); ``conditions_map``: ``{condition: {key: value}}`` (see :func:`check_conditions`);
    ``engine``: an :class:`~optocell.batch.engine.Engine` (default serial); ``progress(done,
    total)`` is called after every fitted cell, ``page_progress(done, total)`` after every
    contact-sheet page. Everything is validated before anything is
    written; a cell that fails is recorded and the batch goes on.
    """
    from ..io.jsoncsv import write_json
    from .engine import SerialEngine

    t_start = time.perf_counter()
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"out: {str(out)!r} exists and is not a folder")
    cells, options = _cells_and_options(source, base_options, conditions_map, condition)
    todo, reused = plan_batch(cells, options, out, retry_failed)
    engine = engine or SerialEngine()
    log.info("%d cell(s): %d to fit, %d already done (engine %s)", len(cells), len(todo), len(reused), engine.name)
    results = dict(reused)
    _fit_cells(todo, options, out / "cells", engine, progress, results)
    rows = [results[c.key] for c in cells]
    n_warn = sum(1 for r in rows if r.get("status") == "ok" and r.get("warnings"))
    if n_warn:
        log.warning("%d of %d fitted cell(s) have fit warnings (identifiability, bounds): see the warnings column "
                    "of cells.csv", n_warn, len(rows))
    res = BatchResult(out, rows, len(todo), len(reused), 0.0, engine.describe())
    res.written = write_tables(out, rows, options, plot=plot)
    res.written += write_cell_outputs(out, cells, results, plot=plot, time_axis=time_axis, engine=engine,
                                      page_progress=page_progress)
    res.wall_s = time.perf_counter() - t_start
    res.written.append(write_json(out / "batch.json", _batch_record(res, source, condition, options)))
    return res


def _cells_and_options(source, base_options, conditions_map, condition) -> tuple:
    """(the cells of ``source``, ``{condition: FitOptions}``), every input checked."""
    from ..fit.columns import ReadOptions
    from ..specs.fitting import READ_NAMES

    cond_map = check_conditions({"conditions": conditions_map or {}})
    base = dict(base_options or {})
    read_opts = ReadOptions(**{f: base[n] for n, f in READ_NAMES if base.get(n) is not None})
    cells = read_cells(source, condition=condition, read_options=read_opts)
    if not cells:
        raise InputError("CELLS: no cells to fit")
    conds = list(dict.fromkeys(c.condition for c in cells))
    return cells, options_for_conditions(conds, dict(base_options or {}), cond_map)


def _fit_cells(todo: list, options: dict, cdir: Path, engine, progress, results: dict) -> None:
    """Fit the cells ``todo`` on ``engine``; each result is written to ``cdir`` as it arrives
    (``results[cell key]``; a failed cell is recorded with its reason)."""
    from ..io.jsoncsv import write_json
    from .engine import TaskError, run_tasks

    cdir.mkdir(parents=True, exist_ok=True)
    tasks = [{"cell": c.to_task(), "options": options[c.condition].to_dict()} for c in todo]
    done = [0]
    if progress is not None and todo:
        progress(0, len(todo))  # the bar from the start, not after the first cell (~20 s with --select)

    def on_result(i, res):
        c = todo[i]
        if isinstance(res, TaskError):
            log.warning("cell %s (%s) failed: %s", c.cell_id, c.condition, res.reason)
            if not res.input_error:
                log.debug("cell %s traceback:\n%s", c.cell_id, res.traceback)
            res = failed_result(c, res.reason)
        rec = cell_record(res, c, options[c.condition], load_json(cdir / f"{c.key}.json"))
        write_json(cdir / f"{c.key}.json", rec)
        results[c.key] = rec
        done[0] += 1
        if progress is not None:
            progress(done[0], len(todo))

    run_tasks(cell_task, tasks, engine, on_result=on_result)


def _batch_record(res: BatchResult, source, condition, options: dict) -> dict:
    """batch.json: the command line, options (and their sha256), engine, counts, software."""
    from ..io.provenance import run_record, software_versions

    return {"command": "batch", **run_record(), "source": str(source), "condition": condition,
            "options": {c: o.to_dict() for c, o in options.items()},
            "options_sha256": {c: o.sha256() for c, o in options.items()},
            "engine": res.engine, **res.summary(), "wall_s": res.wall_s, "software": software_versions()}
