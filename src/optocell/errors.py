"""The one exception type for user mistakes.

Everything the user can get wrong (a parameter out of range, a bad file, an unknown pattern)
raises :class:`InputError` with a one-line message that names the offending field and the
allowed range. The CLI catches it, prints the line and exits with status 1. Every other
exception is a bug and keeps its traceback.
"""

from __future__ import annotations


class InputError(ValueError):
    """A user-supplied value, file or option is invalid (one-line, names the field)."""


def require(cond: bool, field: str, message: str) -> None:
    """Raise :class:`InputError` ``"<field>: <message>"`` unless ``cond`` holds."""
    if not cond:
        raise InputError(f"{field}: {message}")


def require_positive(value: float, field: str, unit: str = "") -> float:
    """Check that ``value`` is a finite number > 0 and return it as float."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{field}: expected a number > 0{(' ' + unit) if unit else ''}, got {value!r}") from None
    if not (v > 0 and v < float("inf")):
        raise InputError(f"{field}: must be a finite number > 0{(' ' + unit) if unit else ''}, got {value!r}")
    return v


def require_finite(value: float, field: str) -> float:
    """Check that ``value`` is a finite number and return it as float."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{field}: expected a number, got {value!r}") from None
    if v != v or v in (float("inf"), float("-inf")):
        raise InputError(f"{field}: must be finite, got {value!r}")
    return v
