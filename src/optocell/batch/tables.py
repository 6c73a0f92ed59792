"""The tables of a batch folder: ``cells.csv`` (one row per cell), ``conditions.csv`` (mean ±
std per condition) and ``parameters.png``."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Optional

from .task import PARAMETERS, STATISTICS

__all__ = ["CELL_COLUMNS", "EXTRA_COLUMNS", "cell_columns", "condition_columns", "write_tables", "write_cell_outputs",
           "sheet_page_task", "read_cells_csv"]

#: leading columns of cells.csv, in order
CELL_COLUMNS = (("cell_id", "condition") + PARAMETERS + tuple(f"{p}_stderr" for p in PARAMETERS) + STATISTICS
                + ("status", "reason"))
#: further columns of cells.csv (after the contract columns)
EXTRA_COLUMNS = ("n_points", "model", "profile", "pattern", "area_um2", "lp_um", "motor", "drift_pJ_per_s",
                 "drift_stderr_pJ_per_s", "residuals_systematic", "aic_winner", "n_warnings", "warnings",
                 # the fitted system's geometry (area_um2 above is its cell area, issue 19)
                 "adhesive_area_um2", "size_um", "arm_width_um", "pa_motor", "lp_source", "pattern_file_sha256")


_TEXT = ("cell_id", "condition", "status", "reason", "model", "profile", "pattern", "motor", "residuals_systematic",
         "aic_winner", "pa_motor", "lp_source", "pattern_file_sha256")


def cell_columns(rows: list) -> dict:
    """``cells.csv`` as ``{column: values}`` (None → NaN for numbers, "" for text)."""
    cols = {}
    for k in CELL_COLUMNS + EXTRA_COLUMNS:
        vals = []
        for r in rows:
            v = r.get(k)
            if k == "warnings":
                v = "; ".join(r.get("warnings") or [])
            elif k == "n_warnings":
                v = len(r.get("warnings") or []) if r.get("status") == "ok" else float("nan")
            if isinstance(v, bool):
                v = str(v).lower()
            if v is None:
                v = "" if k in _TEXT else float("nan")
            vals.append(v)
        cols[k] = vals
    return cols


def condition_columns(rows: list, options: Optional[dict] = None) -> dict:
    """``conditions.csv``: per condition the counts and mean ± std (ddof 1) of every parameter
    over the cells that were fitted successfully."""
    import numpy as np

    conds = list(dict.fromkeys(r["condition"] for r in rows))
    cols: dict = {"condition": conds, "n_cells": [], "n_ok": [], "n_failed": []}
    if options:
        cols.update({"pattern": [], "area_um2": [], "lp_um": [], "adhesive_area_um2": []})
    for p in PARAMETERS:
        cols[f"{p}_mean"] = []
        cols[f"{p}_std"] = []
    for c in conds:
        rs = [r for r in rows if r["condition"] == c]
        ok = [r for r in rs if r["status"] == "ok"]
        cols["n_cells"].append(len(rs))
        cols["n_ok"].append(len(ok))
        cols["n_failed"].append(len(rs) - len(ok))
        if options:
            o = options.get(c)
            fitted = next((r for r in ok if r.get("area_um2") is not None and r.get("adhesive_area_um2") is not None),
                          None)  # the fitted system's pattern and areas, not the option defaults
            cols["pattern"].append(fitted["pattern"] if fitted else o.pattern if o else "")
            cols["area_um2"].append(fitted["area_um2"] if fitted else o.area_um2 if o else float("nan"))
            cols["lp_um"].append(o.lp_um if o and o.lp_um is not None else float("nan"))
            cols["adhesive_area_um2"].append(fitted["adhesive_area_um2"] if fitted else float("nan"))
        for p in PARAMETERS:
            v = np.array([r[p] for r in ok if r.get(p) is not None], dtype=float)
            cols[f"{p}_mean"].append(float(v.mean()) if v.size else float("nan"))
            cols[f"{p}_std"].append(float(v.std(ddof=1)) if v.size > 1 else float("nan"))
    return cols


def write_tables(out: Path, rows: list, options: Optional[dict] = None, plot: bool = True) -> list:
    """Write cells.csv, conditions.csv (and parameters.png) atomically; return the paths."""
    from ..atomicfile import atomic_path
    from ..io.jsoncsv import write_csv

    written = [write_csv(out / "cells.csv", cell_columns(rows)), write_csv(out / "conditions.csv",
                                                                         condition_columns(rows, options))]
    if plot:
        from ..plot.batch import plot_parameter_distributions
        from ..plot.common import png_bytes

        data = png_bytes(plot_parameter_distributions(rows))
        with atomic_path(out / "parameters.png") as tmp:
            tmp.write_bytes(data)
        written.append(out / "parameters.png")
    return written


def write_cell_outputs(out: Path, cells: list, results: dict, plot: bool = True, time_axis: str = "s",
                       engine=None, page_progress=None) -> list:
    """Per-cell model curves ``curves/<cell>.csv`` (time_s, strain_energy_pJ,
    model_strain_energy_pJ, residual_pJ), ``contact_sheet.png`` (one data-vs-fit panel per cell;
    24 a page, further pages ``contact_sheet_2.png`` ...; ``time_axis`` s, min or pa)
    and, when the cells carry a ranking (``--select``), ``selection_<condition>.csv`` (the
    combinations ranked per condition, :func:`optocell.fit.selection.rank_per_condition`).
    The contact-sheet pages are drawn on ``engine`` (the batch's workers; default serial): a
    1000-cell batch has 42 pages of about a second each; ``page_progress(done, total)`` is called
    as they finish."""
    import numpy as np

    from ..fit.selection import rank_per_condition
    from ..io.jsoncsv import write_csv
    from .celldata import safe_name

    written = []
    for c in cells:
        r = results.get(c.key) or {}
        cur = r.get("curve")
        if r.get("status") != "ok" or not cur:
            continue
        d, m = np.asarray(cur["strain_energy_pJ"], float), np.asarray(cur["model_strain_energy_pJ"], float)
        written.append(write_csv(out / "curves" / f"{c.key}.csv", {"time_s": cur["time_s"], "strain_energy_pJ": d,
                                                                  "model_strain_energy_pJ": m, "residual_pJ": d - m}))
    rows = [results[c.key] for c in cells if c.key in results]
    ranked = rank_per_condition([r for r in rows if r.get("status") == "ok" and r.get("ranking")])
    for cond, table in ranked.items():
        cols = {k: [t[k] for t in table] for k in (table[0] if table else ())}
        written.append(write_csv(out / f"selection_{safe_name(str(cond))}.csv", cols))
    if plot and rows:
        written += _contact_sheets(out, rows, time_axis, engine, page_progress)
    return written


def _contact_sheets(out: Path, rows: list, time_axis: str, engine, page_progress=None) -> list:
    """contact_sheet.png, contact_sheet_2.png, ...: 24 cells a page, drawn on ``engine``."""
    from ..io.atomic import write_bytes
    from ..plot.batch import contact_sheet_pages
    from .engine import SerialEngine, TaskError, run_tasks

    pages = contact_sheet_pages(rows)
    tasks = [{"rows": page, "time_axis": time_axis, "label": f"page {k} of {len(pages)}" if len(pages) > 1 else ""}
             for k, page in enumerate(pages, 1)]
    done = [0]

    def finished(i, res):
        done[0] += 1
        if page_progress is not None:
            page_progress(done[0], len(tasks))

    if page_progress is not None:
        page_progress(0, len(tasks))
    written = []
    for k, res in enumerate(run_tasks(sheet_page_task, tasks, engine or SerialEngine(), on_result=finished), 1):
        if isinstance(res, TaskError):
            raise RuntimeError(f"contact sheet page {k}: {res.reason}")
        written.append(write_bytes(out / ("contact_sheet.png" if k == 1 else f"contact_sheet_{k}.png"), res["png"]))
    return written


def sheet_page_task(task: dict) -> dict:
    """One contact-sheet page drawn (in a batch worker): ``{"rows", "time_axis", "label"}`` →
    ``{"png": bytes}``."""
    from ..plot.batch import plot_contact_sheet
    from ..plot.common import png_bytes

    return {"png": png_bytes(plot_contact_sheet(task["rows"], time_axis=task["time_axis"], page=task["label"]))}


def read_cells_csv(path) -> list:
    """Read a ``cells.csv`` back as a list of dicts (numbers as float, NaN for empty)."""
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    text = set(_TEXT) | {"warnings"}
    out = []
    for r in rows:
        d = {}
        for k, v in r.items():
            if k in text:
                d[k] = v
            else:
                try:
                    d[k] = float(v)
                except ValueError:
                    d[k] = v
        out.append(d)
    return out
