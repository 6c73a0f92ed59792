"""Which column is what, and in which unit: column names as labs write them,
converted to optocell's units (s, pJ) at the edge, every conversion recorded.

A column name is split into a *base* and a *unit*: ``time_min`` → (time, min),
``Time (min)`` / ``time [min]`` / ``Time/min`` → (time, min), ``strain_energy_fJ`` →
(strain_energy, fJ), ``frame`` → (frame, frame). Case and µ/u do not matter.

========== ================================================== ==========================
role        accepted bases                                      units → canonical column
========== ================================================== ==========================
time        time, t, frame(s), frame_number, slice              s, ms, min, h, frame → time_s
energy      strain_energy, energy, u_s, us, mean_strain_energy  J, mJ, µJ, nJ, pJ, fJ, aJ → strain_energy_pJ
std         std, sd, stdev, strain_energy_std, energy_std, …    as energy → std_pJ
sem         sem, se, strain_energy_sem, energy_sem, …           as energy → sem_pJ
n           n, n_cells, count                                   –
cell_id     cell_id, cell, cell_name                            –
condition   condition, group, treatment                         –
pa_time     pa_time, pa_onset, t_pa                             as time → pa_time_s
========== ================================================== ==========================

A frame column needs the frame interval (``frame_interval_s``, the CLI's
``--frame-interval SECONDS``): t = frame × interval. ``time_col``/``energy_col`` choose a
column by its name as written; ``time_unit``/``energy_unit`` give the unit of a column whose
name carries none (one that contradicts the unit in the name is refused: `--time-unit s` on a
``time_min`` column). std/sem columns without a unit take the
energy column's unit.

All problems with the columns (missing, ambiguous, unit-less, unknown unit) are collected and
reported in **one** line naming the file, each with what was found.
"""

from __future__ import annotations

import logging
import math
import re
from dataclasses import dataclass
from fractions import Fraction
from typing import Optional, Sequence

import numpy as np

from ..errors import InputError
from .table import RawTable, parse_number

__all__ = ["ReadOptions", "Columns", "resolve_columns", "split_name", "role_of", "TIME_UNITS", "ENERGY_UNITS"]

log = logging.getLogger(__name__)

#: time units → seconds (exact ratios, so that conversions round once)
TIME_UNITS = {"s": Fraction(1), "sec": Fraction(1), "secs": Fraction(1), "second": Fraction(1), "seconds": Fraction(1),
              "ms": Fraction(1, 1000), "min": Fraction(60), "mins": Fraction(60), "minute": Fraction(60),
              "minutes": Fraction(60), "h": Fraction(3600), "hr": Fraction(3600), "hrs": Fraction(3600),
              "hour": Fraction(3600), "hours": Fraction(3600)}
FRAME_UNITS = ("frame", "frames", "fr")
#: energy units → pJ
ENERGY_UNITS = {"j": Fraction(10**12), "mj": Fraction(10**9), "uj": Fraction(10**6), "nj": Fraction(10**3),
                "pj": Fraction(1), "fj": Fraction(1, 10**3), "aj": Fraction(1, 10**6)}
_ENERGY_UNIT_NAMES = {"j": "J", "mj": "mJ", "uj": "µJ", "nj": "nJ", "pj": "pJ", "fj": "fJ", "aj": "aJ"}

ROLE_BASES = {
    "time": ("time", "t", "times", "elapsed_time", "time_point", "timepoint", "frame", "frames", "frame_number",
             "frame_no", "frame_index", "frame_nr", "slice"),
    "energy": ("strain_energy", "energy", "u_s", "us", "mean_strain_energy", "strain_energy_mean", "mean_energy",
               "energy_mean", "strain_energy_avg"),
    "std": ("std", "sd", "stdev", "std_dev", "strain_energy_std", "energy_std", "std_strain_energy", "std_energy",
            "sd_strain_energy", "sd_energy", "strain_energy_sd", "energy_sd"),
    "sem": ("sem", "se", "sterr", "strain_energy_sem", "energy_sem", "sem_strain_energy", "sem_energy",
            "se_energy", "strain_energy_se", "energy_se"),
    "n": ("n", "n_cells", "count", "cells"),
    "cell_id": ("cell_id", "cell", "cellid", "cell_name"),
    "condition": ("condition", "group", "treatment"),
    "pa_time": ("pa_time", "pa_onset", "t_pa", "pa_time_point"),
}
_ALL_BASES = {b for bases in ROLE_BASES.values() for b in bases}
_FRAME_BASES = ("frame", "frames", "frame_number", "frame_no", "frame_index", "frame_nr", "slice")
CANONICAL = {"time": "time_s", "energy": "strain_energy_pJ", "std": "std_pJ", "sem": "sem_pJ", "n": "n",
             "cell_id": "cell_id", "condition": "condition", "pa_time": "pa_time_s"}
