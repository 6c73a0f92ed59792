"""Fit options of a batch: the base options, and per-condition overrides from a TOML map.

The base options are those of ``optocell fit`` (rows of :mod:`optocell.specs.table` with
``batch`` among their commands). A map (``--conditions MAP.toml``) can override, per
condition, the rows marked ``conditions`` (pattern, area, lp, motor, model, profile, PA onset,
mesh size), under their short name or their key with unit::

    [conditions.hazard]
    pattern = "hazard"
    area = 1000
    lp = 2.97

A condition that sets ``pattern`` but not ``motor`` uses that pattern's default motor (``y``
for discs, Eq. 31 for the hazard), not the global ``--motor``; one that sets ``lp`` does not
use the global decay profile.
"""

from __future__ import annotations

import logging
from typing import Mapping, Optional

from ..errors import InputError, InputErrors
from ..specs import table as T
from ..fit.baseline import lp_decay_fit
from ..specs.assemble import FitProblem, fit_problem
from ..specs.fitting import FitOptions
from ..specs.check import check_values, relabel
from ..specs.spec import RunSpec

__all__ = ["CONDITION_KEYS", "read_conditions", "check_conditions", "base_values", "resolve_options",
           "options_for_conditions"]

log = logging.getLogger(__name__)

#: keys allowed per condition in the --conditions map (their keys with units are accepted too)
CONDITION_KEYS = tuple(o.name for o in T.options_for("conditions"))


def read_conditions(path) -> dict:
    """The ``--conditions`` TOML map → ``{condition: {name: value}}`` (keys and values checked)."""
    from ..specs.config import read_toml

    return check_conditions(read_toml(path, "conditions"))


def check_conditions(doc: Mapping, collect: bool = False) -> dict:
    """Check a parsed conditions map → ``{condition: {name: value}}``.

    ``collect``: report every problem at once (:class:`~optocell.errors.InputErrors`).
    """
    errors: list = []
    for k in doc:
        if k != "conditions":
            errors.append(f"conditions: unknown top-level key {k!r} in the conditions map; expected only "
                          f"[conditions.NAME] tables (a per-condition option such as {k!r} goes inside one)")
    conds = doc.get("conditions", {})
    if not isinstance(conds, Mapping):
        raise InputError("conditions: expected tables [conditions.NAME]")
    out = {}
    for name, table in conds.items():
        if not isinstance(table, Mapping):
            errors.append(f"conditions.{name}: expected a table of options ({', '.join(CONDITION_KEYS)})")
            continue
        try:
            out[str(name)] = check_values(table, "conditions", where=f"conditions.{name}.", noun="key")
        except InputError as exc:
            errors.extend(getattr(exc, "errors", [str(exc)]))
    if errors:
        raise InputErrors(errors) if collect and len(errors) > 1 else InputError(errors[0])
    return out


def base_values(options: Optional[Mapping]) -> tuple[dict, object]:
    """``({name: value}, decay pair or None)`` from base options given by name or key with
    unit (``area_um2``, ``lp_um``, ``dt_max_s``, ...); ``decay`` may be a path or an array pair."""
    vals = {("dt" if k == "dt_max_s" else k): v for k, v in (options or {}).items() if v is not None}
    decay = vals.get("decay")
    if decay is not None and not isinstance(decay, str) and not hasattr(decay, "__fspath__"):
        vals.pop("decay")
    else:
        decay = None
    return check_values(vals, "batch"), decay


def resolve_options(**options) -> FitOptions:
    """The :class:`FitOptions` of ``optocell fit`` options given as keywords (names or keys
    with units, e.g. ``resolve_options(pattern="disc", area_um2=500, lp_um=2.65)``)."""
    given, decay = base_values(options)
    return fit_problem(RunSpec.resolve("batch", given), decay, lp_decay_fit).options


def options_for_conditions(conditions: list, base: Optional[Mapping] = None, cond_map: Optional[dict] = None) -> dict:
    """``{condition: FitOptions}``: the base options with each condition's overrides.

    Errors in the base options name the option (``area: ...``; the CLI shows ``--area``),
    errors in a condition's overrides name the map key (``conditions.hazard.area: ...``).
    """
    cond_map = cond_map or {}
    given, decay = base_values(base)
    base_opts = fit_problem(RunSpec.resolve("batch", given), decay, lp_decay_fit).options
    out = {}
    checked = set()
    for c in conditions:  # every condition is checked (its pattern built) before any cell runs
        over = cond_map.get(c, {})
        opts = base_opts if not over else _condition_options(c, given, decay, over)
        FitProblem.from_options(opts).require_lp(c)
        if id(opts) not in checked:
            _check_pattern(c, opts, over)
            checked.add(id(opts))
        out[c] = opts
    unused = sorted(set(cond_map) - set(conditions))
    if unused:
        log.warning("conditions map: no cells for %s", ", ".join(unused))
    return out


def _check_pattern(name: str, opts: FitOptions, over: dict) -> None:
    """Build the condition's pattern (a hazard too small for its arms, a folder as pattern file:
    refused here, naming the map key, instead of failing every cell of the condition)."""
    try:
        FitProblem.from_options(opts).pattern()
    except InputError as exc:
        field = str(exc).partition(": ")[0]
        o = T.lookup(field)
        if o is not None and o.name in over:
            raise InputError(relabel(str(exc), f"conditions.{name}.{o.name}")) from None
        geometry = [k for k in over if k in ("pattern", "pattern_file", "area", "size", "arm_width", "aspect",
                                             "inner_radius", "hazard_outline")]
        if geometry:
            raise InputError(f"conditions.{name}: {exc}") from None
        raise


def _condition_options(name: str, given: dict, decay, over: dict) -> FitOptions:
    kw = dict(given)
    if "pattern" in over and "motor" not in over:
        kw.pop("motor", None)  # the pattern's own default motor
    if "lp" in over:
        kw.pop("decay", None)
        decay = None
    kw.update(over)
    try:
        return fit_problem(RunSpec.resolve("batch", kw), decay, lp_decay_fit).options
    except InputError as exc:
        field = str(exc).partition(": ")[0]
        o = T.lookup(field)
        if o is not None and o.name in over:
            raise InputError(relabel(str(exc), f"conditions.{name}.{o.name}")) from None
        raise
