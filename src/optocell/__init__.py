"""optocell: an adherent cell on a micropattern as an active contractile layer on an elastic
foundation (Andersen et al., Biophys. J. 2023, supplement Sections 2-11).

Units inside and at the edges: µm, s, nN, kPa; energies are reported in pJ. See
:mod:`optocell.params` for the full table.
"""

from __future__ import annotations

__version__ = "0.1.0"

from .errors import InputError
from .params import Adhesion, Cell, Model, Substrate

__all__ = ["InputError", "Cell", "Substrate", "Adhesion", "Model", "__version__"]
