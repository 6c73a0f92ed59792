"""Reading and validating measured strain-energy curves (issue 4, "Data in").

Accepted CSV layouts (header row required, lines starting with ``#`` are comments):

* **curve**: ``time_s, strain_energy_pJ`` and optionally ``std_pJ`` *or* ``sem_pJ`` and ``n``
  (cells averaged per frame);
* **long table**: one row per cell and frame, with ``cell_id, time_s, strain_energy_pJ`` and
  optionally ``condition``; the population mean ± std (ddof = 1) and n are built per frame.
  With several conditions in the file one must be chosen (``condition=``).

PA onset: ``pa_time_s`` argument (the CLI's ``--pa-time``) or a metadata column ``pa_time_s``
(constant per file, or per cell in a long table: then every cell is aligned to its own onset
and the curve's onset is 0 s). Both given and different → error.

Checks (each a one-line :class:`~optocell.errors.InputError` naming the column/option): empty
file, missing column, non-numeric values, energies < 0, units that cannot be right (energies
above 1e5 pJ look like fJ/aJ, all below 1e-5 pJ look like J; time spans above 1e5 s look like
ms), time not strictly increasing, too few frames before (``min_pre``) or after (``min_post``)
PA. Rows with NaN are dropped with a logged warning.

Per-point uncertainty used to weight fits (:attr:`EnergyCurve.sigma_pJ`): ``sem_pJ`` if
given, else ``std_pJ/√n`` if both given, else ``std_pJ``; ``None`` without either.
"""

from __future__ import annotations

import csv
import io
import logging
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from ..errors import InputError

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

# column names that mean the right quantity in the wrong unit (→ a helpful error)
_WRONG_UNITS = {
    "time": TIME, "t": TIME, "time_ms": TIME, "time_min": TIME, "time_h": TIME, "t_s": TIME, "frame": TIME,
    "strain_energy": ENERGY, "energy": ENERGY, "strain_energy_fj": ENERGY, "strain_energy_j": ENERGY,
    "strain_energy_aj": ENERGY, "strain_energy_nj": ENERGY, "energy_pj": ENERGY, "u_s": ENERGY, "us_pj": ENERGY,
    "strain_energy_pj": ENERGY,
}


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
        }


# --------------------------------------------------------------------------- building
def curve_from_arrays(time_s, strain_energy_pJ, std_pJ=None, sem_pJ=None, n=None, pa_time_s: float = 0.0,
                      min_pre: int = MIN_PRE, min_post: int = MIN_POST, source: Optional[str] = None,
                      sha256: Optional[str] = None, n_cells=None, condition=None, dropped_rows: int = 0,
                      notes=()) -> EnergyCurve:
    """Validate arrays into an :class:`EnergyCurve` (same checks as :func:`read_curve`)."""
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
                       dropped_rows=dropped_rows + dropped, notes=tuple(notes))


def _float_array(values, name: str) -> np.ndarray:
    try:
        return np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected numbers") from None


def _check_values(t: np.ndarray, u: np.ndarray, opt: dict) -> None:
    if np.any(~np.isfinite(t)) or np.any(~np.isfinite(u)):
        raise InputError(f"{TIME}/{ENERGY}: values must be finite")
    d = np.diff(t)
    if np.any(d <= 0):
        i = int(np.flatnonzero(d <= 0)[0])
        raise InputError(f"{TIME}: must strictly increase; {t[i + 1]:g} s follows {t[i]:g} s (data row {i + 2})")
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
               min_pre: int = MIN_PRE, min_post: int = MIN_POST) -> EnergyCurve:
    """Read a strain-energy curve or a long per-cell table from CSV (see module docstring).

    ``pa_time_s=None`` means: from the ``pa_time_s`` column if present, else 0 s.
    """
    from .stats import sha256_file

    p = Path(path)
    if not p.exists():
        raise InputError(f"DATA: file not found: {p}")
    if p.is_dir():
        raise InputError(f"DATA: is a folder, expected a CSV file: {p}")
    text = p.read_text(encoding="utf-8-sig", errors="replace")
    header, rows = _parse_csv(text, "DATA")
    digest = sha256_file(p)
    curve = _table_to_curve(header, rows, pa_time_s, condition, min_pre, min_post, source=str(p), sha256=digest)
    log.info("read %s: %d frames (%d before PA at %g s)", p, len(curve), int(curve.pre.sum()), curve.pa_time_s)
    return curve


