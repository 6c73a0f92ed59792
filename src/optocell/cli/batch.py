"""``optocell batch``: fit every cell of a data set.

CELLS is one long CSV table (cell_id, condition, time_s, strain_energy_pJ[, pa_time_s]) or a
folder of per-cell CSV files (time_s, strain_energy_pJ; the file name is the cell id, a
sub-folder name the condition). The ``optocell fit`` options apply to every cell; a TOML map
(--conditions MAP.toml) can set pattern, area, lp, motor, model, profile, pa_time and
mesh_size per condition:

    [conditions.hazard]
    pattern = "hazard"
    area = 1000
    lp = 2.97

Outputs in --out DIR: cells/<cell_id>.json (one per cell, written as it finishes),
cells.csv (one row per cell: parameters with the keys of ``optocell fit --json``, their
*_stderr, rss, reduced_chi2, aic, bic, status, reason), conditions.csv (mean ± std per
condition), parameters.png, batch.json, curves/<cell_id>.csv (data, model and residual of
every fitted cell), contact_sheet.png (data vs fit, one panel per cell, 24 a page; further
pages contact_sheet_2.png, ...) and, with --select,
selection_<condition>.csv (every law × profile ranked per condition). Re-running the same command resumes: finished cells
are not fitted again; cells whose options or data changed are refitted. A cell whose fit fails
is recorded (status failed, reason) and the batch goes on.

Engines: local processes by default (--workers N, one BLAS thread each; --workers 1 runs in
this process); --scheduler local starts a Dask LocalCluster; --scheduler tcp://HOST:PORT uses
a running Dask scheduler (pip install 'optocell[dask]'). --json prints {cells_ok,
cells_failed, out, cells_fitted, cells_reused}.
"""

from __future__ import annotations

import logging
from pathlib import Path

from ..errors import InputError
from . import options
from .common import Progress, print_json, print_table

__all__ = ["register", "base_options", "batch_files", "run"]

log = logging.getLogger(__name__)

def register(subparsers) -> None:
    options.add_command(subparsers, "batch", run, "fit every cell of a data set (resumable; local processes or Dask)",
                        ("cells", {"metavar": "CELLS.csv", "help": "long table (cell_id, condition, time_s, "
                                   "strain_energy_pJ) or a folder of per-cell CSVs"}), __doc__)


def base_options(spec) -> dict:
    """The fit options given explicitly (flags), by name, for :func:`optocell.batch.cells.run_batch`."""
    from ..specs import table as T

    keep = {o.name for o in T.options_for("batch") if o.spec in ("geometry", "model", "protocol", "fit", None)}
    keep -= {"condition", "conditions", "retry_failed"}
    v = spec.values()
    return {k: v[k] for k in keep if spec.origin(k) in ("given", "config")}


def batch_files(out: Path, res) -> list:
    """The files of this batch run: its tables and the JSON of every cell of its data."""
    import json

    mine = {(r["cell_id"], r["condition"]) for r in res.rows}
    files = [Path(w).relative_to(out).as_posix() if Path(w).is_relative_to(out) else Path(w).name
             for w in res.written]  # curves/<cell>.csv are in a sub-folder
    for f in sorted((Path(out) / "cells").glob("*.json")):
        try:
            d = json.loads(f.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if isinstance(d, dict) and (d.get("cell_id"), d.get("condition")) in mine:
            files.append(f"cells/{f.name}")
    return files


def run(args) -> int:
    from ..batch.cells import run_batch
    from ..batch.conditions import read_conditions
    from ..batch.engine import check_scheduler, make_engine
    from .fit import check_out

    spec = options.run_spec(args, "batch")
    out = check_out(spec.output.out)
    _check_out_apart(out, args.cells)
    check_scheduler(spec.engine.scheduler)
    cond_map = read_conditions(spec.fit.conditions) if spec.fit.conditions else None
    progress = Progress("cell", enabled=not (spec.output.no_progress or spec.output.json))
    pages = Progress("page", enabled=progress.enabled, desc="contact sheet")  # 42 pages for 1000 cells
    from ..io.outdir import resumable_dir

    try:
        # locked for the run, resumable; at the end the folder holds exactly this run's files
        with resumable_dir(out, "batch", ["cells/*.json"], overwrite=bool(getattr(args, "overwrite", False))) as folder:
            with make_engine(spec.engine.scheduler, spec.engine.workers) as engine:
                res = run_batch(args.cells, out, base_options(spec), conditions_map=cond_map, engine=engine,
                                condition=spec.fit.condition, retry_failed=bool(spec.fit.retry_failed),
                                progress=progress, plot=not spec.output.no_plot,
                                time_axis=spec.output.time_axis or "s", page_progress=pages)
            folder.keep(batch_files(out, res))
    finally:
        progress.close()
        pages.close()
    if spec.output.json:
        print_json(res.summary())
        return _all_failed(res)
    print_table({"cells": len(res.rows), "ok": res.cells_ok, "failed": res.cells_failed,
                 "fitted now": res.cells_fitted, "reused": res.cells_reused, "engine": res.engine.get("engine"),
                 "wall_s": res.wall_s})
    from ..specs.spec import cli_message

    for r in res.rows:
        if r["status"] != "ok":  # the library's reason, its fields shown as the flags of batch
            print(f"failed: {r['cell_id']} ({r['condition']}): {cli_message(r['reason'], 'batch')}")
    names = [Path(w).name for w in res.written if Path(w).parent.name != "curves"]
    extra = " and cells/*.json" + (", curves/*.csv" if any(Path(w).parent.name == "curves" for w in res.written) else "")
    print(f"wrote {', '.join(names)}{extra} to {out}")
    return _all_failed(res)


def _all_failed(res) -> int:
    """Exit status 1 (one line, with the count) when no cell could be fitted; the tables are written."""
    if res.rows and res.cells_ok == 0:
        first = next((r.get("reason") for r in res.rows if r.get("reason")), "")
        raise InputError(f"CELLS: all {len(res.rows)} cell(s) failed (first reason: {first}); see cells.csv")
    return 0


def _check_out_apart(out, cells) -> None:
    """--out must not be the per-cell input folder nor hold it (the run replaces its contents)."""
    o, c = Path(out).resolve(), Path(cells).resolve()
    if o == c or o in c.parents:
        raise InputError(f"--out: {out} is (or holds) the input {cells}; choose a folder outside it")
