"""Resolved fit settings: the option values of ``optocell fit``/``batch`` → :class:`FitOptions`.

One resolution for ``fit``, every condition of a ``batch`` and the library: defaults < preset
< explicit values (the preset rule of :mod:`optocell.specs.spec`), then

* motor unset → the pattern's own (:func:`optocell.fit.presets.default_motor`: ``y`` for
  discs and donuts, ``default`` = Eq. 31 for the hazard);
* the law and profile must be fittable (:func:`optocell.fit.photoactivation.check_law`);
* l_p: given (a number, or ``series``: the effective l_p of 1/Y = 1/Y_s + 1/Y_a of the
  model the fit builds), or fitted from a decay profile, or the preset's; an explicit l_p
  and a decay profile together are an error;
* the preset's PA parameters are the starting point when its profile is the one fitted.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from typing import Mapping, Optional

from ..errors import InputError
from ..params import DEFAULT_AREA_UM2

__all__ = ["RESULT_VERSION", "SYSTEM_NAMES", "READ_NAMES", "START_KEYS", "FitOptions", "PATTERN_OPTIONS",
           "pattern_options", "series_lp_um", "fit_options", "fit_settings", "fit_system_values", "fit_pattern",
           "check_fit_pattern", "fit_trace", "require_lp", "fit_options_from"]

#: bump when the per-cell result layout or the fit procedure of the batch changes
RESULT_VERSION = 3  # 2: model options, local PA, pulses, drift, curves, --select; 3: the system's geometry

#: option rows that shape the fitted system beyond pattern (+ pattern_options), area, l_p, motor
#: (+ pa_motor) and mesh size (every model option of static/simulate, local PA)
SYSTEM_NAMES = ("E_c", "eta_c", "nu_c", "h_c", "E_s", "nu_s", "h_s", "L_c", "k_a", "bond_spacing", "mesh_grading",
                "pa_region")
#: data-reading options (optocell.fit.columns.ReadOptions fields)
READ_NAMES = (("time_col", "time_col"), ("energy_col", "energy_col"), ("time_unit", "time_unit"),
              ("energy_unit", "energy_unit"), ("frame_interval", "frame_interval_s"), ("columns", "columns"))

START_KEYS = ("sigma0_kPa", "t_act_s", "t_rel_s", "tau_act_s", "tau_rel_s")


@dataclass(frozen=True)
class FitOptions:
    """Resolved fit options for one curve or condition (plain values; all in lab units).

    >>> FitOptions(lp_um=2.65).to_dict()["area_um2"]
    1000.0
    """

    pattern: str = "disc"
    area_um2: float = DEFAULT_AREA_UM2
    lp_um: Optional[float] = None
    lp_stderr_um: Optional[float] = None
    lp_source: str = "given"
    motor: object = "y"
    model: str = "kelvin-voigt"
    profile: str = "double-sigmoid"
    pa_time_s: Optional[float] = None
    mesh_size_um: Optional[float] = None
    dt_max_s: float = 1.0
    free_background: bool = False
    absolute_sigma: bool = False
    start: Optional[tuple] = None  # ((name, value), ...) starting values (from a preset)
    #: ((name, value), ...) further pattern options (size, arm_width, aspect, pattern_file, ...)
    pattern_options: Optional[tuple] = None
    pa_motor: object = None  #: orientation of the PA stress (None: the motor's)
    system: tuple = ()  #: ((name, value), ...) mechanics, mesh grading, PA region (SYSTEM_NAMES)
    pulse_onsets_s: Optional[tuple] = None  #: a pulse train's onsets [s] (one shared profile)
    drift: str = "none"  #: baseline drift model: none or linear
    select: bool = False  #: also fit and rank every (law, profile) combination
    read: tuple = ()  #: ((ReadOptions field, value), ...) how the data files are read

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d["start"] = None if self.start is None else dict(self.start)
        d["system"] = dict(self.system)
        d["read"] = dict(self.read)
        d["pulse_onsets_s"] = None if self.pulse_onsets_s is None else list(self.pulse_onsets_s)
        return d

    @classmethod
    def from_dict(cls, d: Mapping) -> "FitOptions":
        """Inverse of :meth:`to_dict` (what a batch worker receives)."""
        kw = {k: d[k] for k in cls.__dataclass_fields__ if k in d}
        for k in ("start", "system", "read"):
            if isinstance(kw.get(k), Mapping):
                kw[k] = tuple(kw[k].items())
        for k in ("pattern_options",):
            if isinstance(kw.get(k), list):
                kw[k] = tuple(tuple(x) for x in kw[k])
        if kw.get("pulse_onsets_s") is not None:
            kw["pulse_onsets_s"] = tuple(kw["pulse_onsets_s"])
        return cls(**kw)

    def read_options(self):
        """The :class:`~optocell.fit.columns.ReadOptions` of these options."""
        from ..fit.columns import ReadOptions

        return ReadOptions(**dict(self.read))

    @property
    def start_dict(self) -> Optional[dict]:
        return None if self.start is None else dict(self.start)

    def sha256(self, pa_time_s="option") -> str:
        """Hash of every option and the optocell version; ``pa_time_s`` replaces the PA-onset
        option by a cell's effective onset (so ``--pa-time 0`` and the default 0 s agree)."""
        from .. import __version__
        from ..mesh import MESHER_VERSION

        d = self.to_dict()
        if pa_time_s != "option":
            d["pa_time_s"] = pa_time_s
        payload = {"options": d, "optocell": __version__, "mesher": MESHER_VERSION, "result_version": RESULT_VERSION}
        return hashlib.sha256(json.dumps(payload, sort_keys=True, default=str).encode()).hexdigest()

    def cell_sha256(self, cell) -> str:
        """The options hash for one cell (with its effective PA onset)."""
        if self.pa_time_s is None:
            pa = 0.0 if cell.pa_time_s is None else cell.pa_time_s
        elif cell.pa_time_s is None or abs(self.pa_time_s - cell.pa_time_s) <= 1e-9 * max(1.0, abs(cell.pa_time_s)):
            pa = self.pa_time_s
        else:
            pa = ("conflict", self.pa_time_s, cell.pa_time_s)
        return self.sha256(pa_time_s=pa)


