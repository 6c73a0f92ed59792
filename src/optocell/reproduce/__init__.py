"""``optocell reproduce``: every computable number of the supplement beside optocell's (issue 23).

One module per section group; each returns a :class:`~.base.SectionResult` of
:class:`~.rows.Row` objects (status rules in :mod:`.rows`) and its figures. :func:`run`
(:mod:`.sections`) runs the chosen sections in the supplement's order; :mod:`.report` writes ``report.md``,
``report.json`` and the figures, and renders ``docs/reproduce.md``.

Workflow layer: imports the core, ``fit``, ``analysis``, ``io`` and ``plot``; only ``cli``
imports it.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "SECTIONS": "sections", "run": "sections", "section_keys": "sections", "failed_rows": "sections",
    "Row": "rows", "Expect": "rows", "judge": "rows", "STATUSES": "rows", "status_counts": "rows",
    "SectionResult": "base", "Figure": "base",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f".{mod}", __name__), name)
