"""What a section of the reproduction returns: its rows and its figures (drawn only on demand)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

__all__ = ["Figure", "SectionResult", "DEFAULT_MESH", "FENICS_MESH"]

#: the library's default mesh, as ``optocell static`` / ``simulate`` use it
DEFAULT_MESH = "default mesh (0.7 µm at boundaries, 0.03 r for round cells below ~1000 µm²; graded ×3 inside)"
#: the mesh the stored legacy-FEniCS comparison ran on (benchmarks/README.md, section 1)
FENICS_MESH = "uniform 0.8 µm mesh (15128 P2 DOFs, the legacy FEniCS comparison's)"


@dataclass(frozen=True)
class Figure:
    """One PNG of a section: ``draw()`` makes it and returns its axes (``optocell.plot``
    functions: units and a title on every panel); called only when figures are written."""

    name: str  #: file name in the output folder (``table3.png``)
    title: str
    draw: Callable = field(repr=False, compare=False)


@dataclass(frozen=True)
class SectionResult:
    key: str  #: ``4``, ``8``, ``T2`` ... (``--section``)
    title: str
    rows: tuple
    figures: tuple = ()
    wall_s: float = 0.0
    notes: tuple = ()  #: lines shown under the section's table
    inputs: Optional[dict] = None  #: inputs with units (and files with their sha256)
