"""optocell: an adherent cell on a micropattern as an active contractile layer on an elastic
foundation (Andersen et al., Biophys. J. 2023, supplement Sections 2-11).

Units inside and at the edges: µm, s, nN, kPa; energies are reported in pJ. See
:mod:`optocell.params` for the full table.

The pipeline, one module per stage (all importable from the top level, loaded lazily)::

    import optocell as oc
    system = oc.build_system(oc.disc(1000), oc.Model(lp=3.75), motor="y")   # mesh + FE operators
    oc.solve_static(system, 3.91).strain_energy_pJ                          # Eq. 9 at equilibrium
    pa = oc.DoubleSigmoid(1.8, 79, 416, 33, 60)                             # Eq. 34
    tc = oc.simulate(system, oc.Protocol(3.91, pa, "kelvin-voigt"))         # U_s(t), reduced model
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

from .errors import InputError
from .params import Adhesion, Cell, Model, Substrate

_LAZY = {
    "disc": "patterns", "donut": "patterns", "hazard": "patterns", "from_polygons": "patterns",
    "make_pattern": "patterns", "Pattern": "shapes", "PATTERN_NAMES": "patterns",
    "square": "patterns", "rectangle": "patterns", "h": "patterns", "crossbow": "patterns",
    "y": "patterns", "l": "patterns", "triangle": "patterns",
    "from_geometry": "geometry", "pattern_geometry": "geometry",
    "read_pattern_file": "io.geojson", "write_pattern_file": "io.geojson",
    "aic": "motor", "check_tensor": "motor",
    "build_mesh": "mesh", "HalfPlane": "mesh",
    "motor_field": "motor", "MotorField": "motor",
    "build_system": "system", "System": "system",
    "solve_static": "static",
    "Protocol": "timecourse", "simulate": "timecourse", "energy_trace": "timecourse", "TimeCourse": "timecourse",
    "Rectangular": "activation", "Exponential": "activation", "DoubleSigmoid": "activation",
    "PulseTrain": "activation", "NoActivation": "activation", "make_profile": "activation",
    "analytic": None, "fit": None, "analysis": None, "plot": None, "batch": None,
    "imagefiles": None, "pixelgrid": None, "maskgeometry": None, "orientation": None,
}


def __getattr__(name):
    if name in _LAZY:
        mod = _LAZY[name]
        if mod is None:
            return importlib.import_module(f".{name}", __name__)
        return getattr(importlib.import_module(f".{mod}", __name__), name)
    raise AttributeError(f"module 'optocell' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_LAZY))


__all__ = ["InputError", "Cell", "Substrate", "Adhesion", "Model", "__version__", *_LAZY]
