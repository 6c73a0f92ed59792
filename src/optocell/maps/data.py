"""The maps data class, :class:`TractionMaps` (defined in the core module
:mod:`optocell.tractionmaps` so that :mod:`optocell.io.maps` can return it without importing
this package; see there for the fields and the axis convention)."""

from __future__ import annotations

from ..tractionmaps import TractionMaps

__all__ = ["TractionMaps"]
