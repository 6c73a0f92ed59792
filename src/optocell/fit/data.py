"""Reading and validating measured strain-energy curves, as labs export them.

Files are read by :mod:`optocell.fit.table` (encoding, delimiter, decimal commas, header-less
files) and their columns found and converted to s and pJ by :mod:`optocell.fit.columns`
(``time_min``, ``frame`` with a frame interval, ``strain_energy_fJ``, ``Energy (J)``, ...); see
those modules and docs/formats.md. The conversions applied, the file's name and sha256 are kept
on the curve (:attr:`EnergyCurve.conversions`, :attr:`EnergyCurve.read_info`).

Layouts:

* **curve**: time, energy and optionally std *or* sem and ``n`` (cells averaged per frame);
* **long table**: one row per cell and frame, with a ``cell_id`` column and optionally
  ``condition``; the population mean ± std (ddof = 1) and n are built per frame.
  With several conditions in the file one must be chosen (``condition=``).

PA onset: ``pa_time_s`` argument (the CLI's ``--pa-time``) or a metadata column ``pa_time_s``
(constant per file, or per cell in a long table: then every cell is aligned to its own onset
and the curve's onset is 0 s). Both given and different → error.

Checks (each a one-line :class:`~optocell.errors.InputError` naming the column/option and the
file): empty file, missing or ambiguous columns (all listed in one message), values that are
not numbers or are infinite (naming the line), energies < 0, units that cannot be right
(energies above 1e5 pJ look like fJ/aJ, all below 1e-5 pJ look like J; time spans above 1e5 s
look like ms), a time given twice, too few frames before (``min_pre``) or after (``min_post``)
PA. Rows out of time order are sorted (noted). Rows with a missing value (empty, NaN, NA) are
dropped with a logged warning naming their lines.

Per-point uncertainty used to weight fits (:attr:`EnergyCurve.sigma_pJ`): ``sem_pJ`` if
given, else ``std_pJ/√n`` if both given, else ``std_pJ``; ``None`` without either.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from ..errors import InputError

__all__ = ["EnergyCurve", "read_curve", "curve_from_arrays", "write_curve_csv", "MIN_PRE", "MIN_POST"]

log = logging.getLogger(__name__)

TIME = "time_s"
ENERGY = "strain_energy_pJ"
STD = "std_pJ"
SEM = "sem_pJ"
N = "n"
CELL = "cell_id"
CONDITION = "condition"
PA = "pa_time_s"

#: defaults for the minimum numbers of frames before / after PA onset
MIN_PRE = 3
MIN_POST = 6

@dataclass(frozen=True)
class EnergyCurve:
    """A measured mean strain-energy curve, validated; arrays sorted by time."""

    time_s: np.ndarray
    strain_energy_pJ: np.ndarray
    std_pJ: Optional[np.ndarray] = None
    sem_pJ: Optional[np.ndarray] = None
    n: Optional[np.ndarray] = None
    pa_time_s: float = 0.0
    source: Optional[str] = None
    sha256: Optional[str] = None
    n_cells: Optional[int] = None
    condition: Optional[str] = None
    dropped_rows: int = 0
    notes: tuple = field(default_factory=tuple)
    conversions: tuple = field(default_factory=tuple)  #: unit conversions applied on reading
    read_info: Optional[dict] = field(default=None, repr=False, compare=False)  #: how the file was read

    @property
    def sigma_pJ(self) -> Optional[np.ndarray]:
        """Per-point uncertainty used as fit weight (see module docstring), or None."""
        if self.sem_pJ is not None:
            return self.sem_pJ
        if self.std_pJ is not None and self.n is not None:
            return self.std_pJ / np.sqrt(np.maximum(self.n, 1))
        return self.std_pJ

    @property
    def uncertainty_kind(self) -> Optional[str]:
        if self.sem_pJ is not None:
            return "sem_pJ"
        if self.std_pJ is not None:
            return "std_pJ/sqrt(n)" if self.n is not None else "std_pJ"
        return None

    @property
    def pre(self) -> np.ndarray:
        """Mask of the frames before PA onset (t < t_PA)."""
        return self.time_s < self.pa_time_s

    @property
    def post(self) -> np.ndarray:
        return ~self.pre

    def __len__(self) -> int:
        return int(self.time_s.size)

    def describe(self) -> dict:
        return {
            "source": self.source,
            "sha256": self.sha256,
            "n_points": len(self),
            "n_pre_pa": int(self.pre.sum()),
            "n_post_pa": int(self.post.sum()),
            "time_first_s": float(self.time_s[0]),
            "time_last_s": float(self.time_s[-1]),
            "pa_time_s": self.pa_time_s,
            "uncertainty": self.uncertainty_kind,
            "n_cells": self.n_cells,
            "condition": self.condition,
            "dropped_rows": self.dropped_rows,
            "file_name": None if self.source is None else Path(self.source).name,
            "conversions": [dict(c) for c in self.conversions],
            "notes": list(self.notes),
            "read": self.read_info,
        }


# --------------------------------------------------------------------------- building
def curve_from_arrays(time_s, strain_energy_pJ, std_pJ=None, sem_pJ=None, n=None, pa_time_s: float = 0.0,
                      min_pre: int = MIN_PRE, min_post: int = MIN_POST, source: Optional[str] = None,
                      sha256: Optional[str] = None, n_cells=None, condition=None, dropped_rows: int = 0,
                      notes=(), conversions=(), read_info=None) -> EnergyCurve:
    """Validate arrays into an :class:`EnergyCurve` (same checks as :func:`read_curve`;
    rows out of time order are sorted with a note, repeated times refused)."""
    t = _float_array(time_s, TIME)
    u = _float_array(strain_energy_pJ, ENERGY)
    if t.ndim != 1 or u.shape != t.shape:
        raise InputError(f"{ENERGY}: must be a 1-D array as long as {TIME} ({t.shape} vs {u.shape})")
    opt = {}
    for name, arr in ((STD, std_pJ), (SEM, sem_pJ), (N, n)):
        if arr is not None:
            a = _float_array(arr, name)
            if a.shape != t.shape:
                raise InputError(f"{name}: must be as long as {TIME}")
            opt[name] = a
    # drop NaN rows
    keep = np.isfinite(t) & np.isfinite(u)
    for a in opt.values():
        keep &= np.isfinite(a)
    dropped = int((~keep).sum())
    if dropped:
        log.warning("dropped %d data row(s) containing NaN", dropped)
        t, u = t[keep], u[keep]
        opt = {k: v[keep] for k, v in opt.items()}
    if t.size == 0:
        raise InputError(f"{TIME}: no valid data rows")
    notes = list(notes)
    if np.all(np.isfinite(t)):
        t, both, _ = sort_times(t, {"u": u, **opt}, None, source or "the data", notes)
        u = both.pop("u")
        opt = both
    try:
        pa = float(pa_time_s)
    except (TypeError, ValueError):
        raise InputError(f"pa-time: expected a number of seconds, got {pa_time_s!r}") from None
    if not math.isfinite(pa):
        raise InputError(f"pa-time: must be a finite number of seconds, got {pa_time_s!r}")
    _check_values(t, u, opt)
    npre = int((t < pa).sum())
    npost = int((t >= pa).sum())
    if npre < min_pre:
        raise InputError(f"pa-time: only {npre} frame(s) before the PA onset at {pa:g} s (data start at "
                         f"{t[0]:g} s); the baseline fit needs ≥ {min_pre}")
    if npost < min_post:
        raise InputError(f"pa-time: only {npost} frame(s) at or after the PA onset at {pa:g} s (data end at "
                         f"{t[-1]:g} s); the PA fit needs ≥ {min_post}")
    return EnergyCurve(time_s=t, strain_energy_pJ=u, std_pJ=opt.get(STD), sem_pJ=opt.get(SEM), n=opt.get(N),
                       pa_time_s=pa, source=source, sha256=sha256, n_cells=n_cells, condition=condition,
                       dropped_rows=dropped_rows + dropped, notes=tuple(dict.fromkeys(notes)),
                       conversions=tuple(conversions), read_info=read_info)


def _float_array(values, name: str) -> np.ndarray:
    try:
        return np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected numbers") from None


def _check_values(t: np.ndarray, u: np.ndarray, opt: dict) -> None:
    if np.any(~np.isfinite(t)) or np.any(~np.isfinite(u)):
        raise InputError(f"{TIME}/{ENERGY}: values must be finite")
    if np.any(u < 0):
        i = int(np.flatnonzero(u < 0)[0])
        raise InputError(f"{ENERGY}: strain energies must be ≥ 0, got {u[i]:g} at {t[i]:g} s")
    umax = float(u.max())
    if umax > 1e5:
        raise InputError(f"{ENERGY}: values up to {umax:g} cannot be pJ for a single cell (typical 0.01-100 pJ); "
                         "were they given in fJ or aJ?")
    if umax < 1e-5:
        raise InputError(f"{ENERGY}: all values below 1e-5 cannot be pJ for a cell (typical 0.01-100 pJ); "
                         "were they given in J?")
    span = float(t[-1] - t[0])
    if span > 1e5:
        raise InputError(f"{TIME}: the data span {span:g}, more than a day if seconds; were the times given in ms?")
    for name in (STD, SEM):
        if name in opt and np.any(opt[name] < 0):
            raise InputError(f"{name}: must be ≥ 0")
        if name in opt and np.any(opt[name] == 0):
            raise InputError(f"{name}: zero uncertainty cannot weight a fit; remove the column or give values > 0")
    if N in opt and (np.any(opt[N] < 1) or np.any(opt[N] != np.round(opt[N]))):
        raise InputError(f"{N}: must be whole numbers ≥ 1")


# --------------------------------------------------------------------------- reading
def read_curve(path, pa_time_s: Optional[float] = None, condition: Optional[str] = None,
               min_pre: int = MIN_PRE, min_post: int = MIN_POST, options=None) -> EnergyCurve:
    """Read a strain-energy curve or a long per-cell table (see module docstring).

    ``pa_time_s=None`` means: from the ``pa_time_s`` column if present, else 0 s.
    ``options``: a :class:`~optocell.fit.columns.ReadOptions` (column names, units, frame
    interval, names for a header-less file).
    """
    cols = read_columns(path, options)
    curve = _table_to_curve(cols, pa_time_s, condition, min_pre, min_post)
    log.info("read %s: %d frames (%d before PA at %g s)", cols.table.source, len(curve), int(curve.pre.sum()),
             curve.pa_time_s)
    return curve


def read_columns(path, options=None, required=("time", "energy"),
                 optional=("std", "sem", "n", "cell_id", "condition", "pa_time"), raise_bad: bool = True):
    """Read a table and resolve its columns (:mod:`.table`, :mod:`.columns`); with
    ``raise_bad`` a value that is not a number or is infinite raises naming its line."""
    from .columns import ReadOptions, resolve_columns
    from .table import read_raw_table

    opts = options if options is not None else ReadOptions()
    table = read_raw_table(path, columns=opts.columns)
    cols = resolve_columns(table, opts, required=required, optional=optional)
    if raise_bad:
        for canon in cols.values:
            msg = cols.first_bad(canon)
            if msg:
                raise InputError(msg)
            msg = infinite_value(cols, canon)
            if msg:
                raise InputError(msg)
    return cols


def infinite_value(cols, canon: str) -> Optional[str]:
    """The one-line reason for the first infinite value of a numeric column, or None."""
    v = cols.values[canon]
    if v.dtype == object:
        return None
    bad = np.flatnonzero(np.isinf(v))
    if not bad.size:
        return None
    i = int(bad[0])
    j = cols.table.header.index(cols.used[canon])
    return (f"{canon}: line {cols.table.lines[i]} of {cols.table.name} is infinite ({cols.table.rows[i][j]!r}); "
            "fix or remove the row")


def _drop_missing(cols, names, arrays: dict, lines: np.ndarray, label: str):
    """Drop rows with a missing value in any of ``names`` (logged with their line numbers)."""
    keep = np.ones(lines.size, dtype=bool)
    for k in names:
        if k in arrays and arrays[k].dtype != object:
            keep &= np.isfinite(arrays[k])
    dropped = lines[~keep]
    if dropped.size:
        shown = ", ".join(str(int(x)) for x in dropped[:8]) + (", …" if dropped.size > 8 else "")
        log.warning("%s: dropped %d data row(s) with a missing value (NaN or empty; line %s)", label, dropped.size, shown)
    return {k: v[keep] for k, v in arrays.items()}, lines[keep], int(dropped.size)


def sort_times(t: np.ndarray, arrays: dict, lines: Optional[np.ndarray], where: str, notes: list):
    """Sort rows by time (noted when they were not in order); equal times are refused naming
    both rows. Returns ``(t, arrays, lines)``."""
    rows = lines if lines is not None else np.arange(2, t.size + 2)
    order = np.argsort(t, kind="stable")
    if np.any(np.diff(order) < 0):
        notes.append(f"rows of {where} were not in time order: sorted by time")
        log.info("%s: rows not in time order, sorted by time", where)
        t = t[order]
        arrays = {k: v[order] for k, v in arrays.items()}
        rows = rows[order]
    d = np.diff(t)
    if np.any(d == 0):
        i = int(np.flatnonzero(d == 0)[0])
        what = "lines" if lines is not None else "data rows"
        raise InputError(f"{TIME}: time {t[i]:g} s appears twice in {where} ({what} {int(rows[i])} and "
                         f"{int(rows[i + 1])}); give one value per time (average repeats, or use a long table with "
                         f"{CELL})")
    return t, arrays, (rows if lines is not None else None)


def _table_to_curve(cols, pa_time_s, condition, min_pre, min_post) -> EnergyCurve:
    v = dict(cols.values)
    lines = cols.lines
    name = cols.table.name
    numeric = [k for k in (TIME, ENERGY, STD, SEM, N) if k in v]
    meta = {"source": cols.table.source, "sha256": cols.table.sha256, "conversions": cols.conversions,
            "read_info": cols.info()}
    if CELL in v:
        v, lines, dropped = _drop_missing(cols, (TIME, ENERGY), v, lines, name)
        return _long_table(v, lines, pa_time_s, condition, min_pre, min_post, dropped, meta, name)
    if condition is not None and CONDITION in v:
        sel = v[CONDITION] == condition
        if not sel.any():
            raise InputError(f"condition: {condition!r} not in {name}; found {', '.join(sorted(set(v[CONDITION])))}")
        v = {k: a[sel] for k, a in v.items()}
        lines = lines[sel]
    elif condition is not None:
        raise InputError(f"condition: {name} has no {CONDITION!r} column")
    v, lines, dropped = _drop_missing(cols, numeric, v, lines, name)
    notes = list(cols.table.notes) + list(cols.notes)
    if v[TIME].size == 0:
        raise InputError(f"{TIME}: no valid data rows in {name}")
    t, v, lines = sort_times(v[TIME], v, lines, name, notes)
    pa = _resolve_pa(v.get(PA), pa_time_s)
    if STD in v and SEM in v:
        notes.append("both std_pJ and sem_pJ given; sem_pJ used as weight")
    return curve_from_arrays(t, v[ENERGY], std_pJ=v.get(STD), sem_pJ=v.get(SEM), n=v.get(N), pa_time_s=pa,
                             min_pre=min_pre, min_post=min_post, n_cells=None, dropped_rows=dropped, notes=notes,
                             **meta)


def _resolve_pa(pa_col, pa_time_s) -> float:
    if pa_col is None:
        return 0.0 if pa_time_s is None else pa_time_s
    vals = pa_col[np.isfinite(pa_col)]
    if vals.size == 0:
        raise InputError(f"{PA}: column has no values")
    if np.ptp(vals) > 1e-9 * max(1.0, float(np.abs(vals).max())):
        raise InputError(f"{PA}: must be constant in a single curve (found {vals.min():g} to {vals.max():g} s)")
    col = float(vals[0])
    if pa_time_s is not None and abs(float(pa_time_s) - col) > 1e-9 * max(1.0, abs(col)):
        raise InputError(f"pa-time: {float(pa_time_s):g} s contradicts the file's {PA} column ({col:g} s)")
    return col


def _select_condition(v: dict, lines, condition, name):
    if CONDITION not in v:
        if condition is not None:
            raise InputError(f"condition: {name} has no {CONDITION!r} column")
        return v, lines, None
    found = sorted(set(v[CONDITION]))
    if condition is None:
        if len(found) > 1:
            raise InputError(f"condition: {name} holds {len(found)} conditions ({', '.join(found)}); choose one")
        condition = found[0] if found else None
    elif condition not in found:
        raise InputError(f"condition: {condition!r} not in {name}; found {', '.join(found)}")
    sel = v[CONDITION] == condition
    return {k: a[sel] for k, a in v.items()}, lines[sel], condition


def _cell_onsets(v: dict, ids: list, pa_time_s, notes: list) -> tuple[float, np.ndarray]:
    """The curve's PA onset and the (possibly aligned) times of a long table."""
    t, cells, pa_col = v[TIME], v[CELL], v.get(PA)
    pa = 0.0 if pa_time_s is None else float(pa_time_s)
    if pa_col is None:
        return pa, t
    per_cell = {}
    for c in ids:
        x = pa_col[cells == c]
        x = x[np.isfinite(x)]
        if x.size == 0:
            raise InputError(f"{PA}: missing for cell {c!r}")
        if np.ptp(x) > 1e-9 * max(1.0, float(np.abs(x).max())):
            raise InputError(f"{PA}: must be constant per cell (cell {c!r} has {x.min():g} to {x.max():g} s)")
        per_cell[c] = float(x[0])
    vals = np.array(list(per_cell.values()))
    if np.ptp(vals) <= 1e-9 * max(1.0, float(np.abs(vals).max())):
        return _resolve_pa(vals, pa_time_s), t
    if pa_time_s is not None:
        raise InputError(f"pa-time: cannot override the per-cell {PA} column (cells have different onsets)")
    for c in ids:
        t = np.where(cells == c, t - per_cell[c], t)
    notes.append("cells aligned to their own PA onset (time_s relative to PA)")
    log.info("cells have different PA onsets: aligned each to its own onset")
    return 0.0, t