def _parse_csv(text: str, label: str) -> tuple[list[str], list[list[str]]]:
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise InputError(f"{label}: the file is empty (expected a header row and data rows)")
    reader = csv.reader(io.StringIO("\n".join(lines)))
    rows = [r for r in reader]
    header = [h.strip() for h in rows[0]]
    body = rows[1:]
    if not body:
        raise InputError(f"{label}: the file has a header but no data rows")
    for i, r in enumerate(body):
        if len(r) != len(header):
            raise InputError(f"{label}: data row {i + 2} has {len(r)} fields, the header has {len(header)}")
    return header, body


def _require_columns(header: list[str], required: tuple[str, ...], label: str = "DATA") -> None:
    for col in required:
        if col in header:
            continue
        hint = ""
        for h in header:
            if _WRONG_UNITS.get(h.strip().lower()) == col and h != col:
                hint = f" (found {h!r}: convert to the unit in the name and rename the column)"
                break
        raise InputError(f"{col}: required column missing in {label}{hint}; columns found: {', '.join(header)}")


def _column(header, rows, name, numeric=True):
    j = header.index(name)
    vals = [r[j].strip() for r in rows]
    if not numeric:
        return np.array(vals, dtype=object)
    out = np.empty(len(vals))
    for i, v in enumerate(vals):
        if v == "" or v.lower() in ("nan", "na", "n/a", "null", "none"):
            out[i] = np.nan
            continue
        try:
            out[i] = float(v)
        except ValueError:
            raise InputError(f"{name}: data row {i + 2} is not a number: {v!r}") from None
    return out


def _table_to_curve(header, rows, pa_time_s, condition, min_pre, min_post, source=None, sha256=None) -> EnergyCurve:
    _require_columns(header, (TIME, ENERGY))
    t = _column(header, rows, TIME)
    u = _column(header, rows, ENERGY)
    notes = []
    pa_col = _column(header, rows, PA) if PA in header else None

    if CELL in header:
        return _long_table(header, rows, t, u, pa_col, pa_time_s, condition, min_pre, min_post, source, sha256)
    if condition is not None and CONDITION in header:
        cond = _column(header, rows, CONDITION, numeric=False)
        sel = cond == condition
        if not sel.any():
            raise InputError(f"condition: {condition!r} not in the file; found {', '.join(sorted(set(cond)))}")
        rows = [r for r, s in zip(rows, sel) if s]
        t, u = t[sel], u[sel]
        pa_col = pa_col[sel] if pa_col is not None else None
    elif condition is not None:
        raise InputError(f"condition: the file has no {CONDITION!r} column")
    pa = _resolve_pa(pa_col, pa_time_s)
    std = _column(header, rows, STD) if STD in header else None
    sem = _column(header, rows, SEM) if SEM in header else None
    n = _column(header, rows, N) if N in header else None
    if std is not None and sem is not None:
        notes.append("both std_pJ and sem_pJ given; sem_pJ used as weight")
    return curve_from_arrays(t, u, std_pJ=std, sem_pJ=sem, n=n, pa_time_s=pa, min_pre=min_pre, min_post=min_post,
                             source=source, sha256=sha256, notes=notes, n_cells=None)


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