#: pattern options beyond name and area that a fit passes to the pattern builder
PATTERN_OPTIONS = ("size", "aspect", "inner_radius", "arm_width", "hazard_outline", "pattern_file", "pattern_image",
                   "outline_image", "pixel_size")
_FILE_OPTIONS = ("pattern_file", "pattern_image", "outline_image")


def pattern_options(v: dict) -> Optional[tuple]:
    """The set pattern options of resolved values as sorted ``((name, value), ...)`` (None if
    none); a pattern file also contributes the SHA-256 of its content (so a batch refits when
    the file changes)."""
    from pathlib import Path

    d = {k: v[k] for k in PATTERN_OPTIONS if v.get(k) is not None}
    for k in _FILE_OPTIONS:
        if d.get(k) and Path(d[k]).is_file():
            d[f"{k}_sha256"] = hashlib.sha256(Path(d[k]).read_bytes()).hexdigest()
    return tuple(sorted(d.items())) or None


def series_lp_um(values: Optional[Mapping] = None) -> float:
    """The l_p with 1/Y = 1/Y_s + 1/Y_a of the model a fit builds from ``values`` (its cell,
    substrate and adhesion options; the defaults where unset): the l_p its system uses."""
    from . import table as T
    from .build import build_model

    v = T.defaults("simulate")
    v.update({n: values[n] for n in SYSTEM_NAMES if values and values.get(n) is not None})
    v["lp"] = "series"
    return float(build_model(v).penetration_length)


def fit_options(run, decay=None) -> FitOptions:
    """The :class:`FitOptions` of a resolved ``fit``/``batch`` :class:`~optocell.specs.RunSpec`.

    ``decay``: a ``(distance_um, displacement_um)`` pair to fit l_p from (default: read the
    run's ``decay`` file, if any).
    """
    return fit_settings(run, decay)[0]


def fit_settings(run, decay=None) -> tuple:
    """``(FitOptions, DecayFit or None)``: as :func:`fit_options`, plus the decay-profile fit
    that gave l_p (if any)."""
    from ..fit import presets
    from ..fit.photoactivation import check_law, check_profile
    from .build import parse_onsets

    v = run.values()
    pat, area = v["pattern"], float(v["area"])
    motor = v["motor"] if v["motor"] is not None else presets.default_motor(pat)
    if v["motor"] is None and (v.get("pattern_file") or v.get("pattern_image")):
        motor = "default"  # the file's own default motor (isotropic unless the file says otherwise)
    law = check_law(v["model"])
    prof = check_profile(v["profile"])
    explicit = run.origin("lp") in ("given", "config")
    if explicit and v["lp"] is not None and (decay is not None or v.get("decay")):
        raise InputError("lp: give either an l_p or a decay profile (decay), not both")
    if decay is None and v.get("decay"):
        from ..fit.baseline import read_decay_profile

        decay = read_decay_profile(v["decay"])
    lp, lp_se, lp_source, dfit = _lp(v, explicit, decay, pat, area, run.origin("lp") == "preset" and run.preset)
    start = None
    if run.preset:
        pre = presets.get(run.preset)
        if pre["profile"] == prof:
            start = tuple((k, float(pre[k])) for k in START_KEYS)
    opts = FitOptions(pattern=pat, area_um2=area, lp_um=lp, lp_stderr_um=lp_se, lp_source=lp_source, motor=motor,
                      model=law, profile=prof, pa_time_s=v["pa_time"], mesh_size_um=v["mesh_size"],
                      dt_max_s=float(v["dt"]), free_background=bool(v["free_background"]),
                      absolute_sigma=bool(v["absolute_sigma"]), start=start,
                      pattern_options=pattern_options(v), pa_motor=v.get("pa_motor"), system=_system_values(v),
                      pulse_onsets_s=parse_onsets(v.get("pulse_onsets")), drift=str(v.get("baseline_drift") or "none"),
                      select=bool(v.get("select")),
                      read=tuple((f, v[n]) for n, f in READ_NAMES if v.get(n) is not None))
    if opts.read:
        opts.read_options()  # check the units and the frame interval now, naming the option
    return opts, dfit


