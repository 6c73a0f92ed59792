"""Figures (``ax=None`` → the axes; never pyplot): :mod:`.common` (figures, :func:`save`,
:func:`png_bytes`, one :data:`DPI`), :mod:`.timecourse`, :mod:`.static`, :mod:`.fit`,
:mod:`.batch`, :mod:`.analysis`, :mod:`.pattern`, :mod:`.maps`, :mod:`.reproduce`.

Names are imported lazily (matplotlib only when a figure is drawn).
"""

from __future__ import annotations

import importlib

_EXPORTS = {"save": "common", "png_bytes": "common", "DPI": "common", "new_figure": "common"}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f".{mod}", __name__), name)