KIND = {"time": "time", "pa_time": "time", "energy": "energy", "std": "energy", "sem": "energy", "n": None,
        "cell_id": "text", "condition": "text"}
_EXPECTED = {"time": "time_s, time_min, time_h, frame (with `frame_interval`) or e.g. 'Time (min)'",
             "energy": "strain_energy_pJ, strain_energy_fJ, strain_energy_J or e.g. 'Energy (J)'",
             "cell_id": "cell_id", "condition": "condition"}


@dataclass(frozen=True)
class ReadOptions:
    """How to read a data file (the CLI's --time-col, --energy-col, --time-unit, --energy-unit,
    --frame-interval, --columns)."""

    time_col: Optional[str] = None
    energy_col: Optional[str] = None
    time_unit: Optional[str] = None
    energy_unit: Optional[str] = None
    frame_interval_s: Optional[float] = None
    columns: Optional[tuple] = None

    def __post_init__(self):
        if self.frame_interval_s is not None:
            try:
                v = float(self.frame_interval_s)
            except (TypeError, ValueError):
                v = float("nan")
            if not (v > 0 and math.isfinite(v)):
                raise InputError(f"frame_interval: must be a finite number of seconds > 0, got {self.frame_interval_s!r}")
            object.__setattr__(self, "frame_interval_s", v)
        if self.time_unit is not None and _time_unit(self.time_unit) is None:
            raise InputError(f"time_unit: unknown time unit {self.time_unit!r}; choose s, ms, min, h or frame")
        if self.energy_unit is not None and _unit_key(self.energy_unit) not in ENERGY_UNITS:
            raise InputError(f"energy_unit: unknown energy unit {self.energy_unit!r}; choose J, mJ, uJ, nJ, pJ, fJ or aJ")
        if isinstance(self.columns, str):
            object.__setattr__(self, "columns", tuple(c.strip() for c in self.columns.split(",")))

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


# --------------------------------------------------------------------------- names
def _unit_key(u: str) -> str:
    return u.strip().replace("µ", "u").replace("μ", "u").lower()


def _time_unit(u: str):
    k = _unit_key(u)
    if k in FRAME_UNITS:
        return "frame"
    return TIME_UNITS.get(k)


def _is_unit(u: str) -> bool:
    k = _unit_key(u)
    return k in TIME_UNITS or k in FRAME_UNITS or k in ENERGY_UNITS


def split_name(name: str) -> tuple[str, Optional[str]]:
    """``(base, unit)`` of a column name (see module docstring); unit None when it has none."""
    s = name.strip()
    m = re.match(r"^(.*?)\s*[\(\[]\s*([^\)\]]*?)\s*[\)\]]\s*$", s)
    base, unit = (m.group(1), m.group(2)) if m else (s, None)
    if unit is None:
        m = re.match(r"^(.*?)\s*/\s*([^\s/]+)$", s)
        if m and _is_unit(m.group(2)):
            base, unit = m.group(1), m.group(2)
    b = re.sub(r"[^a-z0-9µμ]+", "_", base.strip().lower()).strip("_")
    if unit is None and b not in _ALL_BASES:
        head, sep, tail = b.rpartition("_")
        if sep and head and _is_unit(tail):
            raw = base.strip()
            b, unit = head, (raw[-len(tail):] if raw.lower().endswith(tail) else tail)
    if unit is None and b in _FRAME_BASES:
        unit = "frame"
    return b, (None if unit is None or not unit.strip() else unit.strip())


def role_of(name: str) -> Optional[str]:
    base, _ = split_name(name)
    base = base.replace("µ", "u").replace("μ", "u")
    for role, bases in ROLE_BASES.items():
        if base in bases:
            return role
    return None


