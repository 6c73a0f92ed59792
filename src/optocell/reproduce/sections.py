"""The sections of ``optocell reproduce``, in the supplement's order, and their runner."""


from __future__ import annotations

import logging
import time
from typing import Callable, Optional

from ..errors import InputError
from .base import SectionResult

__all__ = ["SECTIONS", "run", "section_keys", "failed_rows"]

log = logging.getLogger(__name__)


def _s4():
    from .disc import section4
    return section4()


def _s8():
    from .constants import section8
    return section8()


def _t2():
    from .tables import table2
    return table2()


def _t3():
    from .tables import table3
    return table3()


def _t4():
    from .tables import table4
    return table4()


def _s9():
    from .estimates import section9
    return section9()


def _s10():
    from .estimates import section10
    return section10()


def _s11():
    from .listing import section11
    return section11()


def _s1():
    from .figs1 import section_s1
    return section_s1()


#: ``--section`` key → (title, builder), in report order
SECTIONS = {
    "4": ("Section 4: the isotropic contractile disc", _s4),
    "8": ("Table 1 and Section 8 constants", _s8),
    "T2": ("Table 2: baseline", _t2),
    "T3": ("Table 3: 100 ms PA", _t3),
    "T4": ("Table 4: long opto protocol", _t4),
    "9": ("Section 9: scaling estimates", _s9),
    "10": ("Section 10: hazard vs disc", _s10),
    "11": ("Section 11: FEniCS listing", _s11),
    "S1": ("Fig. S1 analyses on synthetic samples", _s1),
}


def section_keys(chosen=None) -> list:
    """The section keys to run, in report order (``None``/empty: all); case-insensitive.

    >>> section_keys(["t3", "10"])
    ['T3', '10']
    """
    if not chosen:
        return list(SECTIONS)
    want = {str(c).strip().upper() for c in chosen}
    unknown = sorted(want - set(SECTIONS))
    if unknown:
        raise InputError(f"section: must be one of {', '.join(SECTIONS)}, got {', '.join(unknown)}")
    return [k for k in SECTIONS if k in want]


def run(chosen=None, progress: Optional[Callable] = None) -> list:
    """Run the chosen sections → list of :class:`SectionResult` (``progress(done, total, key)``)."""
    keys = section_keys(chosen)
    out = []
    for i, key in enumerate(keys):
        if progress is not None:
            progress(i, len(keys), key)
        t0 = time.perf_counter()
        res = SECTIONS[key][1]()
        res = SectionResult(res.key, res.title, res.rows, res.figures, time.perf_counter() - t0, res.notes, res.inputs)
        log.info("section %s: %d rows in %.2f s", key, len(res.rows), res.wall_s)
        out.append(res)
    if progress is not None:
        progress(len(keys), len(keys), None)
    return out


def failed_rows(sections) -> list:
    """Every row of ``sections`` whose value is outside its documented tolerance."""
    return [r for s in sections for r in s.rows if r.status == "failed"]
