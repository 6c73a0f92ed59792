"""Result tables as text: strict JSON and CSV number formatting.

Every JSON optocell writes (files and ``--json`` on stdout) goes through :func:`dumps_json`,
which writes strict JSON (``allow_nan=False``): a NaN or infinity anywhere in the document
raises :class:`NonFiniteResult` naming its key, instead of writing ``NaN``. CSV files
(:func:`write_csv`) hold one column per named (unit-carrying) sequence, floats as ``repr``
(shortest round-trip digits). Both are written atomically (:mod:`optocell.io.atomic`).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Optional

from ..errors import InputError
from .atomic import write_text

__all__ = ["NonFiniteResult", "plain", "dumps_json", "write_json", "write_csv"]


class NonFiniteResult(InputError):
    """A result that is not a finite number (NaN or ±inf): refused, never written."""


def plain(obj, where: str = "$"):
    """``obj`` with numpy scalars/arrays and paths turned into JSON types; raises
    :class:`NonFiniteResult` naming the key (``where``) of the first NaN or infinity."""
    if isinstance(obj, dict):
        return {str(k): plain(v, f"{where}.{k}") for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v, f"{where}[{i}]") for i, v in enumerate(obj)]
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, int):
        return obj
    if isinstance(obj, float):
        if not math.isfinite(obj):
            key = where[2:] if where.startswith("$.") else where
            raise NonFiniteResult(f"{key}: the result is not a finite number ({obj!r}); the inputs are outside "
                                  "the range the model can compute (check the values and units)")
        return obj
    if isinstance(obj, os.PathLike):
        return str(obj)
    return plain(_json_default(obj), where)


def dumps_json(obj, indent: Optional[int] = 2) -> str:
    """Strict JSON text of ``obj`` (no NaN/Infinity; see :func:`plain`)."""
    return json.dumps(plain(obj), indent=indent, allow_nan=False)


def write_json(path: str | os.PathLike, obj) -> Path:
    """Atomically write ``obj`` as indented strict JSON (refuses NaN/inf, naming the key)."""
    return write_text(path, dumps_json(obj) + "\n")


def _json_default(o):
    import numpy as np

    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def write_csv(path: str | os.PathLike, columns: dict) -> Path:
    """Atomically write a CSV from ``{column_name: 1-D sequence}`` (names carry units)."""
    import numpy as np

    names = list(columns)
    cols = [np.asarray(columns[n]) for n in names]
    n = len(cols[0]) if cols else 0
    for name, c in zip(names, cols):
        if len(c) != n:
            raise ValueError(f"column {name!r} has {len(c)} rows, expected {n}")
    lines = [",".join(names)]
    for i in range(n):
        lines.append(",".join(_fmt(c[i]) for c in cols))
    return write_text(path, "\n".join(lines) + "\n")


def _fmt(v) -> str:
    import numpy as np

    if isinstance(v, (float, np.floating)):
        return repr(float(v)) if np.isfinite(v) else ("nan" if v != v else ("inf" if v > 0 else "-inf"))
    s = str(v)
    if any(ch in s for ch in ',"\n'):
        s = '"' + s.replace('"', '""') + '"'
    return s