# --------------------------------------------------------------------------- resolution
@dataclass(frozen=True)
class Columns:
    """The resolved columns of a table, in optocell's units (keys: canonical names)."""

    table: RawTable
    values: dict  #: canonical name → float array (NaN = missing) or object array of str
    used: dict  #: canonical name → the column name in the file
    conversions: tuple  #: dicts {"column", "to", "unit", "factor"}
    bad: dict  #: canonical name → (row index, text) of the first value that is not a number
    notes: tuple

    @property
    def lines(self) -> np.ndarray:
        return np.asarray(self.table.lines)

    def has(self, canonical: str) -> bool:
        return canonical in self.values

    def info(self) -> dict:
        d = self.table.info()
        d.update({"columns_used": dict(self.used), "conversions": [dict(c) for c in self.conversions],
                  "notes": list(self.table.notes) + list(self.notes)})
        return d

    def first_bad(self, canonical: str) -> Optional[str]:
        """The one-line reason for the first non-number in a column, or None."""
        if canonical not in self.bad:
            return None
        i, text = self.bad[canonical]
        return (f"{canonical}: line {self.table.lines[i]} of {self.table.name} (column {self.used[canonical]!r}) "
                f"is not a number: {text!r}")


def resolve_columns(table: RawTable, opts: Optional[ReadOptions] = None, required: Sequence[str] = ("time", "energy"),
                    optional: Sequence[str] = ("std", "sem", "n", "cell_id", "condition", "pa_time")) -> Columns:
    """Find and convert the columns of ``table`` (see module docstring). Raises one
    :class:`InputError` listing every problem."""
    opts = opts or ReadOptions()
    header = list(table.header)
    problems: list[str] = _renamed_units(table)
    chosen: dict = {}
    for role in list(required) + [r for r in optional if r not in required]:
        col = _choose(role, header, opts, problems, required=role in required)
        if col is not None:
            chosen[role] = col
    units: dict = {}
    for role, col in chosen.items():
        u = _unit_for(role, col, opts, chosen, problems)
        if u is not None:
            units[role] = u
    if problems:
        found = ", ".join(repr(h) for h in header if h)
        what = "missing column(s) or ambiguous ones" if any(not _is_unit_conflict(p) for p in problems) \
            else "column units contradicted"
        raise InputError(f"{table.source}: {what}: {'; '.join(problems)}; columns found: {found}")
    values, used, conv, bad, notes = {}, {}, [], {}, []
    for role, col in chosen.items():
        canon = CANONICAL[role]
        j = header.index(col)
        used[canon] = col
        raw = [r[j] for r in table.rows]
        if KIND[role] == "text":
            values[canon] = np.array(raw, dtype=object)
            continue
        factor, label = units.get(role, (Fraction(1), None))
        arr, first_bad = _numbers(raw, table.decimal_comma, factor)
        if first_bad is not None:
            bad[canon] = first_bad
        if factor != 1:
            conv.append({"column": col, "to": canon, "unit": label, "factor": float(factor)})
        values[canon] = arr
    for c in conv:
        log.info("%s: column %r (%s) converted to %s (× %g)", table.name, c["column"], c["unit"], c["to"], c["factor"])
    return Columns(table=table, values=values, used=used, conversions=tuple(conv), bad=bad, notes=tuple(notes))


def _choose(role: str, header: list, opts: ReadOptions, problems: list, required: bool) -> Optional[str]:
    explicit = {"time": opts.time_col, "energy": opts.energy_col}.get(role)
    if explicit is not None:
        hits = [h for h in header if h == explicit.strip()] or [h for h in header if h.lower() == explicit.strip().lower()]
        if not hits:
            problems.append(f"{role}: `{role}_col` {explicit!r} is not a column")
            return None
        return hits[0]
    cands = [h for h in header if h and role_of(h) == role]
    if role == "time" and len(cands) > 1:  # a real time column wins over a frame counter
        real = [h for h in cands if split_name(h)[1] is None or _time_unit(split_name(h)[1]) != "frame"]
        if len(real) == 1:
            cands = real
    if len(cands) == 1:
        return cands[0]
    if len(cands) > 1:
        if role in ("time", "energy"):
            problems.append(f"{role}: ambiguous, {len(cands)} candidates ({', '.join(map(repr, cands))}); "
                            f"choose one with `{role}_col`")
        else:
            problems.append(f"{CANONICAL[role]}: ambiguous, {len(cands)} candidates ({', '.join(map(repr, cands))}); "
                            "rename or remove all but one")
        return None
    if required:
        hint = f" (choose one with `{role}_col`)" if role in ("time", "energy") else ""
        problems.append(f"{role}: no column found (expected {_EXPECTED.get(role, CANONICAL[role])}){hint}")
    return None


