"""The option table: one row per option of every command, config file and sweep.

Each row (:class:`Option`) holds, in this order:

``name``      the spec field and argparse ``dest`` (``sigma_back``); also the short key
              accepted in sweep and condition tables
``flag``      the command-line flag (``--sigma-back``)
``key``       the TOML/JSON key, carrying its unit (``sigma_back_kPa``)
``type``      one of :data:`TYPES` (``float``, ``int``, ``str``, ``bool``, ``path``, ``lp``,
              ``motor``, ``law``, ``profile``, ``preset``, ``pattern``; the last four are
              checked against the library's own name tables, aliases included)
``default``   the built-in default (``None``: unset / the library's own default)
``allowed``   numbers: the allowed range as text, ``"(0, inf)"``, ``"[1, inf)"``,
              ``"(-1, 0.5]"``; strings: a tuple of choices; ``None``: any value of the type
``help``      one line, with the unit in brackets
``commands``  where the option exists: subcommands (``static``, ``simulate``, ``fit``,
              ``batch``, ``analytic``, ``sweep``, ``demo``, ``analyze decay`` ... see
              :data:`ANALYZE`) and tables (``runs``: the
              ``[base]``/``[[runs]]``/``[sweep.parameters]`` tables of a sweep config,
              ``conditions``: the ``[conditions.NAME]`` tables of a batch)
``spec``      the spec class holding it (``geometry``, ``model``, ``protocol``, ``fit``,
              ``output``, ``engine``), ``analysis`` for options of ``optocell analyze`` only and
              ``command`` for other options of one command (``demo --seed``): checked like
              every row, not part of a :class:`~optocell.specs.RunSpec`; or ``None`` for
              resolution inputs (``preset``)

and optional keyword columns: ``what`` (the quantity named in range errors),
``required`` (commands where the flag is required), ``defaults`` (per-command defaults,
``(("fit", None),)``) and ``limits`` (physical magnitudes checked after ``allowed``, e.g.
``"[1e-6, 1e9]"`` for a modulus in kPa: beyond them the closed forms over- or underflow),
``aliases`` (further spellings of the flag) and ``variants`` (what one command changes of
the row, made with :func:`variant`: e.g. ``analyze decay`` takes ``--pattern disc|square``
only and ``--model auto|disc|none``; :func:`options_for` returns the rows as the command
sees them). One flag is one row: a command that means something else by a flag says so
in a variant of that row.

How to add an option
--------------------
Add ONE row to :data:`OPTIONS` below, e.g.::

    Option("pa_motor", "--pa-motor", "pa_motor", "motor", None, None,
           "orientation of the PA stress (default: the background motor's)", TC, "protocol"),

That gives ``--pa-motor`` on ``optocell simulate``, the key ``pa_motor`` in ``[simulate]``
configs, ``optocell init`` templates and sweep tables, validation (type, range, choices,
finite) with errors naming the field, ``validate-config`` support and a field
``ProtocolSpec.pa_motor``. Then use the value where the library objects are built
(:mod:`optocell.specs.build`, e.g. ``v["pa_motor"]``). Nothing else is needed.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Optional

from ..errors import InputError, require_range
from ..laws import LAW_CLASSES
from ..params import DEFAULT_AREA_UM2

__all__ = ["TYPES", "MOTOR_NAMES", "MOTOR_PREFIXES", "Option", "variant", "parse_range", "motor_value", "xy_value",
           "SIM", "TC", "FIT", "COND", "PAT", "FIT_UNSET", "ANALYZE", "REPRO", "REPRO_SECTIONS", "MAP_READ",
           "CACHE_KINDS", "OPTIONS", "MAP_FIT", "CLI_ONLY", "BY_NAME", "BY_KEY", "LIBRARY_NAMES", "options_for",
           "lookup", "defaults"]


def _law_help() -> str:
    """--model's help, from the law objects (a new law in laws.py shows up here by itself)."""
    names = list(LAW_CLASSES)
    excluded = [n for n, cls in LAW_CLASSES.items() if getattr(cls, "fit_excluded", None)]
    text = f"constitutive law: {', '.join(names[:-1])} or {names[-1]} (aliases: see optocell.laws)"
    return text + (f"; fits exclude {', '.join(excluded)}" if excluded else "")

#: value types of the table and the words used in error messages
TYPES = {
    "float": "a number",
    "int": "a whole number",
    "str": "a string",
    "bool": "true or false",
    "path": "a file or folder path",
    "lp": "a number [µm] or 'series'",
    "motor": "y, x, isotropic, default, hazard, aic:A, tensor:Nxx,Nyy,Nxy or an angle in degrees",
    "law": "a constitutive law name",
    "profile": "a PA profile name",
    "preset": "a preset name",
    "pattern": "a pattern name",
    "xy": "X,Y in µm (e.g. -3.5,2)",
    "list": "names, the flag repeated or comma-separated",
}

MOTOR_NAMES = ("y", "x", "isotropic", "default", "hazard")
MOTOR_PREFIXES = ("aic:", "tensor:")

_UNITS = (("_um2", "µm²"), ("_kPa_s", "kPa·s"), ("_nN_per_um", "nN/µm"), ("_kPa", "kPa"), ("_um", "µm"),
          ("_px", "px"), ("_s", "s"))


