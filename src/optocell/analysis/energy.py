"""Per-cell strain-energy response to photoactivation (Fig. S1f-g).

Input is a long table (one row per cell and time point) with the columns
``cell_id, condition, time_s, strain_energy_pJ`` and the PA time ``pa_time_s``.

Per cell (:class:`CellResponse`)
    ``baseline_pJ``: mean energy of the samples with ``time_s < pa_time_s``;
    ``peak_pJ``/``time_of_peak_s``: the highest value with ``time_s >= pa_time_s`` and its
    time (``time_to_peak_s`` = time_of_peak_s - pa_time_s);
    ``increase_pJ = peak_pJ - baseline_pJ`` (Fig. S1g);
    ``relative_increase = increase_pJ / baseline_pJ`` (dimensionless).
Per condition
    n, mean and sample standard deviation (ddof=1) of those numbers, and the normalised
    mean curve (Fig. S1f): each cell's trace divided by its own baseline, interpolated
    linearly onto the union of all time points of the condition (no extrapolation) and
    averaged over the cells present at each time.
Across conditions
    one-way ANOVA (``scipy.stats.f_oneway``) and Tukey's HSD
    (``scipy.stats.tukey_hsd``, 95 % confidence intervals) of one per-cell metric,
    by default ``increase_pJ``.
"""

from __future__ import annotations

import csv
import logging
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import InputError

__all__ = ["ENERGY_COLUMNS", "METRICS", "EnergyTable", "read_energy_table", "table_from_records", "CellResponse",
           "ConditionCurve", "EnergyResult", "cell_response", "normalized_curve", "anova_tukey", "analyze_energy",
           "cells_columns", "curves_columns"]

log = logging.getLogger(__name__)

ENERGY_COLUMNS = ("cell_id", "condition", "time_s", "strain_energy_pJ")
METRICS = ("increase_pJ", "relative_increase", "baseline_pJ", "peak_pJ")


@dataclass
class EnergyTable:
    cell_id: np.ndarray  #: str
    condition: np.ndarray  #: str
    time_s: np.ndarray
    strain_energy_pJ: np.ndarray


def read_energy_table(path: str | os.PathLike, options=None) -> EnergyTable:
    """Read the long table with the readers of ``optocell fit`` (any delimiter, decimal commas,
    units in the column names converted to s and pJ, see :mod:`optocell.fit.columns`; ``options``
    a :class:`~optocell.fit.columns.ReadOptions`). Raises :class:`InputError` naming the file
    for missing columns and the line for bad numbers; rows with a missing value are dropped
    (logged)."""
    from ..fit.data import read_columns

    cols = read_columns(path, options, required=("cell_id", "condition", "time", "energy"), optional=())
    v = cols.values
    t, e = v["time_s"], v["strain_energy_pJ"]
    keep = np.isfinite(t) & np.isfinite(e)
    if (~keep).any():
        log.warning("%s: dropped %d row(s) with a missing value (lines %s)", cols.table.name, int((~keep).sum()),
                    ", ".join(str(int(x)) for x in cols.lines[~keep][:8]))
    cid, cond = v["cell_id"][keep], v["condition"][keep]
    for name, arr in (("cell_id", cid), ("condition", cond)):
        empty = np.flatnonzero(arr == "")
        if empty.size:
            raise InputError(f"{name}: empty on line {int(cols.lines[keep][empty[0]])} of {cols.table.name}")
    if not keep.any():
        raise InputError(f"{cols.table.source}: no data rows")
    return EnergyTable(cid, cond, t[keep], e[keep])


def table_from_records(records: Sequence[dict]) -> EnergyTable:
    """Build an :class:`EnergyTable` from dicts with the four columns."""
    for k in ENERGY_COLUMNS:
        if records and k not in records[0]:
            raise InputError(f"records: missing key {k!r}; required: {', '.join(ENERGY_COLUMNS)}")
    return EnergyTable(
        np.array([str(r["cell_id"]) for r in records], dtype=object),
        np.array([str(r["condition"]) for r in records], dtype=object),
        np.array([float(r["time_s"]) for r in records]),
        np.array([float(r["strain_energy_pJ"]) for r in records]),
    )