def _unit_for(role: str, col: str, opts: ReadOptions, chosen: dict, problems: list):
    """``(factor to the canonical unit, unit label)`` or None (problem recorded) for a numeric role."""
    kind = KIND[role]
    if kind not in ("time", "energy"):
        return None
    _, unit = split_name(col)
    given = {"time": opts.time_unit, "energy": opts.energy_unit}.get(role)
    if given is not None and unit is not None and _same_unit(kind, unit, given) is False:
        problems.append(f"{role}: `{role}_unit` {given!r} contradicts the unit in the column name {col!r} ({unit}); "
                        f"drop `{role}_unit` (the name's unit is used) or rename the column")
        return None
    if given is not None:
        unit = given
    elif unit is None and role in ("std", "sem") and "energy" in chosen:
        unit = opts.energy_unit or split_name(chosen["energy"])[1]
    if unit is None:
        what = "s, min, h or frame" if kind == "time" else "J, nJ, pJ or fJ"
        flag = f"`{role}_unit`" if role in ("time", "energy") else "a unit in its name"
        problems.append(f"{role}: column {col!r} carries no unit (e.g. {CANONICAL[role]}); give {flag} ({what})")
        return None
    if kind == "time":
        f = _time_unit(unit)
        if f is None:
            problems.append(f"{role}: column {col!r} has unit {unit!r}, not a time unit (s, ms, min, h, frame)")
            return None
        if f == "frame":
            if opts.frame_interval_s is None:
                problems.append(f"{role}: column {col!r} counts frames; give `frame_interval` SECONDS")
                return None
            return Fraction(repr(opts.frame_interval_s)), f"frame (interval {opts.frame_interval_s:g} s)"
        return f, unit
    k = _unit_key(unit)
    if k not in ENERGY_UNITS:
        problems.append(f"{role}: column {col!r} has unit {unit!r}, not an energy unit (J, mJ, µJ, nJ, pJ, fJ, aJ)")
        return None
    return ENERGY_UNITS[k], _ENERGY_UNIT_NAMES[k]


def _is_unit_conflict(problem: str) -> bool:
    return " contradicts the " in problem


def _renamed_units(table: RawTable) -> list:
    """Problems of ``columns`` replacing a header: a name whose unit contradicts the unit of the
    file's name it replaces (``time_s`` for ``time_min``): the file says what its numbers are."""
    out = []
    for a, b in zip(getattr(table, "replaced_header", ()) or (), table.header):
        ra, (_, ua), (_, ub) = role_of(a), split_name(a), split_name(b)
        kind = KIND.get(ra) if ra is not None and ra == role_of(b) else None
        if kind in ("time", "energy") and ua and ub and _same_unit(kind, ua, ub) is False:
            out.append(f"`columns`: {b!r} contradicts the file's header {a!r} (unit {ua}, not {ub}); drop "
                       "`columns` or give the names with the file's units")
    return out


def _same_unit(kind: str, a: str, b: str):
    """Whether units ``a`` and ``b`` (of a time or energy column) are the same (None: one is
    unknown, reported elsewhere)."""
    if kind == "time":
        fa, fb = _time_unit(a), _time_unit(b)
    else:
        fa, fb = ENERGY_UNITS.get(_unit_key(a)), ENERGY_UNITS.get(_unit_key(b))
    return None if fa is None or fb is None else fa == fb


def _numbers(raw: Sequence[str], decimal_comma: bool, factor: Fraction = Fraction(1)) -> tuple[np.ndarray, Optional[tuple]]:
    """Floats of the cells (NaN = missing) times ``factor``, and the first non-number.

    With a unit factor the decimal text is scaled exactly (rational arithmetic) and rounded
    once, so the same number written in J, fJ or pJ (or min and s) gives the same float."""
    out = np.empty(len(raw))
    first_bad = None
    for i, text in enumerate(raw):
        v = parse_number(text, decimal_comma)
        if v is None:
            out[i] = np.nan
            if first_bad is None:
                first_bad = (i, text)
        elif factor == 1 or not math.isfinite(v):
            out[i] = v * float(factor) if math.isfinite(v) else v
        else:
            s = text.strip().replace(",", ".") if decimal_comma else text.strip()
            try:
                out[i] = float(Fraction(s) * factor)
            except (ValueError, ZeroDivisionError):
                out[i] = v * float(factor)
    return out, first_bad
