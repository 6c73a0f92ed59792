"""Many cells' maps fitted on the batch engines (issue 18, item 8): serial, processes or Dask.

A task carries plain data only — the cell's map arrays, its mask (on the grid, and optionally
at its own resolution for the outline), the fit settings and the cell parameters — so workers
need no shared file system, as for curve batches. :func:`map_cell_task` runs
:func:`optocell.maps.stack.prepare` and :func:`optocell.maps.fit.fit_maps` in the worker (each
worker meshes a pattern and builds its Y basis once; the disk cache shares them) and returns the
numbers of ``map_fit.json`` without the big arrays. :func:`fit_map_cells` runs the tasks on an
engine and returns one row per cell, in input order; a cell that fails gives a row with
``error`` (the others go on).

Example::

    from optocell.batch.engine import SerialEngine
    rows = fit_map_cells({"c1": maps1, "c2": maps2}, MapFitSettings(E_s_kPa=10), SerialEngine())
"""

from __future__ import annotations

import dataclasses
from typing import Optional

from .engine import Engine, SerialEngine, TaskError

__all__ = ["map_cell_task", "map_cell_tasks", "fit_map_cells", "ROW_KEYS"]

#: the per-cell numbers of a map batch (their units in the names)
ROW_KEYS = ("sigma_back_kPa", "sigma_back_kPa_err", "lp_um", "lp_um_err", "lp_unresolved", "resolution_um",
            "r_squared", "aic", "strain_energy_pJ", "contractility_nN", "total_force_nN",
            "mean_normal_tension_mN_per_m", "n_frames")


def _maps_dict(maps) -> dict:
    keys = ("tx_kPa", "ty_kPa", "pixel_um", "ux_um", "uy_um", "origin_um", "times_s", "frames", "mask")
    return {k: getattr(maps, k) for k in keys}


def map_cell_tasks(cells: dict, settings, *, cell_params: Optional[dict] = None, mesh_size_um=None,
                   outline_masks: Optional[dict] = None) -> list:
    """One task per ``{cell_id: TractionMaps}`` (each with its mask)."""
    s = dataclasses.asdict(settings)
    return [{"cell_id": str(cid), "maps": _maps_dict(m), "settings": s, "cell": dict(cell_params or {}),
             "mesh_size_um": mesh_size_um, "outline_mask": (outline_masks or {}).get(cid)} for cid, m in cells.items()]


def map_cell_task(task: dict) -> dict:
    """Fit one cell's maps (in a worker); → the :data:`ROW_KEYS` numbers and the cell id."""
    from ..maps.fit import MapFitSettings, fit_maps, summary
    from ..maps.stack import prepare
    from ..params import Cell
    from ..tractionmaps import TractionMaps

    s = dict(task["settings"])
    for k in ("lp_range_um", "resolution_range_um"):
        if s.get(k) is not None:
            s[k] = tuple(s[k])
    prep = prepare(TractionMaps(**task["maps"]), MapFitSettings(**s), cell=Cell(**task["cell"]),
                   mesh_size_um=task["mesh_size_um"], outline_mask=task.get("outline_mask"))
    doc = summary(fit_maps(prep.data, prep.system, prep.settings, prep.registration))
    return {"cell_id": task["cell_id"], **{k: doc.get(k) for k in ROW_KEYS}, "warnings": doc["warnings"]}


def fit_map_cells(cells: dict, settings, engine: Optional[Engine] = None, **kw) -> list:
    """Fit every cell of ``{cell_id: TractionMaps}`` on ``engine`` (default serial); one row per
    cell in input order (a failed cell: ``{"cell_id", "error"}``)."""
    tasks = map_cell_tasks(cells, settings, **kw)
    rows: list = [None] * len(tasks)
    with (engine or SerialEngine()) as eng:
        for i, res in eng.run(map_cell_task, tasks):
            if isinstance(res, TaskError):
                rows[i] = {"cell_id": tasks[i]["cell_id"], "error": res.reason}
            else:
                rows[i] = res
    return rows
