"""The resolved options record of one fit: the option values of ``optocell fit``/``batch`` → :class:`FitOptions`.

One record for ``fit``, every condition of a ``batch`` and the library (built by
:func:`optocell.specs.assemble.fit_problem`, l_p by :func:`optocell.specs.lp.resolve_lp`):
defaults < preset < explicit values (the preset rule of :mod:`optocell.specs.spec`), then

* motor unset → the pattern's own (:func:`optocell.presets.default_motor`: ``y`` for
  discs and donuts, ``default`` = Eq. 31 for the hazard);
* the law and profile must be fittable (:func:`fit_law`, :func:`fit_profile`);
* the preset's PA parameters are the starting point when its profile is the one fitted.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from typing import Mapping, Optional

from ..errors import InputError
from . import table as T

__all__ = ["FitOptions", "options_record", "fit_law", "fit_profile", "pattern_options", "RESULT_VERSION",
           "SYSTEM_NAMES", "READ_NAMES", "PATTERN_OPTIONS", "START_KEYS"]

#: bump when the per-cell result layout or the fit procedure of the batch changes
RESULT_VERSION = 3  # 2: model options, local PA, pulses, drift, curves, --select; 3: the system's geometry

_FIT_ROWS = T.options_for("fit")
#: option rows that shape the fitted system beyond pattern (+ pattern_options), area, l_p, motor
#: (+ pa_motor) and mesh size: every mechanics row of the model spec, the mesh grading and local PA
SYSTEM_NAMES = tuple(o.name for o in _FIT_ROWS if o.spec == "model" and o.name not in ("lp", "motor", "pa_motor")) \
    + ("mesh_grading", "pa_region")
#: data-reading options as ``(row name, optocell.fit.columns.ReadOptions field = the row's key)``
#: (the data options ``analyze energy`` shares, but not the PA onset)
READ_NAMES = tuple((o.name, o.key) for o in _FIT_ROWS
                   if o.spec == "fit" and T.ENERGY in o.commands and o.name != "pa_time")
#: pattern options beyond name and area that a fit passes to the pattern builder (geometry rows)
PATTERN_OPTIONS = tuple(o.name for o in _FIT_ROWS if o.spec == "geometry"
                        and o.name not in ("pattern", "area", "mesh_size", "mesh_grading"))
_D = T.defaults("fit")

START_KEYS = ("sigma0_kPa", "t_act_s", "t_rel_s", "tau_act_s", "tau_rel_s")


@dataclass(frozen=True)
class FitOptions:
    """Resolved fit options for one curve or condition (plain values; all in lab units).

    >>> FitOptions(lp_um=2.65).to_dict()["area_um2"]
    1000.0
    """

    pattern: str = _D["pattern"]
    area_um2: float = _D["area"]
    lp_um: Optional[float] = _D["lp"]
    lp_stderr_um: Optional[float] = None
    lp_source: str = "given"
    motor: object = T.BY_NAME["motor"].default
    model: str = _D["model"]
    profile: str = _D["profile"]
    pa_time_s: Optional[float] = _D["pa_time"]
    mesh_size_um: Optional[float] = _D["mesh_size"]
    dt_max_s: float = _D["dt"]
    free_background: bool = _D["free_background"]
    absolute_sigma: bool = _D["absolute_sigma"]
    start: Optional[tuple] = None  # ((name, value), ...) starting values (from a preset)
    #: ((name, value), ...) further pattern options (size, arm_width, aspect, pattern_file, ...)
    pattern_options: Optional[tuple] = None
    pa_motor: object = None  #: orientation of the PA stress (None: the motor's)
    system: tuple = ()  #: ((name, value), ...) mechanics, mesh grading, PA region (SYSTEM_NAMES)
    pulse_onsets_s: Optional[tuple] = None  #: a pulse train's onsets [s] (one shared profile)
    drift: str = _D["baseline_drift"]  #: baseline drift model: none or linear
    select: bool = _D["select"]  #: also fit and rank every (law, profile) combination
    read: tuple = ()  #: ((optocell.fit.columns.ReadOptions field, value), ...) how the data files are read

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


def options_record(run, lp) -> FitOptions:
    """The record of a resolved run with its resolved l_p (``lp``: an :class:`~optocell.specs.lp.LpChoice`)."""
    from .. import presets
    from .build import parse_onsets

    v = run.values()
    pat = v["pattern"]
    motor = v["motor"] if v["motor"] is not None else presets.default_motor(pat)
    if v["motor"] is None and (v.get("pattern_file") or v.get("pattern_image")):
        motor = "default"  # the file's own default motor (isotropic unless the file says otherwise)
    prof = fit_profile(v["profile"])
    start = None
    if run.preset:
        pre = presets.get(run.preset)
        if pre["profile"] == prof:
            start = tuple((k, float(pre[k])) for k in START_KEYS)
    opts = FitOptions(pattern=pat, area_um2=float(v["area"]), lp_um=lp.lp_um, lp_stderr_um=lp.stderr_um,
                      lp_source=lp.source, motor=motor, model=fit_law(v["model"]), profile=prof,
                      pa_time_s=v["pa_time"], mesh_size_um=v["mesh_size"], dt_max_s=float(v["dt"]),
                      free_background=bool(v["free_background"]), absolute_sigma=bool(v["absolute_sigma"]),
                      start=start, pattern_options=pattern_options(v), pa_motor=v.get("pa_motor"),
                      system=_system_values(v), pulse_onsets_s=parse_onsets(v.get("pulse_onsets")),
                      drift=str(v.get("baseline_drift") or "none"), select=bool(v.get("select")),
                      read=tuple((f, v[n]) for n, f in READ_NAMES if v.get(n) is not None))
    return opts


# The names a fit accepts, from the core's law and profile objects (the specs do not import the fit
# layer; optocell.fit.photoactivation.check_law/check_profile say the same for the library's fits).
def fit_law(name: str) -> str:
    """The canonical name of a fittable law (aliases of :mod:`optocell.laws`); a law whose class
    sets ``fit_excluded`` (the viscous fluid) or an unknown name → InputError naming ``model``."""
    from ..laws import LAW_CLASSES, canonical_law

    try:
        key = canonical_law(name)
    except InputError:
        fittable = sorted(n for n, c in LAW_CLASSES.items() if not c.fit_excluded)
        raise InputError(f"model: unknown model {name!r}; choose one of {', '.join(fittable)}") from None
    if LAW_CLASSES[key].fit_excluded:
        raise InputError(f"model: {key} cannot be fitted; excluded: {LAW_CLASSES[key].fit_excluded}")
    return key


def fit_profile(name: str) -> str:
    """The canonical name of a fittable PA profile (:data:`optocell.activation.PROFILE_NAMES`)."""
    from ..activation import PROFILE_NAMES, canonical_profile

    try:
        key = canonical_profile(name)
    except InputError:
        key = None
    if key not in PROFILE_NAMES:
        raise InputError(f"profile: unknown PA profile {name!r}; choose one of {', '.join(PROFILE_NAMES)}")
    return key


def _system_values(v: Mapping) -> tuple:
    """The SYSTEM_NAMES values that differ from the simulate defaults (so that a fit with the
    defaults keeps its options hash)."""
    dflt = T.defaults("simulate")
    return tuple((n, v[n]) for n in SYSTEM_NAMES if n in v and v[n] is not None and v[n] != dflt.get(n))
