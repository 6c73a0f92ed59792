"""The specification layer: one option table, frozen specs, one resolution.

Every command (``static``, ``simulate``, ``fit``, ``batch``, ``analytic``, ``sweep``,
``validate-config``), every config file, sweep table and batch conditions map is read
through the rows of :data:`optocell.specs.table.OPTIONS` (how to add an option: see
:mod:`optocell.specs.table`). Values become frozen, hashable specs
(:class:`GeometrySpec`, :class:`ModelSpec`, :class:`ProtocolSpec`, :class:`FitSpec`,
:class:`OutputSpec`, :class:`EngineSpec`, together a :class:`RunSpec`) built by
``from_args``, ``from_toml`` or ``from_preset``; their ``sha256()`` content hashes are cache
keys. :mod:`optocell.specs.build` turns them into core objects. The layer sits above the
core: the core never imports it.

>>> from optocell.specs import RunSpec
>>> run = RunSpec.from_preset("hazard", "simulate", sigma_back=3.0)
>>> run.geometry.pattern, run.model.lp, run.protocol.sigma_back
('hazard', 2.97, 3.0)
"""

from .check import check_values  # noqa: F401
from .spec import (EngineSpec, FitSpec, GeometrySpec, ModelSpec, OutputSpec, ProtocolSpec, RunSpec,  # noqa: F401
                   cli_message, preset_values)
from .table import OPTIONS, Option, lookup, options_for  # noqa: F401

__all__ = ["OPTIONS", "Option", "RunSpec", "GeometrySpec", "ModelSpec", "ProtocolSpec", "FitSpec", "OutputSpec",
           "EngineSpec", "options_for", "lookup", "check_values", "preset_values", "cli_message"]