def _system_values(v: Mapping) -> tuple:
    """The SYSTEM_NAMES values that differ from the simulate defaults (so that a fit with the
    defaults keeps its options hash)."""
    from . import table as T

    dflt = T.defaults("simulate")
    return tuple((n, v[n]) for n in SYSTEM_NAMES if n in v and v[n] is not None and v[n] != dflt.get(n))


def fit_system_values(opts: FitOptions) -> dict:
    """``{name: value}`` of every option the fitted system is built from (simulate defaults,
    then the fit's pattern, area, l_p, motor, mesh size and further options)."""
    from . import table as T

    v = T.defaults("simulate")
    v.update({"pattern": opts.pattern, "area": opts.area_um2, "lp": opts.lp_um, "motor": opts.motor,
              "mesh_size": opts.mesh_size_um})
    v.update(dict(opts.system))
    return v


def fit_pattern(opts: FitOptions):
    """The pattern a fit uses: its name (built by the trace) or, with pattern options (size, arm
    width, a pattern file, ...), the built pattern. ``check=True`` style callers (batch, before any
    cell runs) build it with :func:`check_fit_pattern`."""
    from . import build as B

    if not opts.pattern_options:
        return opts.pattern
    extra = {k: val for k, val in dict(opts.pattern_options).items() if not k.endswith("_sha256")}
    return B.build_pattern({"pattern": opts.pattern, "area": opts.area_um2, **extra})


def check_fit_pattern(opts: FitOptions) -> None:
    """Build the fit's pattern once (errors: one InputError naming the field), without meshing."""
    from ..patterns import make_pattern

    p = fit_pattern(opts)
    if isinstance(p, str):
        make_pattern(p, opts.area_um2)


def fit_trace(opts: FitOptions):
    """The energy trace of the system a fit uses: every model option (cell, substrate,
    adhesion, l_p), the pattern (and its options) and motor, the PA orientation, the mesh and a
    local PA region."""
    from ..fit.photoactivation import build_trace
    from . import build as B

    v = fit_system_values(opts)
    pattern = fit_pattern(opts)
    trace = build_trace(pattern, opts.area_um2, float(opts.lp_um), opts.motor, mesh_size_um=opts.mesh_size_um,
                        model=B.build_model(v), pa_region=B.build_pa_region(v, pattern if hasattr(pattern, "param") else None), mesh_grading=v.get("mesh_grading"),
                        pa_motor=opts.pa_motor)
    system = getattr(trace, "system", None)
    if system is not None and abs(system.model.penetration_length / float(opts.lp_um) - 1) > 1e-9:
        raise RuntimeError(f"the fit reports l_p = {opts.lp_um:g} µm but its system uses "
                           f"{system.model.penetration_length:g} µm")  # one l_p: the one reported is the one used
    return trace


def _lp(v: Mapping, explicit: bool, decay, pattern: str, area: float, preset):
    """``(l_p, stderr, source, DecayFit or None)``; ``preset``: its name if l_p came from it."""
    lp = v["lp"]
    if lp == "series" and (explicit or decay is None):
        return series_lp_um(v), None, "series (1/Y = 1/Y_s + 1/Y_a)", None
    if explicit and lp is not None:
        return float(lp), None, "given", None
    if decay is not None:
        from ..fit import baseline as B

        radius = math.sqrt(area / math.pi) if pattern == "disc" else None
        fit = B.fit_lp_from_decay(decay[0], decay[1], pattern=pattern, radius_um=radius)
        return fit.lp_um, fit.lp_stderr_um, f"decay profile ({fit.method})", fit
    if lp is not None:
        return float(lp), None, f"preset {preset}" if preset else "given", None
    return None, None, "given", None


def require_lp(opts: FitOptions, condition: Optional[str] = None) -> None:
    """l_p must be known: the baseline energy alone cannot fix both l_p and σ_back."""
    if opts.lp_um is None:
        where = f" for condition {condition!r}" if condition is not None else ""
        raise InputError(f"lp: required{where}: the baseline energy alone cannot fix both l_p and sigma_back "
                         "(U_s = sigma_back² · U_unit(l_p) for any l_p); give l_p, a displacement decay profile "
                         "(decay), a preset or lp in the conditions map")


#: FitOptions field names that are not a table name or key
_FIELD_NAMES = {"dt_max_s": "dt"}


def fit_options_from(values: Mapping, command: str = "batch", decay=None) -> FitOptions:
    """:func:`fit_options` from ``{name or key: value}`` (e.g. ``{"area_um2": 500, "lp_um": 2.65}``)."""
    from .check import check_values
    from .spec import RunSpec

    vals = {_FIELD_NAMES.get(k, k): v for k, v in values.items()}
    if decay is None and vals.get("decay") is not None and not isinstance(vals["decay"], (str, bytes)) and \
            not hasattr(vals["decay"], "__fspath__"):
        decay = vals.pop("decay")
    given = check_values({k: v for k, v in vals.items() if v is not None}, command)
    return fit_options(RunSpec.resolve(command, given), decay=decay)