@dataclass(frozen=True)
class Option:
    """One row of the option table (see the module docstring for the columns).

    Examples
    --------
    >>> from optocell.specs.table import BY_NAME
    >>> o = BY_NAME["area"]
    >>> o.flag, o.key, o.unit, o.check("500", text=True)
    ('--area', 'area_um2', 'µm²', 500.0)
    """

    name: str
    flag: str
    key: str
    type: str
    default: Any
    allowed: Any
    help: str
    commands: tuple
    spec: Optional[str]
    what: str = ""
    required: tuple = ()
    defaults: tuple = ()
    limits: str = ""  #: physical magnitudes (a range like ``allowed``) beyond which the model over/underflows
    aliases: tuple = ()  # further command-line spellings of ``flag`` (e.g. an older name)
    variants: tuple = ()  #: ``((command, ((column, value), ...)), ...)`` made by :func:`variant`

    def __post_init__(self):
        if self.type not in TYPES:
            raise ValueError(f"option {self.name}: unknown type {self.type!r}")
        if self.type in ("float", "int") and not isinstance(self.allowed, str):
            raise ValueError(f"option {self.name}: numeric rows need an allowed range such as '(0, inf)'")

    @property
    def unit(self) -> str:
        """The unit carried by the key (``µm²`` for ``area_um2``), or ``""``."""
        for suffix, unit in _UNITS:
            if self.key.endswith(suffix):
                return unit
        return ""

    @property
    def bounds(self) -> tuple:
        """``(lo, hi, lo_open, hi_open)`` of a numeric range."""
        return parse_range(self.allowed)

    @property
    def choices(self) -> Optional[tuple]:
        return self.allowed if isinstance(self.allowed, tuple) else None

    def default_for(self, command: str):
        """The default of this option in ``command`` (per-command defaults win)."""
        return dict(self.defaults).get(command, self.default)

    def for_command(self, command: str) -> "Option":
        """The row as ``command`` sees it (its :func:`variant` applied, if it has one)."""
        changes = dict(self.variants).get(command)
        return dataclasses.replace(self, variants=(), **dict(changes)) if changes else self

    @property
    def label(self) -> str:
        """The command-line name used in messages: ``--area``, ``--nu-c (nu_c)``."""
        return self.flag if self.flag[2:] == self.name else f"{self.flag} ({self.name})"

    def check(self, value, text: bool = False):
        """Convert and validate one value → the typed value; ``InputError`` naming ``name``.

        ``text=True``: the value comes from a command line (strings are parsed); otherwise it
        comes from a TOML/JSON document and must already have the right type.
        """
        if value is None:
            return None
        v = _convert(self, value, text)
        if self.type in ("float", "int") or (self.type == "lp" and v != "series"):
            lo, hi, lo_open, hi_open = self.bounds
            try:
                require_range(v, self.name, lo, hi, lo_open=lo_open, hi_open=hi_open, unit=self.unit, what=self.what)
                if self.limits:  # then the physical magnitudes (issue 14: no overflow to inf/NaN results)
                    lo, hi, lo_open, hi_open = parse_range(self.limits)
                    require_range(v, self.name, lo, hi, lo_open=lo_open, hi_open=hi_open, unit=self.unit,
                                  what=self.what or "outside the physical range:")
            except InputError as exc:  # name the value as the user wrote it
                raise InputError(str(exc).rsplit(", got ", 1)[0] + f", got {value!r}") from None
            return int(v) if self.type == "int" else float(v)
        if self.type == "xy":  # a point, or one of the named alternatives in ``allowed``
            return v
        if self.type == "motor" and isinstance(v, float) and not math.isfinite(v):
            raise InputError(f"{self.name}: angle must be finite, got {value!r}")
        if self.choices and self.type != "list" and v not in self.choices:  # (a list: each item checked)
            raise InputError(f"{self.name}: must be one of {', '.join(self.choices)}, got {value!r}")
        return v


def variant(command: str, **changes) -> tuple:
    """One entry of the ``variants`` column: what ``command`` changes of a row.

    >>> o = BY_NAME["model"].for_command("analyze decay")
    >>> o.type, o.allowed, o.default
    ('str', ('auto', 'disc', 'none'), 'auto')
    """
    for k in changes:
        if k in ("name", "flag", "key", "commands", "variants"):
            raise ValueError(f"variant for {command}: {k} is the row's identity, not a per-command change")
    return (command, tuple(sorted(changes.items())))


def parse_range(text: str) -> tuple:
    """``"(0, inf)"`` → ``(0.0, inf, True, True)``."""
    t = text.strip()
    lo, hi = (s.strip() for s in t[1:-1].split(","))
    return float(lo), float(hi), t[0] == "(", t[-1] == ")"


def _type_error(o: Option, value) -> InputError:
    return InputError(f"{o.name}: expects {TYPES[o.type]}, got {value!r}")


def _convert(o: Option, value, text: bool):
    t = o.type
    if isinstance(value, bool) and t != "bool":
        raise _type_error(o, value)
    if t == "bool":
        if isinstance(value, bool):
            return value
        raise _type_error(o, value)
    if t in ("float", "int", "lp"):
        return _number(o, value, text)
    if t == "motor":
        return motor_value(value, o.name)
    if t == "list":
        return _list_value(o, value)
    if t == "xy":
        return xy_value(value, o.name, o.choices or ())
    if not isinstance(value, str):
        raise _type_error(o, value)
    return _named_value(o, value)


def _number(o: Option, value, text: bool):
    """A float/int row's value, or an l_p row's (a number or ``series``)."""
    if o.type == "lp" and isinstance(value, str) and value.strip().lower() == "series":
        return "series"
    if isinstance(value, str) and not text:
        raise _type_error(o, value)
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise _type_error(o, value) from None
    if o.type == "int" and math.isfinite(v) and v != int(v):
        raise _type_error(o, value)
    return v


def _list_value(o: Option, value) -> tuple:
    """A list row's value: a repeated flag gives a list, TOML a list, a command line also "a,b"."""
    items = [value] if isinstance(value, str) else value
    if not isinstance(items, (list, tuple)) or not all(isinstance(i, str) for i in items):
        raise _type_error(o, value)
    out = tuple(x.strip() for i in items for x in i.split(",") if x.strip())
    bad = [x for x in out if o.choices and x not in o.choices]
    if bad or not out:
        if o.choices:
            raise InputError(f"{o.name}: must be one or more of {', '.join(o.choices)} (the flag repeated or "
                             f"comma-separated), got {value!r}")
        raise InputError(f"{o.name}: expects {TYPES[o.type]}, got {value!r}")
    return out