def _long_table(header, rows, t, u, pa_col, pa_time_s, condition, min_pre, min_post, source, sha256) -> EnergyCurve:
    cells = _column(header, rows, CELL, numeric=False)
    notes = []
    if CONDITION in header:
        cond = _column(header, rows, CONDITION, numeric=False)
        found = sorted(set(cond))
        if condition is None:
            if len(found) > 1:
                raise InputError(f"condition: the file holds {len(found)} conditions ({', '.join(found)}); choose one")
            condition = found[0] if found else None
        elif condition not in found:
            raise InputError(f"condition: {condition!r} not in the file; found {', '.join(found)}")
        sel = cond == condition
        cells, t, u = cells[sel], t[sel], u[sel]
        pa_col = pa_col[sel] if pa_col is not None else None
    elif condition is not None:
        raise InputError(f"condition: the file has no {CONDITION!r} column")
    keep = np.isfinite(t) & np.isfinite(u)
    dropped = int((~keep).sum())
    if dropped:
        log.warning("dropped %d data row(s) containing NaN", dropped)
    cells, t, u = cells[keep], t[keep], u[keep]
    if pa_col is not None:
        pa_col = pa_col[keep]
    if t.size == 0:
        raise InputError(f"{TIME}: no valid data rows")
    ids = list(dict.fromkeys(cells))
    pa = 0.0 if pa_time_s is None else float(pa_time_s)
    if pa_col is not None:
        per_cell = {}
        for c in ids:
            v = pa_col[cells == c]
            v = v[np.isfinite(v)]
            if v.size == 0:
                raise InputError(f"{PA}: missing for cell {c!r}")
            if np.ptp(v) > 1e-9 * max(1.0, float(np.abs(v).max())):
                raise InputError(f"{PA}: must be constant per cell (cell {c!r} has {v.min():g} to {v.max():g} s)")
            per_cell[c] = float(v[0])
        vals = np.array(list(per_cell.values()))
        if np.ptp(vals) <= 1e-9 * max(1.0, float(np.abs(vals).max())):
            pa = _resolve_pa(vals, pa_time_s)
        else:
            if pa_time_s is not None:
                raise InputError(f"pa-time: cannot override the per-cell {PA} column (cells have different onsets)")
            for c in ids:
                t = np.where(cells == c, t - per_cell[c], t)
            pa = 0.0
            notes.append("cells aligned to their own PA onset (time_s relative to PA)")
            log.info("cells have different PA onsets: aligned each to its own onset")
    for c in ids:
        tc = t[cells == c]
        if np.any(np.diff(tc) <= 0):
            raise InputError(f"{TIME}: must strictly increase within each cell (cell {c!r})")
        if np.any(u[cells == c] < 0):
            raise InputError(f"{ENERGY}: strain energies must be ≥ 0 (cell {c!r})")
    # population mean ± std per frame time
    key = np.round(t, 6)
    times = np.unique(key)
    mean = np.empty(times.size)
    std = np.empty(times.size)
    n = np.empty(times.size)
    for i, tk in enumerate(times):
        v = u[key == tk]
        mean[i] = v.mean()
        n[i] = v.size
        std[i] = v.std(ddof=1) if v.size > 1 else np.nan
    if n.min() < n.max():
        msg = f"cells are not sampled at the same frame times: {int(n.min())} to {int(n.max())} cells per frame"
        notes.append(msg)
        log.warning(msg)
    ncells = len(ids)
    if ncells < 2 or np.all(~np.isfinite(std)):
        log.warning("only one cell: no population std; the fit is unweighted")
        std_out, n_out = None, None
    else:
        # frames with a single cell get no std: use the median std there rather than dropping them
        med = float(np.nanmedian(std))
        std = np.where(np.isfinite(std) & (std > 0), std, med if med > 0 else np.nan)
        std_out, n_out = std, n
        if not np.all(np.isfinite(std_out)):
            std_out, n_out = None, None
    return curve_from_arrays(times, mean, std_pJ=std_out, n=n_out, pa_time_s=pa, min_pre=min_pre, min_post=min_post,
                             source=source, sha256=sha256, n_cells=ncells, condition=condition,
                             dropped_rows=dropped, notes=notes)


def write_curve_csv(path, curve: EnergyCurve) -> Path:
    """Write a curve in the simple layout (atomically)."""
    from ..io.atomic import write_csv

    cols = {TIME: curve.time_s, ENERGY: curve.strain_energy_pJ}
    if curve.std_pJ is not None:
        cols[STD] = curve.std_pJ
    if curve.sem_pJ is not None:
        cols[SEM] = curve.sem_pJ
    if curve.n is not None:
        cols[N] = curve.n
    return write_csv(path, cols)


__all__ = ["EnergyCurve", "read_curve", "curve_from_arrays", "write_curve_csv", "MIN_PRE", "MIN_POST"]
