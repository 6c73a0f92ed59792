"""The cells of a batch: reading a long table or a folder of per-cell files into :class:`CellData`.

Input: one long table (``cell_id, condition, time_s, strain_energy_pJ`` and optionally
``pa_time_s``; ``condition`` optional) or a folder of per-cell files (``time_s,
strain_energy_pJ``; the cell id is the file name without ``.csv`` unless the file has a
``cell_id`` column; the condition is the file's ``condition`` column, else the name of the
sub-folder holding the file, else ``default``). Files are read by
:func:`optocell.fit.table.read_raw_table` (the reader of ``optocell fit``: delimiters,
decimal commas, encodings). A value that is not a number fails only its cell.
"""

from __future__ import annotations

import hashlib
import json
import logging
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from ..errors import InputError

__all__ = ["CELL", "CONDITION", "TIME", "ENERGY", "PA", "DEFAULT_CONDITION", "CellData", "read_cells", "safe_name"]

log = logging.getLogger(__name__)

CELL = "cell_id"
CONDITION = "condition"
TIME = "time_s"
ENERGY = "strain_energy_pJ"
PA = "pa_time_s"
DEFAULT_CONDITION = "default"


@dataclass
class CellData:
    """One cell's frames (plain lists, so that a task carries parameters, not arrays)."""

    cell_id: str
    condition: str
    time_s: list
    strain_energy_pJ: list
    pa_time_s: Optional[float] = None
    source: str = ""
    data_error: Optional[str] = None  #: a value that is not a number, reported as the cell's reason
    key: str = ""  #: file name stem of its JSON

    def to_task(self) -> dict:
        """The plain dict a worker receives (see :func:`optocell.batch.task.cell_task`)."""
        return {"cell_id": self.cell_id, "condition": self.condition, "time_s": list(self.time_s),
                "strain_energy_pJ": list(self.strain_energy_pJ), "pa_time_s": self.pa_time_s, "source": self.source,
                "data_error": self.data_error}

    def sha256(self) -> str:
        payload = json.dumps([self.cell_id, self.condition, [repr(float(x)) for x in self.time_s],
                              [repr(float(x)) for x in self.strain_energy_pJ], self.pa_time_s, self.data_error])
        return hashlib.sha256(payload.encode()).hexdigest()



def _table_cells(path: Path, default_cell: Optional[str], default_condition: str, read_options=None) -> list:
    """The cells of one file, read as ``optocell fit`` reads it (any delimiter, decimal commas,
    units in the column names converted to s and pJ; ``read_options`` a
    :class:`~optocell.fit.columns.ReadOptions`). A value that is not a number or is infinite
    fails only its own cell (its ``data_error``)."""
    import math

    from ..fit.data import read_columns
    from ..fit.table import MISSING

    cols = read_columns(path, read_options, required=("time", "energy"), optional=("cell_id", "condition", "pa_time"),
                        raise_bad=False)
    v, raw = cols.values, cols.table
    if CELL not in v and default_cell is None:
        raise InputError(f"{CELL}: required column missing in {path} (a single table must hold one row per cell "
                         f"and frame; or give a folder of per-cell CSV files)")
    numeric = [n for n in (TIME, ENERGY, PA) if n in v]
    jcol = {n: raw.header.index(cols.used[n]) for n in numeric}
    cells: dict = {}
    onsets: dict = {}
    for i, (r, line) in enumerate(zip(raw.rows, raw.lines)):
        cid = str(v[CELL][i]).strip() if CELL in v else default_cell
        cond = (str(v[CONDITION][i]).strip() if CONDITION in v else default_condition) or default_condition
        if not cid:
            raise InputError(f"{CELL}: empty on line {line} of {path}")
        c = cells.get((cond, cid))
        if c is None:
            c = cells[(cond, cid)] = CellData(cid, cond, [], [], source=str(path))
            onsets[(cond, cid)] = []
        for name in numeric:
            x = float(v[name][i])
            text = r[jcol[name]].strip()
            bad = (math.isnan(x) and text.lower() not in MISSING) or math.isinf(x)
            if bad and c.data_error is None:
                what = "is infinite" if math.isinf(x) else "is not a number"
                c.data_error = f"{name}: line {line} of {path.name} {what}: {text!r}"
            (c.time_s if name == TIME else c.strain_energy_pJ if name == ENERGY else onsets[(cond, cid)]).append(x)
    return [_finish(c, onsets[k]) for k, c in cells.items()]