def _long_table(v, lines, pa_time_s, condition, min_pre, min_post, dropped, meta, name) -> EnergyCurve:
    notes = []
    v, lines, condition = _select_condition(v, lines, condition, name)
    if v[TIME].size == 0:
        raise InputError(f"{TIME}: no valid data rows in {name}")
    cells = v[CELL]
    ids = list(dict.fromkeys(cells))
    pa, t = _cell_onsets(v, ids, pa_time_s, notes)
    u = v[ENERGY]
    for c in ids:
        m = cells == c
        sort_times(t[m], {}, lines[m], f"{name}, cell {c!r}", notes)
        if np.any(u[m] < 0):
            raise InputError(f"{ENERGY}: strain energies must be ≥ 0 (cell {c!r} of {name})")
    mean, std, n = _population(t, u)
    if n.min() < n.max():
        msg = f"cells are not sampled at the same frame times: {int(n.min())} to {int(n.max())} cells per frame"
        notes.append(msg)
        log.warning(msg)
    ncells = len(ids)
    times = np.unique(np.round(t, 6))
    if ncells < 2 or np.all(~np.isfinite(std)):
        log.warning("only one cell: no population std; the fit is unweighted")
        std_out, n_out = None, None
    else:
        # frames with a single cell get no std: use the median std there rather than dropping them
        med = float(np.nanmedian(std))
        std = np.where(np.isfinite(std) & (std > 0), std, med if med > 0 else np.nan)
        std_out, n_out = (std, n) if np.all(np.isfinite(std)) else (None, None)
    return curve_from_arrays(times, mean, std_pJ=std_out, n=n_out, pa_time_s=pa, min_pre=min_pre, min_post=min_post,
                             n_cells=ncells, condition=condition, dropped_rows=dropped, notes=notes, **meta)


def _population(t: np.ndarray, u: np.ndarray):
    """Mean, std (ddof 1; NaN with one cell) and count per frame time."""
    key = np.round(t, 6)
    times = np.unique(key)
    mean, std, n = np.empty(times.size), np.empty(times.size), np.empty(times.size)
    for i, tk in enumerate(times):
        x = u[key == tk]
        mean[i], n[i] = x.mean(), x.size
        std[i] = x.std(ddof=1) if x.size > 1 else np.nan
    return mean, std, n


def write_curve_csv(path, curve: EnergyCurve) -> Path:
    """Write a curve in the simple layout (atomically)."""
    from ..io.jsoncsv import write_csv

    cols = {TIME: curve.time_s, ENERGY: curve.strain_energy_pJ}
    if curve.std_pJ is not None:
        cols[STD] = curve.std_pJ
    if curve.sem_pJ is not None:
        cols[SEM] = curve.sem_pJ
    if curve.n is not None:
        cols[N] = curve.n
    return write_csv(path, cols)