@dataclass
class CellResponse:
    cell_id: str
    condition: str
    baseline_pJ: float
    peak_pJ: float
    increase_pJ: float
    relative_increase: float
    time_of_peak_s: float
    time_s: np.ndarray
    strain_energy_pJ: np.ndarray
    pa_time_s: float = 0.0

    @property
    def time_to_peak_s(self) -> float:
        """Time of the peak after the PA time [s]."""
        return self.time_of_peak_s - self.pa_time_s

    def to_dict(self) -> dict:
        return {
            "cell_id": self.cell_id,
            "condition": self.condition,
            "baseline_pJ": self.baseline_pJ,
            "peak_pJ": self.peak_pJ,
            "increase_pJ": self.increase_pJ,
            "relative_increase": self.relative_increase,
            "time_of_peak_s": self.time_of_peak_s,
            "time_to_peak_s": self.time_to_peak_s,
        }


@dataclass
class ConditionCurve:
    time_s: np.ndarray
    mean: np.ndarray  #: normalised energy U/U_baseline (dimensionless)
    std: np.ndarray
    n: np.ndarray


@dataclass
class EnergyResult:
    pa_time_s: float
    metric: str
    cells: list
    conditions: list  #: in order of first appearance
    summary: dict  #: condition -> {n, <metric>_mean, <metric>_std, ...}
    curves: dict  #: condition -> ConditionCurve
    anova: dict | None
    tukey: list

    def to_dict(self) -> dict:
        return {
            "pa_time_s": self.pa_time_s,
            "metric": self.metric,
            "cells": [c.to_dict() for c in self.cells],
            "conditions": self.summary,
            "anova": self.anova,
            "tukey": self.tukey,
        }

    def groups(self, metric: str | None = None) -> dict:
        m = metric or self.metric
        return {c: np.array([getattr(x, m) for x in self.cells if x.condition == c]) for c in self.conditions}


def _unit_suffix(metric: str) -> str:
    return "_pJ" if metric.endswith("_pJ") else ""


def cell_response(cell_id: str, condition: str, t: np.ndarray, e: np.ndarray, pa_time_s: float) -> CellResponse:
    order = np.argsort(t, kind="stable")
    t, e = t[order], e[order]
    if len(np.unique(t)) != len(t):
        raise InputError(f"cell_id {cell_id!r}: duplicate time_s values")
    before = t < pa_time_s
    after = ~before
    if not before.any():
        raise InputError(f"cell_id {cell_id!r}: no time point before the PA time {pa_time_s:g} s (needed for the baseline)")
    if not after.any():
        raise InputError(f"cell_id {cell_id!r}: no time point at or after the PA time {pa_time_s:g} s")
    base = float(np.mean(e[before]))
    k = int(np.argmax(np.where(after, e, -np.inf)))
    peak = float(e[k])
    inc = peak - base
    if base > 0:
        rel = inc / base
    else:
        log.warning("cell %s: baseline %.3g pJ <= 0, relative increase undefined", cell_id, base)
        rel = float("nan")
    return CellResponse(cell_id, condition, base, peak, inc, rel, float(t[k]), t, e, float(pa_time_s))


