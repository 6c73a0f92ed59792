"""Moved to :mod:`optocell.presets` (issue 21: the specs read the paper's presets without importing
the fit layer). Kept only for ``benchmarks/`` (owned elsewhere this round); remove with their imports."""

from ..presets import PRESETS, canonical_name, default_motor, get, names, profile  # noqa: F401

__all__ = ["names", "get", "canonical_name", "default_motor", "PRESETS"]
