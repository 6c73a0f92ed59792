"""The one exception type for user mistakes.

Everything the user can get wrong (a parameter out of range, a bad file, an unknown pattern)
raises :class:`InputError` with a one-line message that names the offending field and the
allowed range. The CLI catches it, prints the line and exits with status 1. Every other
exception is a bug and keeps its traceback.

Messages name spec fields, never command-line flags: ``"frame_interval: must be ..."``, and a
field named inside the text (advice) is written in backticks: ``"...; use a larger `mesh_size`,
or pass `force`"``. The command line shows each as its flag (``--frame-interval: ...``,
``--mesh-size``, ``--force``: :func:`optocell.specs.cli_message`); a library user reads the
field names of the specs and of the keyword arguments.
"""

from __future__ import annotations

import math

__all__ = ["InputError", "require", "require_positive", "require_finite", "require_range", "describe_range",
           "canonical_choice", "InputErrors"]


class InputError(ValueError):
    """A user-supplied value, file or option is invalid (one-line, names the field).

    Examples
    --------
    >>> from optocell import Cell, InputError
    >>> try:
    ...     Cell(E_c=-1.0)
    ... except InputError as exc:
    ...     print(exc, "|", exc.field)
    E_c: must be a finite number > 0 kPa, got -1.0 | E_c
    """

    @property
    def field(self) -> str:
        """The field the (first) line names: its text before ``": "``, or ``""``."""
        head, sep, _ = str(self).partition(": ")
        return head if sep and "\n" not in head else ""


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


def require_range(value, field: str, lo: float = -math.inf, hi: float = math.inf, *, lo_open: bool = False,
                  hi_open: bool = False, unit: str = "", what: str = "") -> float:
    """Check that ``value`` is a finite number in the interval from ``lo`` to ``hi`` and return it.

    ``lo_open``/``hi_open`` exclude the bounds. The message names ``field`` and the interval,
    e.g. ``"area: must be a finite number > 0 µm², got -5"`` or ``"nu_c: Poisson ratio must
    lie in (-1, 0.5], got 0.7"`` (``what`` names the quantity).

    >>> require_range(0.3, "nu_c", -1, 0.5, lo_open=True)
    0.3
    >>> require_range(-5, "area", 0, lo_open=True, unit="µm²")
    Traceback (most recent call last):
    ...
    optocell.errors.InputError: area: must be a finite number > 0 µm², got -5
    """
    u = f" {unit}" if unit else ""
    w = f"{what} " if what else ""
    if isinstance(value, bool):
        raise InputError(f"{field}: expected a number{u}, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{field}: expected a number{u}, got {value!r}") from None
    ok = math.isfinite(v) and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
    if not ok:
        raise InputError(f"{field}: {w}{describe_range(lo, hi, lo_open, hi_open, unit)}, got {value!r}")
    return v


def describe_range(lo: float, hi: float, lo_open: bool = False, hi_open: bool = False, unit: str = "") -> str:
    """``"must be a finite number > 0 µm"``, ``"must lie in (-1, 0.5]"``, ``"must be finite"``."""
    u = f" {unit}" if unit else ""
    if math.isinf(lo) and math.isinf(hi):
        return "must be finite" if not unit else f"must be a finite number{u}"
    if math.isinf(hi):
        return f"must be a finite number {'>' if lo_open else '≥'} {lo:g}{u}"
    if math.isinf(lo):
        return f"must be a finite number {'<' if hi_open else '≤'} {hi:g}{u}"
    return f"must lie in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}{u}"


def canonical_choice(value, field: str, names, aliases=None) -> str:
    """The canonical spelling of a name: ``value`` lower-cased, ``_`` and spaces as ``-``, through
    ``aliases`` (``{alias: name}``), and checked to be one of ``names``.

    >>> canonical_choice(" Backward_Euler ", "integrator", ("backward-euler", "exact"))
    'backward-euler'
    >>> canonical_choice("rk4", "integrator", ("backward-euler", "exact"))
    Traceback (most recent call last):
    ...
    optocell.errors.InputError: integrator: must be one of backward-euler, exact, got 'rk4'
    """
    n = str(value).strip().lower().replace("_", "-").replace(" ", "-")
    n = (aliases or {}).get(n, n)
    names = tuple(names)
    if n not in names:
        raise InputError(f"{field}: must be one of {', '.join(map(str, names))}, got {value!r}")
    return n


class InputErrors(InputError):
    """Several :class:`InputError` at once (e.g. every problem of a configuration file).

    ``str()`` joins the one-line messages with newlines; ``.errors`` holds them.
    """

    def __init__(self, errors):
        self.errors = [str(e) for e in errors]
        super().__init__("\n".join(self.errors))