def _finish(c: CellData, onsets: list) -> CellData:
    """The cell's constant PA onset, and its frames sorted by time (stable, NaN times last)."""
    pa = [p for p in onsets if p == p]
    if pa:
        if max(pa) - min(pa) > 1e-9 * max(1.0, max(abs(x) for x in pa)):
            c.data_error = c.data_error or f"{PA}: must be constant per cell (found {min(pa):g} to {max(pa):g} s)"
        c.pa_time_s = float(pa[0])
    order = sorted(range(len(c.time_s)), key=lambda k: (c.time_s[k] != c.time_s[k], c.time_s[k]))
    c.time_s = [c.time_s[k] for k in order]
    c.strain_energy_pJ = [c.strain_energy_pJ[k] for k in order]
    return c


def read_cells(source, condition: Optional[str] = None, read_options=None) -> list:
    """All cells of a long CSV table or a folder of per-cell CSV files (see module docstring);
    ``read_options``: column names, units, frame interval (:class:`~optocell.fit.columns.ReadOptions`).

    ``condition``: keep only this condition. Cell ids must be unique within a condition; the
    same id in two conditions gives two cells whose JSON files are ``<condition>__<cell_id>``.
    """
    p = Path(source)
    if not p.exists():
        raise InputError(f"CELLS: file or folder not found: {p}")
    if p.is_dir():
        from ..inputfiles import check_readable
        from ..io.outdir import is_output_folder

        check_readable(p, "CELLS", folder=True)  # an unreadable folder is not "no *.csv files"

        # never read optocell's own output (an --out folder inside the input folder) as cells
        files = [f for f in sorted(p.glob("*.csv")) + sorted(f for f in p.glob("*/*.csv")
                                                            if not f.parent.name.startswith("."))
                 if not is_output_folder(f.parent)]
        if not files:
            raise InputError(f"CELLS: no *.csv files in the folder {p}")
        cells = []
        for f in files:
            default_cond = f.parent.name if f.parent != p else DEFAULT_CONDITION
            cells += _table_cells(f, f.stem, default_cond, read_options)
    else:
        cells = _table_cells(p, None, DEFAULT_CONDITION, read_options)
    seen = {}
    for c in cells:
        k = (c.condition, c.cell_id)
        if k in seen:
            raise InputError(f"{CELL}: cell {c.cell_id!r} of condition {c.condition!r} appears in two files "
                             f"({seen[k]} and {c.source})")
        seen[k] = c.source
    if condition is not None:
        found = sorted({c.condition for c in cells})
        if condition not in found:
            raise InputError(f"condition: {condition!r} not in the data; found {', '.join(found)}")
        cells = [c for c in cells if c.condition == condition]
    ids: dict = {}
    for c in cells:
        ids.setdefault(c.cell_id, set()).add(c.condition)
    used = set()
    for c in cells:
        base = c.cell_id if len(ids[c.cell_id]) == 1 else f"{c.condition}__{c.cell_id}"
        key = safe_name(base)
        k = 0
        while key in used:  # ids equal after sanitising: a numbered variant (its own hash) is unique
            k += 1
            key = safe_name(f"{base}#{k}")
        used.add(key)
        c.key = key
    log.info("read %d cell(s) in %d condition(s) from %s", len(cells), len({c.condition for c in cells}), p)
    return cells


def safe_name(name: str) -> str:
    """A file-name stem for ``name`` (unsafe characters replaced, plus a short hash if changed)."""
    s = re.sub(r"[^A-Za-z0-9._-]", "_", name).strip(".") or "cell"
    if s != name or len(s) > 120:  # the hash of the whole name survives the truncation
        h = hashlib.sha1(name.encode()).hexdigest()[:6]
        s = f"{s}_{h}" if len(s) <= 113 else f"{s[:113]}_{h}"
    return s
