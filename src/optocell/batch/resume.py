"""Resuming a batch: which cells of a folder are done, and the record stored per cell.

A cell whose JSON exists with the same options hash (every resolved fit option and the
optocell version, :meth:`optocell.specs.fitting.FitOptions.cell_sha256`) and the same data
hash is not fitted again; a cell whose options or data changed is refitted (logged), never
silently reused. Failed cells are kept as failed unless ``retry_failed``. Each JSON carries
``n_fits``, the number of times this cell was fitted into this folder.
"""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path
from typing import Optional

__all__ = ["load_json", "plan_batch", "cell_record"]

log = logging.getLogger(__name__)


def load_json(path: Path) -> Optional[dict]:
    """The JSON object in ``path``, or None if it is missing or unreadable."""
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def plan_batch(cells: list, options: dict, out: Path, retry_failed: bool = False) -> tuple[list, dict]:
    """Split the cells into (to fit, ``{key: reused result}``) by their stored JSON files."""
    todo, reused = [], {}
    stale = 0
    cdir = Path(out) / "cells"
    for c in cells:
        o = options[c.condition]
        prev = load_json(cdir / f"{c.key}.json") if cdir.is_dir() else None
        if prev is not None:
            same = (prev.get("options_sha256") == o.cell_sha256(c) and prev.get("data_sha256") == c.sha256())
            if same and (prev.get("status") == "ok" or not retry_failed):
                reused[c.key] = prev
                continue
            if not same:
                stale += 1
        todo.append(c)
    if stale:
        log.warning("%d stored cell result(s) in %s were made with other options or data: refitting them", stale, cdir)
    return todo, reused




def cell_record(result: dict, cell, options, previous: Optional[dict]) -> dict:
    """The JSON stored for a cell: its result plus options, hashes, source and fit count."""
    from .. import __version__

    rec = dict(result)
    rec.update({"options": options.to_dict(), "options_sha256": options.cell_sha256(cell), "data_sha256": cell.sha256(),
                "source": cell.source, "n_fits": int((previous or {}).get("n_fits", 0)) + 1,
                "fitted_at_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "optocell": __version__})
    return rec
