"""Options that contradict each other or would be silently ignored (issue 14, item 15).

One table, :data:`RULES`: each rule names the options it is about (row names of
:mod:`optocell.specs.table`), a predicate on the explicitly given values and the one-line
reason. A rule that fires is refused (:class:`InputError` naming the first option), so that
nothing the user typed is dropped without a word. Only values given explicitly (command-line
flags) count; defaults and presets never conflict.
"""

from __future__ import annotations

from typing import Callable, NamedTuple

from ..errors import InputError

#: the PA profile parameters (ignored without a profile)
_PROFILE_PARAMS = ("sigma0", "t_act", "t_rel", "tau_act", "tau_rel", "pulse_onsets")


class Rule(NamedTuple):
    field: str  #: the option the message names
    needs: tuple  #: options that must all be given for the rule to apply
    fires: Callable[[dict], bool]  #: predicate on the given values
    reason: str


def _profile_none(v: dict) -> bool:
    return str(v.get("profile", "")).strip().lower() in ("none", "no", "off")


RULES = [
    Rule("radius", ("radius", "area"), lambda v: True,
         "give either --area or --radius, not both (the radius sets the area)"),
    Rule("fields_every", ("fields_every",), lambda v: not v.get("fields") and not v.get("map_grid"),
         "has no effect without --fields or --map-grid (no field snapshots are written)"),
    Rule("workers", ("workers", "scheduler"),
         lambda v: str(v["scheduler"]).strip() == "serial" and int(v["workers"]) != 1,
         "--scheduler serial runs every task in this process; drop --workers, or drop --scheduler for local "
         "processes"),
    Rule("workers", ("workers", "scheduler"), lambda v: "://" in str(v["scheduler"]),
         "a running Dask scheduler has its own workers; drop --workers (start more workers on the cluster)"),
    Rule("integrator", ("integrator", "backend"),
         lambda v: str(v["integrator"]).strip() == "exact" and str(v["backend"]).strip() == "full",
         "'exact' integrates the modal equations of the reduced model; use --backend auto or reduced, or "
         "--integrator backward-euler with --backend full"),
] + [
    Rule(p, (p, "profile"), _profile_none,
         "has no effect with --profile none (no photoactivation); drop it or choose a profile")
    for p in _PROFILE_PARAMS
]


def given(args) -> dict:
    """``{row name: value}`` of the options given explicitly on the command line."""
    from . import table as T

    out = {}
    for name in {n for r in RULES for n in r.needs} | {"fields", "scheduler", "map_grid"}:
        v = getattr(args, name, None)
        if v is not None and v is not False and not (T.BY_NAME.get(name) and v == "" and name != "scheduler"):
            out[name] = v
    return out


def check_conflicts(args) -> None:
    """Refuse the first rule of :data:`RULES` that the explicit options of ``args`` fire."""
    v = given(args)
    for r in RULES:
        if all(n in v for n in r.needs):
            try:
                fired = r.fires(v)
            except (TypeError, ValueError):  # a malformed value: its own row reports it
                continue
            if fired:
                raise InputError(f"{r.field}: {r.reason}")


__all__ = ["RULES", "Rule", "check_conflicts", "given"]
