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

__all__ = ["RULES", "Rule", "check_conflicts", "check_resolved", "given", "implausible", "unused_options"]

#: the PA profile parameters (ignored without a profile)
_PROFILE_PARAMS = ("sigma0", "t_act", "t_rel", "tau_act", "tau_rel", "pulse_onsets")


class Rule(NamedTuple):
    field: str  #: the option the message names
    needs: tuple  #: options that must all be given for the rule to apply
    fires: Callable[[dict], bool]  #: predicate on the given values
    reason: str


def _profile_none(v: dict) -> bool:
    from ..activation import NoActivation, profile_class

    try:
        return profile_class(v.get("profile", "")) is NoActivation
    except InputError:
        return False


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


# --- records helper (issue 19 item 3, issue 20 item 18): options the resolved run does not use ---
#: geometry options → the keyword of the named patterns' constructors (optocell.patterns.NAMED)
PATTERN_KEYWORDS = {"size": "size_um", "aspect": "aspect", "inner_radius": "inner_radius_um",
                    "arm_width": "arm_width_um", "hazard_outline": "outline"}


def _explicit(run, name: str, v: dict) -> bool:
    """Given as a flag, or in a config with a value other than the default (``optocell init``
    templates list every default)."""
    from . import table as T

    o = run.origin(name)
    if o == "given":
        return v.get(name) is not None
    return o == "config" and v.get(name) is not None and v.get(name) != T.defaults(run.command).get(name)


def unused_options(run) -> list:
    """``[(field, reason), ...]``: options given explicitly (flags or a config) that the resolved
    ``run`` (a :class:`~optocell.specs.RunSpec`) would not use."""
    from ..patterns import NAMED

    v = run.values()
    mine = [n for n in PATTERN_KEYWORDS if _explicit(run, n, v)]
    out = []
    source = "pattern_file" if v.get("pattern_file") else "pattern_image" if v.get("pattern_image") else None
    if source is not None:
        out += [(n, f"has no effect with `{source}` (the file gives the geometry)") for n in mine]
    elif v.get("pattern") in NAMED:
        takes = NAMED[v["pattern"]][1]
        out += [(n, f"has no effect on the {v['pattern']} pattern (it takes: "
                    f"{', '.join(k.removesuffix('_um') for k in takes) or 'area only'})")
                for n in mine if PATTERN_KEYWORDS[n] not in takes]
        if "size_um" in takes and _explicit(run, "size", v) and _explicit(run, "area", v):
            out.append(("area", f"give either `area` or `size` for the {v['pattern']} pattern, not both "
                                "(the size sets the area)"))
    if _explicit(run, "outline_image", v) and not v.get("pattern_image"):
        out.append(("outline_image", "has no effect without `pattern_image` (it is the outline of a mask)"))
    if run.command == "static" and _explicit(run, "pa_motor", v):
        out.append(("pa_motor", "has no effect on static (no photoactivation); use it with simulate or fit"))
    if run.command == "simulate" and _explicit(run, "run_in", v):
        from ..laws import LAW_CLASSES, canonical_law

        law = canonical_law(v["model"])
        if not getattr(LAW_CLASSES.get(law), "fluid", True):
            out.append(("run_in", f"has no effect on the {law} model (only fluids, maxwell and viscous, run in "
                                  "from rest)"))
    return out


#: moduli [kPa] outside which a value is most likely a unit slip (Pa or MPa typed for kPa)
PLAUSIBLE_KPA = (0.01, 1000.0)
_MODULI = {"E_s": "substrate Young's modulus", "E_c": "cell Young's modulus"}


def implausible(values: dict) -> list:
    """One warning line per modulus outside :data:`PLAUSIBLE_KPA`, naming the likely unit slip."""
    lo, hi = PLAUSIBLE_KPA
    out = []
    for name, what in _MODULI.items():
        e = values.get(name)
        if not isinstance(e, (int, float)) or lo <= e <= hi:
            continue
        if e > hi:
            slip = f"a value in Pa? ({e:g} Pa = {e / 1000:g} kPa)"
        else:
            slip = f"a value in MPa? ({e:g} MPa = {e * 1000:g} kPa)"
        out.append(f"`{name}` = {e:g} kPa is outside the physiological range {lo:g}-{hi:g} kPa of a {what}; "
                   f"{slip} The value is used as given.")
    return out


def check_resolved(run) -> None:
    """Refuse the first option of :func:`unused_options` (one line naming it); log a warning per
    implausible modulus (:func:`implausible`)."""
    import logging

    for w in implausible(run.values()):
        logging.getLogger(__name__).warning("%s", w)
    if run.command not in ("static", "simulate", "fit", "batch"):
        return  # pattern show|export name their pattern by a positional argument
    if run.command == "batch" and run.values().get("conditions"):
        return  # a conditions map may set the pattern per condition
    bad = unused_options(run)
    if bad:
        raise InputError(f"{bad[0][0]}: {bad[0][1]}")