def _named_value(o: Option, value: str):
    """A text row's value: laws, profiles, presets and patterns by their canonical names."""
    t = o.type
    if t == "law":
        from ..laws import canonical_law

        return canonical_law(value)
    if t == "profile":
        from ..activation import canonical_profile

        return canonical_profile(value)
    if t == "preset":
        from .. import presets

        return presets.canonical_name(value)
    if t == "pattern":
        from ..patterns import PATTERN_NAMES

        name = value.strip().lower()  # names are case-insensitive (--pattern H)
        if name not in PATTERN_NAMES:
            raise InputError(f"{o.name}: must be one of {', '.join(PATTERN_NAMES)}, got {value!r}"
                             + _did_you_mean(name, PATTERN_NAMES))
        return name
    if t == "path" and not value.strip():
        raise InputError(f"{o.name}: expects a file or folder path, got an empty string")
    return value


def _did_you_mean(word: str, choices) -> str:
    """``" (did you mean 'x'?)"`` for the closest of ``choices`` (difflib), else ``""``."""
    import difflib

    best = difflib.get_close_matches(str(word), list(choices), n=1, cutoff=0.6)
    return f" (did you mean {best[0]!r}?)" if best else ""


def motor_value(value, field: str = "motor"):
    """A motor spec → a float angle [deg], one of :data:`MOTOR_NAMES`, or an ``aic:A`` /
    ``tensor:Nxx,Nyy,Nxy`` text (whose numbers :func:`optocell.motor.motor_field` checks)."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        v = float(value)
    else:
        try:
            v = float(str(value))
        except (TypeError, ValueError):
            s = str(value).strip().lower()
            if s not in MOTOR_NAMES and not s.startswith(MOTOR_PREFIXES):
                raise InputError(f"{field}: must be {', '.join(MOTOR_NAMES)}, aic:A, tensor:Nxx,Nyy,Nxy or an angle "
                                 f"in degrees, got {value!r}") from None
            if s.startswith(MOTOR_PREFIXES):  # check the numbers now (range, PSD, finite), naming the field
                from ..motor import check_motor_text

                check_motor_text(s, field)
            return s
    if not math.isfinite(v):
        raise InputError(f"{field}: angle must be finite, got {value!r}")
    return v


def xy_value(value, field: str, names: tuple = ()):
    """``"X,Y"`` (or a pair of numbers) → ``(x, y)`` floats [µm]; a name of ``names`` as is."""
    if isinstance(value, str) and value.strip() in names:
        return value.strip()
    parts = value.split(",") if isinstance(value, str) else value
    try:
        if isinstance(parts, (str, bytes)) or len(parts) != 2 or any(isinstance(p, bool) for p in parts):
            raise ValueError
        x, y = (float(p) for p in parts)
    except (TypeError, ValueError):
        alt = f"{', '.join(names)} or " if names else ""
        raise InputError(f"{field}: expects {alt}{TYPES['xy']}, got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InputError(f"{field}: X,Y must be finite, got {value!r}")
    return (x, y)


# --------------------------------------------------------------------------- the rows
#: static/simulate options, also in sweep run tables
SIM = ("static", "simulate", "runs")
#: time-course options (simulate and sweep runs)
TC = ("simulate", "runs")
#: fit options (fit and batch)
FIT = ("fit", "batch")
#: options a batch --conditions map may set per condition
COND = ("conditions",)
#: geometry options of ``optocell pattern show|export``
PAT = ("pattern show", "pattern export")
#: unset in fit/batch/conditions: resolved from the preset or the pattern
FIT_UNSET = (("fit", None), ("batch", None), ("conditions", None))
#: the subcommands of ``optocell analyze`` (experiment-side analyses, Fig. S1)
DECAY, ENERGY, ACTIN, ADHESION, IMAGES, SAMPLES = ("analyze decay", "analyze energy", "analyze actin",
                                                   "analyze adhesion", "analyze images", "analyze samples")
ANALYZE = (DECAY, ENERGY, ACTIN, ADHESION, IMAGES, SAMPLES)
#: ``optocell reproduce`` (issue 23) and its sections (optocell.reproduce.SECTIONS; a test keeps them equal)
REPRO = ("reproduce",)
REPRO_SECTIONS = ("4", "8", "T2", "T3", "T4", "9", "10", "11", "S1")
#: the subcommands of ``optocell map`` that read maps (issue 18); ``map fit`` adds its own rows
MAP_INFO, MAP_ENERGY, MAP_SYNTH = "map info", "map energy", "map synth"
MAP_READ = (MAP_INFO, MAP_ENERGY, MAP_SYNTH)
#: the entry kinds of the disk cache (optocell.cache.load_or_build callers; legacy: files of optocell 0.1)
CACHE_KINDS = ("mesh", "ops", "adhq", "reduced", "ybasis", "legacy")

OPTIONS = [
    # geometry
    Option("pattern", "--pattern", "pattern", "pattern", "disc", None,
           "micropattern name (optocell.patterns.PATTERN_NAMES: disc, donut, hazard, h, crossbow, ...)",
           SIM + FIT + COND + (DECAY,), "geometry",
           variants=(variant(DECAY, type="str", allowed=("disc", "square"), help="named cell outline (needs --area)"),)),
    Option("area", "--area", "area_um2", "float", DEFAULT_AREA_UM2, "(0, inf)",
           "projected cell area [µm²] (the outline's area; named patterns are sized by it unless --size is given)",
           SIM + FIT + COND + PAT + ("analytic", DECAY), "geometry", limits="[1e-3, 1e8]", defaults=((DECAY, None),),
           variants=(variant(DECAY, help="pattern area [µm²] (with --pattern)"),)),
    Option("radius", "--radius", "radius_um", "float", None, "(0, inf)", "disc radius [µm] (instead of --area)",
           ("analytic",), "geometry", limits="[1e-2, 1e4]"),
    Option("size", "--size", "size_um", "float", None, "(0, inf)",
           "size [µm] of square/rectangle (long side), h (side), crossbow (2R), y (arm-end diameter), l (arm "
           "length), triangle (side); wins over --area (docs/patterns.md)", SIM + FIT + COND + PAT, "geometry"),
    Option("aspect", "--aspect", "aspect", "float", None, "[1, inf)", "rectangle: long side / short side (default 2)",
           SIM + FIT + COND + PAT, "geometry"),
    Option("inner_radius", "--inner-radius", "inner_radius_um", "float", None, "(0, inf)",
           "donut inner radius [µm] (default R - 5 µm)", SIM + FIT + COND + PAT, "geometry"),
    Option("arm_width", "--arm-width", "arm_width_um", "float", 5.0, "(0, inf)",
           "arm / bar width w [µm] of hazard (Eq. 28), h, crossbow, y and l", SIM + FIT + COND + PAT, "geometry"),
    Option("hazard_outline", "--hazard-outline", "hazard_outline", "str", "disc", ("disc", "hull"),
           "hazard cell outline: disc (paper) or hull", SIM + FIT + COND + PAT, "geometry"),
    Option("pattern_file", "--pattern-file", "pattern_file", "path", None, None,
           "GeoJSON pattern file in µm: 'adhesive' and optional 'outline' features (overrides --pattern; "
           "docs/patterns.md)", SIM + FIT + COND, "geometry"),
    Option("pattern_image", "--pattern-image", "pattern_image", "path", None, None,
           "binary mask image of the adhesive region (overrides --pattern; holes are kept)", SIM + FIT + COND,
           "geometry"),
    Option("outline_image", "--outline-image", "outline_image", "path", None, None,
           "binary mask of the cell outline (default: convex hull of the pattern)", SIM + FIT + COND + PAT, "geometry"),
    Option("pixel_size", "--pixel-size", "pixel_size_um", "float", None, "(0, inf)", "pixel size of the images [µm]",
           SIM + FIT + COND + PAT + (DECAY, ADHESION, IMAGES), "geometry",
           variants=tuple(variant(c, help="pixel size [µm] (default 1.0 µm with a warning: area_um2 is then in px²)")
                          for c in (ADHESION, IMAGES))),
    Option("actin", "--actin", "actin_image", "path", None, None,
           "actin image: motor tensor σ·S(x) n⊗n from its orientation field", SIM, "geometry"),
    Option("mesh_size", "--mesh-size", "mesh_size_um", "float", None, "(0, inf)",
           "element size at boundaries and interfaces [µm] (default 0.7, optocell.mesh.DEFAULT_MESH_SIZE_UM)",
           SIM + FIT + COND + PAT + ("demo",), "geometry"),
    Option("mesh_grading", "--mesh-grading", "mesh_grading", "float", None, "[1, inf)",
           "interior / boundary element size ratio (default 3; 1 = uniform)", SIM + FIT + COND + PAT, "geometry"),
    # mechanics
    Option("lp", "--lp", "lp_um", "lp", 4.0, "(0, inf)",
           "force penetration length l_p [µm], or 'series' for Y from 1/Y = 1/Y_s + 1/Y_a",
           SIM + FIT + COND + ("analytic",), "model", defaults=FIT_UNSET, limits="[1e-4, 1e5]"),
    Option("sigma_back", "--sigma-back", "sigma_back_kPa", "float", 4.0, "(-inf, inf)",
           "background motor stress σ_back [kPa] (tension = σ × h_c)", SIM + ("analytic",), "protocol",
           limits="[-1e6, 1e6]"),
    Option("motor", "--motor", "motor", "motor", "default", None,
           "motor orientation: isotropic, x, y, hazard, an angle in degrees, aic:A (diag(1, (1-A)/(1+A))), "
           "tensor:Nxx,Nyy,Nxy (symmetric PSD), or default (the pattern's: y for "
           "discs and donuts, Eq. 31 for the hazard)", SIM + FIT + COND, "model", defaults=FIT_UNSET),
    Option("pa_motor", "--pa-motor", "pa_motor", "motor", None, None,
           "orientation of the photoactivated stress, same values as --motor (default: the --motor one); "
           "e.g. --motor aic:0.4 --pa-motor isotropic", SIM + FIT + COND, "model"),
    Option("E_c", "--E-c", "E_c_kPa", "float", 10.0, "(0, inf)", "cell Young's modulus [kPa]",
           SIM + FIT + COND + ("analytic",),
           "model", limits="[1e-6, 1e9]"),
    Option("eta_c", "--eta-c", "eta_c_kPa_s", "float", 100.0, "(0, inf)", "cell viscosity [kPa·s]", SIM + FIT + COND, "model",
           limits="[1e-12, 1e15]"),
    Option("nu_c", "--nu-c", "nu_c", "float", 0.5, "(-1, 0.5]", "cell Poisson ratio", SIM + FIT + COND + ("analytic",), "model",
           what="Poisson ratio"),
    Option("h_c", "--h-c", "h_c_um", "float", 1.0, "(0, inf)", "contractile layer thickness [µm]",
           SIM + FIT + COND + ("analytic",), "model", limits="[1e-4, 1e5]"),
    Option("E_s", "--E-s", "E_s_kPa", "float", 4.47, "(0, inf)", "substrate Young's modulus [kPa]",
           SIM + FIT + COND + ("analytic", MAP_ENERGY, MAP_SYNTH), "model", limits="[1e-6, 1e9]",
           variants=(variant(MAP_ENERGY, default=None, help="substrate Young's modulus [kPa], to compute the "
                             "displacement of maps that hold only traction"),
                     variant(MAP_SYNTH, default=None, help="substrate Young's modulus of the FTTC [kPa]"))),
    Option("nu_s", "--nu-s", "nu_s", "float", 0.5, "(-1, 0.5]", "substrate Poisson ratio",
           SIM + FIT + COND + (MAP_ENERGY, MAP_SYNTH), "model", what="Poisson ratio"),
    Option("h_s", "--h-s", "h_s_um", "float", 50.0, "(0, inf)", "substrate thickness [µm]",
           SIM + FIT + COND + (MAP_ENERGY, MAP_SYNTH), "model", limits="[1e-4, 1e15]",
           variants=tuple(variant(c, default=None, help="substrate thickness [µm] (default: a half-space)")
                          for c in (MAP_ENERGY, MAP_SYNTH))),  # (1e9: the semi-infinite substrate of the H example)
    Option("L_c", "--L-c", "L_c_um", "float", 50.0, "(0, inf)", "lateral cell size in h_eff, Eq. 8 [µm]", SIM + FIT + COND, "model",
           limits="[1e-4, 1e5]"),
    Option("k_a", "--k-a", "k_a_nN_per_um", "float", 2.5, "(0, inf)", "adhesion bond stiffness [nN/µm]", SIM + FIT + COND, "model",
           limits="[1e-9, 1e9]"),
    Option("bond_spacing", "--bond-spacing", "d_um", "float", 1.0, "(0, inf)", "adhesion bond spacing d [µm]", SIM + FIT + COND,
           "model", limits="[1e-4, 1e4]"),
    # time course
    Option("model", "--model", "model", "law", "kelvin-voigt", None,
           _law_help(), TC + FIT + COND + (DECAY,), "protocol",
           variants=(variant(DECAY, type="str", allowed=("auto", "disc", "none"), default="auto",
                             help="model fitted for l_p: auto (disc model for --pattern disc), disc "
                                  "(equivalent-radius disc for any outline), none"),)),
    Option("profile", "--profile", "profile", "profile", "double-sigmoid", None,
           "PA stress profile: rectangular, exponential, double-sigmoid (alias sigmoid) or none (simulate only)",
           TC + FIT + COND, "protocol"),
    Option("sigma0", "--sigma0", "sigma0_kPa", "float", 1.8, "[0, inf)", "peak PA stress σ0 [kPa]", TC, "protocol",
           limits="[0, 1e6]"),
    Option("t_act", "--t-act", "t_act_s", "float", 79.0, "[0, inf)",
           "activation: duration (rectangular, exponential) or sigmoid centre [s]", TC, "protocol", limits="[0, 1e9]"),
    Option("t_rel", "--t-rel", "t_rel_s", "float", 416.0, "[0, inf)", "relaxing sigmoid centre [s] (double sigmoid)",
           TC, "protocol", limits="[0, 1e9]"),
    Option("tau_act", "--tau-act", "tau_act_s", "float", 33.0, "(0, inf)",
           "activation time constant / sigmoid width [s]", TC, "protocol", limits="(0, 1e9]"),
    Option("tau_rel", "--tau-rel", "tau_rel_s", "float", 60.0, "(0, inf)",
           "relaxation time constant / sigmoid width [s]", TC, "protocol", limits="(0, 1e9]"),
    Option("t0", "--t0", "t0_s", "float", 0.0, "(-inf, inf)", "PA onset [s]", TC, "protocol", limits="[-1e9, 1e9]"),
    Option("pulse_onsets", "--pulse-onsets", "pulse_onsets_s", "str", None, None,
           "several PA pulses: comma-separated onsets [s] of the same profile (stresses add)", TC + FIT + COND, "protocol"),
    Option("pa_region", "--pa-region", "pa_region", "str", None, None,
           "local PA: disc:CX,CY,R | half:ANGLE_DEG,OFFSET | polygon:FILE.csv (µm)", TC + FIT + COND, "protocol"),
    Option("t_start", "--t-start", "t_start_s", "float", -300.0, "(-inf, inf)", "first time [s] (relative to PA onset)",
           TC, "protocol", limits="[-1e9, 1e9]"),
    Option("t_end", "--t-end", "t_end_s", "float", 1000.0, "(-inf, inf)", "last time [s]", TC, "protocol",
           limits="[-1e9, 1e9]"),
    Option("dt", "--dt", "dt_s", "float", 1.0, "(0, inf)", "time step [s] (fit: the largest simulation step)",
           TC + FIT, "protocol", limits="(0, 1e9]"),
    Option("run_in", "--run-in", "run_in_s", "float", None, "[0, inf)",
           "fluids: run-in from rest before t_start [s] (default 3 τ_c)", TC, "protocol", limits="[0, 1e12]"),
    Option("integrator", "--integrator", "integrator", "str", "backward-euler", ("backward-euler", "exact"),
           "modal time integrator: backward-euler (the paper's method) or exact (exponential integrator, exact "
           "for σ_act linear between steps; reduced backend only)", TC, "protocol"),
    Option("backend", "--backend", "backend", "str", "auto", ("auto", "reduced", "full"),
           "auto (reduced model, verified), reduced, or full FE time stepping", TC, "protocol"),
    Option("note", "--note", "note", "str", None, None, "free-text note kept with the inputs of the results", SIM, "output"),
    # resolution inputs and fitting
    Option("preset", "--preset", "preset", "preset", None, None,
           "paper parameter set (Tables 2-4, optocell.presets), e.g. disc1000, hazard, disc-pulse-50ms; "
           "sets the defaults (and the fit's starting point)", ("simulate", "runs") + FIT, None),
    Option("pa_time", "--pa-time", "pa_time_s", "float", None, "(-inf, inf)",
           "PA onset in the data [s] (default: the file's pa_time_s column, else 0)", FIT + COND + (ENERGY,), "fit",
           required=(ENERGY,), variants=(variant(ENERGY, help="photoactivation time [s]; baseline = mean before it"),)),
    Option("decay", "--decay", "decay", "path", None, None,
           "displacement decay profile CSV (distance_um, displacement_um) to fit l_p", FIT, "fit"),
    Option("condition", "--condition", "condition", "str", None, None,
           "use only this condition of a long table", FIT, "fit"),
    Option("free_background", "--free-background", "free_background", "bool", False, None,
           "refit sigma_back jointly with the PA parameters", FIT, "fit"),
    Option("absolute_sigma", "--absolute-sigma", "absolute_sigma", "bool", False, None,
           "treat std/sem as absolute errors (default: relative weights, covariance scaled by reduced chi²)", FIT,
           "fit"),
    Option("select", "--select", "select", "bool", False, None,
           "fit every model × profile combination that can be fitted and rank by AIC (batch: per cell and per condition)", FIT,
           "fit"),
    Option("baseline_drift", "--baseline-drift", "baseline_drift", "str", "none", ("none", "linear"),
           "linear: a linear trend of U_s in time fitted jointly (with sigma_back), reported with its error",
           FIT + COND, "fit"),
    Option("time_col", "--time-col", "time_col", "str", None, None,
           "data: the time column by its name in the file, e.g. 'Time (min)' (docs/formats.md)", FIT + (ENERGY,), "fit"),
    Option("energy_col", "--energy-col", "energy_col", "str", None, None,
           "data: the strain-energy column by its name in the file, e.g. 'Energy (J)'", FIT + (ENERGY,), "fit"),
    Option("time_unit", "--time-unit", "time_unit", "str", None, None,
           "data: unit of a time column whose name carries none: s, ms, min, h or frame", FIT + (ENERGY,), "fit"),
    Option("energy_unit", "--energy-unit", "energy_unit", "str", None, None,
           "data: unit of an energy column whose name carries none: J, mJ, uJ, nJ, pJ, fJ or aJ", FIT + (ENERGY,), "fit"),
    Option("frame_interval", "--frame-interval", "frame_interval_s", "float", None, "(0, inf)",
           "data: seconds per frame, for a frame column [s]", FIT + (ENERGY,) + MAP_READ, "fit",
           variants=tuple(variant(c, help="maps: seconds per frame of a stack (time_s = frame x interval) [s]")
                          for c in MAP_READ)),
    Option("columns", "--columns", "columns", "str", None, None,
           "data: column names of a header-less file, comma-separated (e.g. time_min,strain_energy_J)", FIT + (ENERGY,), "fit"),
    Option("retry_failed", "--retry-failed", "retry_failed", "bool", False, None,
           "fit again the cells recorded as failed", ("batch",), "fit"),
    Option("conditions", "--conditions", "conditions", "path", None, None,
           "per-condition pattern/area/lp/... ([conditions.NAME] tables, MAP.toml)", ("batch",), "fit"),
    # optocell analyze: the experiment-side analyses (Fig. S1)
    Option("mask", "--mask", "mask_image", "path", None, None,
           "cell mask image (non-zero = cell); decay: the cell outline instead of --pattern (needs --pixel-size)",
           (DECAY, ACTIN, ADHESION, MAP_INFO, MAP_ENERGY), "analysis", required=(ADHESION,),
           variants=tuple(variant(c, help="cell mask (PNG/TIFF/npy, non-zero = cell) at the map's resolution or "
                                  "covering its field of view; holes are filled") for c in (MAP_INFO, MAP_ENERGY))),
    Option("polygon", "--polygon", "polygon_file", "path", None, None,
           "cell outline as polygon CSV (x_um,y_um) or NPY (N,2), instead of --pattern", (DECAY,), "analysis"),
    Option("center", "--center", "center_um", "xy", (0.0, 0.0), None,
           "pattern centre X,Y [µm] (write --center=-3,2 for negative values)", (DECAY,), "analysis"),
    Option("origin", "--origin", "origin_um", "xy", "center", ("center", "lower_left"),
           "mask coordinates: center, lower_left or X,Y of the image centre [µm]", (DECAY,), "analysis"),
    Option("bin", "--bin", "bin_um", "float", None, "(0, inf)", "distance bin width [µm] (default: grid spacing)",
           (DECAY,), "analysis"),
    Option("max_distance", "--max-distance", "max_distance_um", "float", None, "(0, inf)",
           "use only points within this distance of the edge [µm]", (DECAY,), "analysis"),
    Option("metric", "--metric", "metric", "str", None, None,
           "per-cell value compared across conditions (default: order_parameter for actin, area_um2 for adhesion)",
           (ENERGY, IMAGES), "analysis",
           variants=(variant(ENERGY, allowed=("increase_pJ", "relative_increase", "baseline_pJ", "peak_pJ"),
                             default="increase_pJ", help="per-cell metric compared by ANOVA/Tukey"),)),
    Option("kind", "--kind", "kind", "str", None, ("actin", "adhesion"), "which per-cell analysis to run",
           (IMAGES, "cache"), "analysis", required=(IMAGES,),
           variants=(variant("cache", type="list", allowed=CACHE_KINDS, spec="command",
                             help="only these kinds of entries; repeatable or comma-separated"),)),
    Option("sigma", "--sigma", "sigma_px", "float", 2.0, "(0, inf)", "actin: structure-tensor window σ [px]",
           (ACTIN, IMAGES), "analysis"),
    Option("weighting", "--weighting", "weighting", "str", "coherence", ("coherence", "none"),
           "actin: order parameter weighting", (ACTIN, IMAGES), "analysis"),
    Option("threshold", "--threshold", "threshold", "str", "otsu", None,
           "adhesion: otsu, li, triangle or a number (background-subtracted intensity)", (ADHESION, IMAGES),
           "analysis"),
    Option("background", "--background", "background", "float", 0.0, "(-inf, inf)",
           "adhesion: intensity subtracted before integrating", (ADHESION, IMAGES), "analysis"),
    # -- maps: reading and measuring (issue 18)
    Option("map_pixel_size", "--map-pixel-size", "map_pixel_size_um", "float", None, "(0, inf)",
           "maps: grid spacing of the maps [µm] (pyTFM output and stacks without metadata)", MAP_READ, "command"),
    Option("bead_pixel_size", "--bead-pixel-size", "bead_pixel_size_um", "float", None, "(0, inf)",
           "maps: µm per pixel of the bead images, for displacements in pixels [µm]", MAP_READ, "command"),
    Option("traction_unit", "--traction-unit", "traction_unit", "str", None, ("Pa", "kPa"),
           "maps: unit of a stack's traction arrays (pyTFM and .mat: Pa)", MAP_READ, "command"),
    Option("displacement_unit", "--displacement-unit", "displacement_unit", "str", None, ("px", "um", "m"),
           "maps: unit of a stack's displacement arrays (px needs --bead-pixel-size)", MAP_READ, "command"),
    Option("stack_cell", "--cell", "stack_cell", "int", None, "[0, inf)",
           "maps: which cell of a (y, x, t, cell) stack (index along the last axis)", MAP_READ, "command"),
    Option("noise", "--noise", "noise", "float", 0.02, "[0, inf)",
           "synth: displacement noise, standard deviation as a fraction of the largest displacement", (MAP_SYNTH,),
           "command"),
    Option("tikhonov", "--tikhonov", "tikhonov", "float", 0.0, "[0, inf)",
           "synth: Tikhonov parameter of the FTTC inverse (dimensionless, see docs/maps.md)", (MAP_SYNTH,), "command"),
    Option("map_format", "--format", "map_format", "str", None, ("npz", "pytfm", "npy", "tiff", "mat", "csv"),
           "synth: output format (default: from the --out suffix, .npz when none)", (MAP_SYNTH,), "command"),
    # output
    Option("out", "--out", "out", "path", None, None, "output folder (see the command's description for its files)",
           ("static", "simulate", "analytic", "fit", "batch", "sweep", "demo", "rerun") + PAT + ANALYZE + REPRO
           + (MAP_ENERGY, MAP_SYNTH),
           "output", required=("batch", "sweep", SAMPLES, MAP_SYNTH) + PAT, defaults=(("demo", "optocell-demo"),),
           variants=(variant("pattern export", help="output file (.geojson); a file, not a folder"),
                     variant("rerun", help="write the results here instead of the recorded --out folder"),
                     variant(MAP_ENERGY, help="output folder: energy.csv (one row per frame) and energy.json"),
                     variant(MAP_SYNTH, help="output file or prefix of the synthetic maps (format: --format)"))),
    Option("overwrite", "--overwrite", "overwrite", "bool", False, None,
           "replace the output of an earlier run in --out; files optocell did not write are kept",
           ("static", "simulate", "analytic", "fit", "batch", "sweep", "demo", "rerun") + PAT + ANALYZE + REPRO
           + (MAP_ENERGY, MAP_SYNTH), "output",
           # reliability (issue 20 item 3): pattern export and map synth refuse an existing file without it
           variants=(variant("pattern export", help="replace an existing --out file"),
                     variant(MAP_SYNTH, help="replace existing files of the --out name"),
                     variant("rerun", help="passed on to the rerun command"))),
    Option("force", "--force", "force", "bool", False, None,
           "run even if the mesh or image is estimated not to fit in memory",
           ("static", "simulate", "fit", "batch", "sweep", "init", "pattern show") + ANALYZE[:-1], "output",
           variants=(variant("init", help="overwrite an existing file"),)),
    Option("json", "--json", "json", "bool", False, None, "print the result as one JSON object",
           ("static", "simulate", "analytic", "fit", "batch", "sweep", "demo", "cache") + PAT + ANALYZE + REPRO
           + MAP_READ, "output",
           variants=(variant("reproduce", help="print the rows as a JSON list (each with section, quantity, paper, "
                                               "optocell, rel_diff, status, note, ...)"),)),
    Option("seed", "--seed", "seed", "int", 1, "[0, inf)", "noise seed for the synthetic data", ("demo", MAP_SYNTH),
           "command"),
    Option("for_command", "--for", "for_command", "str", "simulate", ("simulate", "static"),
           "which command the template is for", ("init", "validate-config"), "command",
           variants=(variant("validate-config", allowed=("simulate", "static", "sweep", "conditions"), default=None,
                             help="what the file is for (default: from its tables: [simulate]/[static], [sweep], "
                                  "[conditions.*])"),)),
    Option("verify", "--verify", "verify", "bool", False, None, "info: also read every entry and check its checksum",
           ("cache",), "command"),
    Option("fields", "--fields", "fields", "bool", False, None,
           "write displacement/traction/stress fields over time (XDMF)", ("simulate",), "output"),
    Option("fields_every", "--fields-every", "fields_every", "int", 10, "[1, inf)", "with --fields: write every N-th step",
           ("simulate",), "output"),
    Option("no_plot", "--no-plots", "no_plot", "bool", False, None,
           "do not draw or write the PNG figures (scripted runs: no matplotlib import); alias --no-plot",
           ("static", "simulate", "fit", "batch", "sweep") + REPRO, "output", aliases=("--no-plot",)),
    Option("no_progress", "--no-progress", "no_progress", "bool", False, None,
           "no progress bar (bars are drawn on stderr only when it is a terminal); alias --quiet",
           ("simulate", "fit", "batch", "sweep") + REPRO, "output", aliases=("--quiet",)),
    # --- records helper (issue 19 item 5): figures for people ---
    Option("time_axis", "--time-axis", "time_axis", "str", "s", ("s", "min", "pa"),
           "time axis of the figures: s, min, or pa (seconds relative to the PA onset)",
           ("simulate", "fit", "batch"), "output"),
    # -- reproduce (issue 23)
    Option("section", "--section", "sections", "list", None, REPRO_SECTIONS,
           "sections of the supplement to reproduce, the flag repeated or comma-separated (default: all; 8 is "
           "Table 1 with Section 8, S1 the Fig. S1 analyses)", REPRO, "command"),
    # engine
    Option("scheduler", "--scheduler", "scheduler", "str", None, None,
           "'local' (Dask LocalCluster), tcp://HOST:PORT (running Dask scheduler) or 'serial'; default: local "
           "processes", ("batch", "sweep"), "engine"),
    Option("workers", "--workers", "workers", "int", None, "[1, inf)",
           "worker processes (default: all CPUs; 1 = in this process)", ("batch", "sweep"), "engine"),
]

# -- maps: fitting (issue 18) -----------------------------------------------------------------
#: ``optocell map fit`` (cli/map_fit.py) and ``--map-grid`` of static/simulate. The new rows come
#: first; then the existing rows map fit shares, each with what it means there (a variant).
MAP_FIT = "map fit"
OPTIONS += [
    Option("fit_region", "--fit-region", "fit_region_image", "path", None, None,
           "map fit: mask of the pixels whose residual counts (default: the cell mask grown by the resolution)",
           (MAP_FIT,), "command"),
    Option("compare", "--compare", "compare", "str", "traction", ("traction", "displacement"),
           "map fit: compare the blurred model traction with the measured traction, or its substrate displacement "
           "(finite-thickness forward) with the measured displacement", (MAP_FIT,), "command"),
    Option("map_resolution", "--map-resolution-um", "map_resolution_um", "float", None, "[0, inf)",
           "map fit: width of the resolution kernel [µm] (Gaussian σ or box side; default: fitted with "
           "--compare traction, none with displacement)", (MAP_FIT,), "command"),
    Option("map_kernel", "--map-kernel", "map_kernel", "str", "gaussian", ("gaussian", "box"),
           "map fit: resolution kernel, gaussian or box (a PIV interrogation window)", (MAP_FIT,), "command"),
    Option("offset", "--offset", "offset_um", "xy", None, ("fit",),
           "map fit: pattern centre in the map frame X,Y [µm] or 'fit' (default: fitted for --pattern, none "
           "for a pattern traced from --mask)", (MAP_FIT,), "command"),
    Option("rotation", "--rotation", "rotation_deg", "str", None, None,
           "map fit: pattern rotation [degrees, counter-clockwise] or 'fit' (default 0)", (MAP_FIT,), "command"),
    Option("lp_range", "--lp-range", "lp_range_um", "xy", (1.0, 30.0), None,
           "map fit: LO,HI range of l_p trials [µm]", (MAP_FIT,), "command"),
    Option("dynamic", "--dynamic", "dynamic", "law", None, None,
           "map fit of a stack: also fit this time-dependent law to the map-fitted stress (see docs/maps.md)",
           (MAP_FIT,), "command"),
    Option("map_grid", "--map-grid", "map_grid_um", "float", None, "(0, inf)",
           "write the model's traction and substrate displacement maps on a grid of this spacing [µm] "
           "(maps.npz and a pyTFM prefix in --out)", ("static", "simulate"), "output"),
]
_MAP_FIT_SHARED = {
    "pattern": dict(default=None, help="micropattern name, placed by --offset/--rotation (default: the "
                                       "pattern traced from --mask)"),
    "area": dict(default=None), "size": {}, "aspect": {}, "inner_radius": {}, "arm_width": {},
    "hazard_outline": {}, "pattern_file": {}, "mesh_size": {}, "mesh_grading": {},
    "lp": dict(default=None, help="fix l_p [µm] (default: fitted in --lp-range)"),
    "motor": dict(type="str", default="isotropic",
                  help="isotropic, aic:free (fits A), tensor:free (fits the tensor), or a fixed motor spec"),
    "E_c": {}, "nu_c": {}, "h_c": {},
    "E_s": dict(default=None, help="substrate Young's modulus as the TFM used it [kPa] (required)"),
    "nu_s": {}, "h_s": dict(default=None, help="substrate thickness as the TFM used it [µm] (default: half-space)"),
    "mask": dict(help="cell mask (PNG/TIFF/npy, non-zero = cell) on the map's field of view: the pattern "
                      "(unless --pattern) and the tension average"),
    "profile": dict(default=None, help="with --dynamic: the PA stress profile"),
    "pa_time": dict(help="with --dynamic: PA onset [s] (default 0)"),
    "frame_interval": dict(help="maps: seconds per frame of a stack [s]"),
    "map_pixel_size": {}, "bead_pixel_size": {}, "traction_unit": {}, "displacement_unit": {}, "stack_cell": {},
    "out": dict(help="output folder: map_fit.json, maps.npz, map_fit.png (stacks: sigma_t.csv)"),
    "overwrite": {}, "json": {}, "no_plot": {}, "no_progress": {},
}
OPTIONS = [o if o.name not in _MAP_FIT_SHARED or MAP_FIT in o.commands else dataclasses.replace(
    o, commands=o.commands + (MAP_FIT,),
    variants=o.variants + ((variant(MAP_FIT, **_MAP_FIT_SHARED[o.name]),) if _MAP_FIT_SHARED[o.name] else ()))
    for o in OPTIONS]
# -- end of maps: fitting

#: command-line switches: not config keys, not run inputs
CLI_ONLY = ("out", "overwrite", "force", "json", "no_plot", "no_progress", "scheduler", "workers",
            "for_command", "verify", "time_axis")

BY_NAME = {o.name: o for o in OPTIONS}
BY_KEY = {o.key: o for o in OPTIONS}
#: field names used by library messages that are not a row name or key
LIBRARY_NAMES = {"d": "bond_spacing", "grading": "mesh_grading", "outline": "hazard_outline",
                 "hazard outline": "hazard_outline", "sigma_back_kPa": "sigma_back", "pa-time": "pa_time",
                 "no_plots": "no_plot",
                 # maps (issue 18): the keyword arguments of optocell.io.maps.read_maps
                 "map_pixel_um": "map_pixel_size", "bead_pixel_um": "bead_pixel_size", "cell": "stack_cell"}


def options_for(command: str) -> list:
    """The rows of ``command`` (a subcommand or ``runs``/``conditions``), in table order, as
    the command sees them (:meth:`Option.for_command`).

    Examples
    --------
    >>> [o.flag for o in options_for("analytic")][:3]
    ['--area', '--radius', '--lp']
    """
    return [o.for_command(command) for o in OPTIONS if command in o.commands]


def lookup(field: str, command: Optional[str] = None) -> Optional[Option]:
    """The row a field name refers to: its name, key (``area_um2``), flag (``--area``) or a
    library name (``d``); ``None`` if none (or not an option of ``command``).

    Examples
    --------
    >>> lookup("sigma_back_kPa").name, lookup("--nu-c").name, lookup("d").name
    ('sigma_back', 'nu_c', 'bond_spacing')
    """
    f = field.strip()
    o = BY_NAME.get(f) or BY_KEY.get(f)
    if o is None:
        g = f.lstrip("-").replace("-", "_")
        o = BY_NAME.get(g) or BY_KEY.get(g) or BY_NAME.get(LIBRARY_NAMES.get(f, LIBRARY_NAMES.get(g, "")))
    if o is not None and command is not None:
        return o.for_command(command) if command in o.commands else None
    return o


def defaults(command: str) -> dict:
    """``{name: default}`` of every option of ``command``."""
    return {o.name: o.default_for(command) for o in options_for(command)}
