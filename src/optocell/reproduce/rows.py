"""One row of the reproduction report and the rules that give it its status.

A row puts a value the supplement prints (``paper``, as printed: the text fixes its precision)
beside optocell's value of the same quantity. Its status is decided here, by one rule for every
row, in this order:

``match``
    |optocell / paper - 1| ≤ ``rel_tol`` (the row's stated tolerance; default 1e-9: the number is
    recomputed exactly, e.g. τ = η_c/E_c = 10 s).
``rounding``
    |optocell - paper| ≤ half a unit in the last printed digit of the paper's value (``3e8``:
    0.5e8; ``0.24``: 0.005), plus ``extra_abs`` where the row states why (none do by default).
``deviation``
    neither, but the row is a *documented* deviation (``deviation=`` a reason, and
    ``expected=`` optocell's documented value as text): the deviation holds only while optocell's
    value stays within half a unit of the last digit of that documented value. A change of
    optocell's value is therefore caught even on a deviating row.
``computed``
    the paper prints no number. The row may carry a ``reference`` (a value optocell must
    reproduce by another route, e.g. the closed form for an FE value) with its ``ref_tol``, or
    a bound (``upper``/``lower``, e.g. an error norm, or a p-value the sample is built to give);
    outside it the row is ``failed``. Without either, the row is only reported.
``failed``
    everything else: a value outside its documented tolerance (a non-finite value, too).

``optocell reproduce`` exits with 1 when any row is ``failed``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from decimal import Decimal
from typing import Optional

__all__ = ["Row", "Expect", "judge", "half_unit", "STATUSES", "status_counts"]

#: every status a row can have, in report order
STATUSES = ("match", "rounding", "deviation", "computed", "failed")


def half_unit(printed: str) -> float:
    """Half a unit in the last printed digit of ``printed`` (``"0.24"`` → 0.005, ``"3e8"`` → 5e7).

    >>> half_unit("0.24"), half_unit("3e8"), half_unit("10"), half_unit("1.21")
    (0.005, 50000000.0, 0.5, 0.005)
    """
    exp = Decimal(printed.strip()).as_tuple().exponent
    return 0.5 * 10.0 ** int(exp)


@dataclass(frozen=True)
class Expect:
    """How a row is judged (see the module docstring)."""

    rel_tol: float = 1e-9  #: ``match`` tolerance against the paper (or the reference)
    extra_abs: float = 0.0  #: added to the rounding half-unit, with the reason in the row's note
    deviation: Optional[str] = None  #: the documented reason, when the paper's value is not reproduced
    expected: Optional[str] = None  #: optocell's documented value on a deviation row (as text)
    reference: Optional[float] = None  #: a value to reproduce when the paper prints none
    reference_name: str = ""  #: what ``reference`` is
    ref_tol: float = 1e-9  #: relative tolerance against ``reference``
    upper: Optional[float] = None  #: a computed value must be ≤ this (e.g. an error norm)
    lower: Optional[float] = None  #: a computed value must be ≥ this
    bound_name: str = ""  #: what the bound means


@dataclass(frozen=True)
class Row:
    """One quantity: the paper's printed value beside optocell's (units in ``quantity``)."""

    section: str
    quantity: str
    paper: Optional[float]
    optocell: float
    rel_diff: Optional[float]
    status: str
    note: str
    paper_text: Optional[str] = None  #: the paper's value as printed (its precision)
    tolerance: str = ""  #: the rule that decided the status, with its numbers
    compared_to: str = ""  #: "paper", or the reference's name for a computed row
    figure: Optional[str] = None
    mesh: str = ""  #: the mesh a value was computed on (FE rows)

    def to_dict(self) -> dict:
        """The row for JSON (a non-finite optocell value, always ``failed``, becomes None)."""
        d = asdict(self)
        d.pop("_expect")
        if not math.isfinite(self.optocell):
            d["optocell"] = None
        return d

    def broken(self, value: float) -> "Row":
        """This row judged again with optocell's value replaced (for the failure test)."""
        return judge(self.section, self.quantity, self.paper_text, value, self._expect, self.note,
                     figure=self.figure, mesh=self.mesh)

    _expect: Expect = field(default_factory=Expect, repr=False, compare=False)


def _rel(a: float, b: float) -> Optional[float]:
    return (a - b) / b if b != 0 else None


def _computed(value: float, e: Expect) -> tuple:
    if e.upper is not None or e.lower is not None:
        lo = -math.inf if e.lower is None else e.lower
        hi = math.inf if e.upper is None else e.upper
        ok = lo <= value <= hi
        rule = " and ".join(t for t in ((f"≥ {e.lower:g}" if e.lower is not None else ""),
                                        (f"≤ {e.upper:g}" if e.upper is not None else "")) if t)
        return None, "computed" if ok else "failed", f"must be {rule} ({e.bound_name})", e.bound_name
    if e.reference is None:
        return None, "computed", "no value printed; nothing to compare", ""
    rd = _rel(value, e.reference)
    ok = rd is not None and abs(rd) <= e.ref_tol or (e.reference == 0 and value == 0)
    rule = f"|Δ/{e.reference_name}| {'≤' if ok else '>'} {e.ref_tol:g}"
    return rd, "computed" if ok else "failed", rule, e.reference_name


def _against_paper(value: float, paper_text: str, e: Expect) -> tuple:
    paper = float(paper_text)
    rd = _rel(value, paper)
    half = half_unit(paper_text) + e.extra_abs
    if rd is not None and abs(rd) <= e.rel_tol:
        return rd, "match", f"|Δ/paper| ≤ {e.rel_tol:g}"
    if abs(value - paper) <= half * (1 + 1e-12):
        return rd, "rounding", f"|Δ| ≤ {half:.3g} (half a unit of the printed {paper_text})"
    if e.deviation and e.expected is not None:
        exp, h = float(e.expected), half_unit(e.expected)
        if abs(value - exp) <= h * (1 + 1e-12):
            return rd, "deviation", f"documented: optocell {e.expected} ± {h:g} (paper {paper_text})"
        return rd, "failed", f"documented deviation expects optocell {e.expected} ± {h:g}, got {value:.6g}"
    return rd, "failed", f"|Δ| = {abs(value - paper):.3g} > {half:.3g} (half a unit of the printed {paper_text})"


def judge(section: str, quantity: str, paper_text: Optional[str], value: float, expect: Expect = Expect(),
          note: str = "", figure: Optional[str] = None, mesh: str = "") -> Row:
    """The :class:`Row` of ``value`` against the printed ``paper_text`` (None: not printed)."""
    value = float(value)
    if not math.isfinite(value):
        return Row(section, quantity, None if paper_text is None else float(paper_text), value, None, "failed",
                   note, paper_text, "not a finite number", "", figure, mesh, expect)
    if paper_text is None:
        rd, status, rule, cmp = _computed(value, expect)
    else:
        (rd, status, rule), cmp = _against_paper(value, paper_text, expect), "paper"
    if status == "deviation" and not note.startswith(expect.deviation):
        note = f"{expect.deviation}. {note}" if note else expect.deviation
    return Row(section, quantity, None if paper_text is None else float(paper_text), value, rd, status, note,
               paper_text, rule, cmp, figure, mesh, expect)


def status_counts(rows) -> dict:
    """``{status: number of rows}`` for every status (zeros included)."""
    out = {s: 0 for s in STATUSES}
    for r in rows:
        out[r.status] += 1
    return out