def normalized_curve(cells: Sequence[CellResponse]) -> ConditionCurve:
    """Mean ± std over cells of U(t)/U_baseline on the union of their time points."""
    tt = np.unique(np.concatenate([c.time_s for c in cells]))
    rows = []
    for c in cells:
        y = np.interp(tt, c.time_s, c.strain_energy_pJ / c.baseline_pJ) if c.baseline_pJ > 0 else np.full(tt.shape, np.nan)
        y[(tt < c.time_s[0]) | (tt > c.time_s[-1])] = np.nan
        rows.append(y)
    Y = np.vstack(rows)
    n = np.sum(np.isfinite(Y), axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.nansum(Y, axis=0) / np.where(n > 0, n, np.nan)
        dev = np.where(np.isfinite(Y), Y - mean, 0.0)
        std = np.sqrt(np.sum(dev**2, axis=0) / np.where(n > 1, n - 1, np.nan))
    return ConditionCurve(tt, mean, std, n)


def anova_tukey(groups: dict, unit_suffix: str = "") -> tuple:
    """One-way ANOVA ``{"F", "p"}`` and Tukey HSD pairs for ``{condition: values}``.

    Returns ``(None, [])`` (with a warning) with fewer than two conditions or when a
    condition has fewer than two values.
    """
    from scipy import stats

    names = list(groups)
    vals = [np.asarray(groups[n], float) for n in names]
    vals = [v[np.isfinite(v)] for v in vals]
    if len(names) < 2 or any(len(v) < 2 for v in vals):
        log.warning("ANOVA needs >= 2 conditions with >= 2 cells each; skipped")
        return None, []
    F, p = stats.f_oneway(*vals)
    anova = {"F": float(F), "p": float(p), "df_between": len(vals) - 1, "df_within": int(sum(len(v) for v in vals) - len(vals))}
    th = stats.tukey_hsd(*vals)
    ci = th.confidence_interval(0.95)
    pairs = []
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            pairs.append(
                {
                    "a": names[i],
                    "b": names[j],
                    f"mean_difference{unit_suffix}": float(th.statistic[i, j]),
                    f"ci_low{unit_suffix}": float(ci.low[i, j]),
                    f"ci_high{unit_suffix}": float(ci.high[i, j]),
                    "p": float(th.pvalue[i, j]),
                }
            )
    return anova, pairs


def analyze_energy(table: EnergyTable, pa_time_s: float, metric: str = "increase_pJ") -> EnergyResult:
    """Per-cell, per-condition and across-condition analysis (see the module docstring).

    A ``cell_id`` is identified together with its condition (the same id in two
    conditions is two cells).
    """
    from ..errors import require_finite

    pa = require_finite(pa_time_s, "pa_time_s")
    if metric not in METRICS:
        raise InputError(f"metric: {metric!r} is not allowed; choose one of {', '.join(METRICS)}")
    keys = list(dict.fromkeys(zip(table.condition, table.cell_id)))
    conditions = list(dict.fromkeys(table.condition))
    cells = []
    for cond, cid in keys:
        sel = (table.condition == cond) & (table.cell_id == cid)
        cells.append(cell_response(str(cid), str(cond), table.time_s[sel], table.strain_energy_pJ[sel], pa))
    summary, curves = {}, {}
    for cond in conditions:
        cc = [c for c in cells if c.condition == cond]
        entry = {"n_cells": len(cc)}
        for m in METRICS + ("time_to_peak_s",):
            v = np.array([getattr(c, m) for c in cc], float)
            base, unit = (m[:-3], "_pJ") if m.endswith("_pJ") else ((m[:-2], "_s") if m.endswith("_s") else (m, ""))
            entry[f"{base}_mean{unit}"] = float(np.nanmean(v))
            entry[f"{base}_std{unit}"] = float(np.nanstd(v, ddof=1)) if len(v) > 1 else float("nan")
        summary[cond] = entry
        curves[cond] = normalized_curve(cc)
    res = EnergyResult(pa, metric, cells, conditions, summary, curves, None, [])
    res.anova, res.tukey = anova_tukey(res.groups(), _unit_suffix(metric))
    log.info("energy: %d cells in %d conditions; ANOVA %s", len(cells), len(conditions), res.anova)
    return res


def cells_columns(res: EnergyResult) -> dict:
    """Per-cell table (for CSV)."""
    rows = [c.to_dict() for c in res.cells]
    return {k: [r[k] for r in rows] for k in rows[0]}


def curves_columns(res: EnergyResult) -> dict:
    """Normalised mean curves in long format (for CSV)."""
    cond, t, m, s, n = [], [], [], [], []
    for c, cv in res.curves.items():
        cond += [c] * len(cv.time_s)
        t += list(cv.time_s)
        m += list(cv.mean)
        s += list(cv.std)
        n += list(cv.n)
    return {"condition": cond, "time_s": t, "normalized_energy_mean": m, "normalized_energy_std": s, "n_cells": n}
