"""Photoactivation (PA) stress profiles σ_act(t) [kPa], supplement Section 7, Eqs. 32-34.

Every profile is a frozen dataclass that is callable on an array of times [s] (vectorised) and
returns the PA stress in kPa. Times are absolute; each profile carries its PA onset ``t0_s``
(default 0) and is identically zero for ``t < t0_s``. Inside a profile the times of Eqs. 32-34
are measured from the onset, ``t' = t - t0``:

* :class:`Rectangular` (Eq. 32): ``σ0`` for ``0 ≤ t' ≤ t_act`` (``t_act_s`` is a *duration*).
* :class:`Exponential` (Eq. 33, as in the supplement's FEniCS listing, lines 156-162):
  ``σ0 (1 - exp(-t'/τ_act))`` for ``0 ≤ t' ≤ t_act``, then an exponential decay with ``τ_rel``
  from the value reached at ``t' = t_act``.
* :class:`DoubleSigmoid` (Eq. 34 with ``t → t - t0``): ``σ0 · S((t'-t_act)/τ_act) ·
  (1 - S((t'-t_rel)/τ_rel))`` with the logistic ``S``; ``t_act_s`` and ``t_rel_s`` are the
  centres of the two sigmoids, measured from the onset.
* :class:`PulseTrain`: several pulses (any profiles, each with its own onset); stresses add.
* :class:`NoActivation`: σ_act ≡ 0.

Each profile has ``.name``, ``.params()`` (a dict whose keys carry units, e.g. ``sigma0_kPa``,
``t_act_s``) and ``.sigma_max_kPa``: the true peak of σ_act(t). For the double sigmoid the peak
is *below* σ0 when the two sigmoids overlap; it is found accurately from the unique root of
d/dt log σ_act (log σ_act is concave, since log S is concave), cross-checked on a dense grid.

Table 3/4 check (``tests/test_activation.py`` recomputes all 16 columns of the paper from the
printed, rounded parameters). The peaks of Eq. 34 round to the printed σ_max except for:

=====================  ================  ==============
column                 σ_max from Eq.34  printed σ_max
=====================  ================  ==============
Table 4 Disc 150 ms    1.84 kPa          1.9 kPa
Table 4 Disc 200 ms    1.75 kPa          1.8 kPa
Table 4 Hazard 10 ms   0.50 kPa          0.3 kPa
Table 4 Hazard 20 ms   0.61 kPa          0.5 kPa
Table 4 Hazard 50 ms   0.79 kPa          0.7 kPa
=====================  ================  ==============

The two disc columns are within the rounding of the printed parameters (σ0 is itself given to
one decimal); the three hazard columns are not explained by rounding (e.g. Hazard 10 ms would
need σ0 ≈ 0.54 kPa for σ_max = 0.3). The formula is *not* adjusted to match the table.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, fields, replace
from functools import cached_property
from typing import Any, ClassVar, Mapping

import numpy as np

from .errors import InputError

log = logging.getLogger(__name__)

__all__ = [
    "Rectangular",
    "Exponential",
    "DoubleSigmoid",
    "PulseTrain",
    "NoActivation",
    "make_profile",
    "profile_from_dict",
    "PROFILE_NAMES",
    "PROFILE_CLASSES",
    "PROFILE_ALIASES",
    "canonical_profile",
    "profile_class",
    "param_names",
]


# --------------------------------------------------------------------------- validation
def _finite(value, field: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{field}: expected a finite number, got {value!r}") from None
    if not math.isfinite(v):
        raise InputError(f"{field}: must be a finite number, got {value!r}")
    return v


def _nonneg(value, field: str, unit: str) -> float:
    v = _finite(value, field)
    if v < 0:
        raise InputError(f"{field}: must be a finite number ≥ 0 {unit}, got {value!r}")
    return v


def _positive(value, field: str, unit: str) -> float:
    v = _finite(value, field)
    if not v > 0:
        raise InputError(f"{field}: must be a finite number > 0 {unit}, got {value!r}")
    return v


def _set(obj, name: str, value: float) -> None:
    object.__setattr__(obj, name, value)


def _as_times(t_s) -> tuple[np.ndarray, bool]:
    t = np.asarray(t_s, dtype=float)
    return t, t.ndim == 0


def _ret(values: np.ndarray, scalar: bool):
    return float(values) if scalar else values


def _expit(x: np.ndarray) -> np.ndarray:
    """Logistic 1/(1 + e^-x) without overflow, to a few ulp of ``scipy.special.expit``.

    In numpy (not scipy.special, whose import costs ~0.1-0.4 s of every command that draws a
    profile): e = e^-|x| ≤ 1, then 1/(1+e) for x ≥ 0 and e/(1+e) for x < 0.
    """
    x = np.asarray(x, dtype=float)
    e = np.exp(-np.abs(x))
    return np.where(x >= 0.0, 1.0, e) / (1.0 + e)


def _bisect_decreasing(f, lo: float, hi: float, xtol: float = 1e-12) -> float:
    """Root of a strictly decreasing f on [lo, hi] with f(lo) > 0 > f(hi), by bisection.

    Used instead of ``scipy.optimize.brentq`` (importing scipy.optimize costs ~0.1 s of each
    ``simulate``); ~60 evaluations of a scalar reach xtol on the spans used here.
    """
    for _ in range(400):
        mid = 0.5 * (lo + hi)
        if hi - lo <= xtol + 4e-16 * abs(mid) or mid in (lo, hi):
            break
        if f(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


#: the profile classes by canonical name (filled by ``class X(_Profile, register=True)``)
_REGISTRY: dict[str, type] = {}
#: every accepted spelling → canonical name (each class's ``aliases``)
_ALIAS_TO_NAME: dict[str, str] = {}


class _Profile:
    """Shared behaviour of all profiles (mixin; subclasses are frozen dataclasses).

    A profile class is also its own fit parametrisation (used by :mod:`optocell.fit`, which
    never looks at the name): ``fit_names`` (internal parameters, with units), ``fit_bounds``,
    ``fit_from_internal`` / ``fit_to_internal`` / ``fit_transform`` (internal ↔ reported, the
    constructor's parameters), ``fit_guesses`` (starting values from features of the data's
    stress estimate), ``fit_scan_duration`` (the cost is piecewise constant in ``t_act_s``:
    scan it) and :meth:`sample` (σ_act on a simulation grid). Subclassing with
    ``register=True`` puts a class in the registry of names (:func:`profile_class`).
    """

    name: ClassVar[str] = ""
    aliases: ClassVar[tuple] = ()
    #: internal fit parameters (empty: not fittable); the first is σ0 [kPa]
    fit_names: ClassVar[tuple] = ()
    fit_scan_duration: ClassVar[bool] = False
    #: a composite (pulse train): built from a dict by :func:`profile_from_dict` only
    composite: ClassVar[bool] = False

    def __init_subclass__(cls, register: bool = False, **kw):
        super().__init_subclass__(**kw)
        if register:
            _REGISTRY[cls.name] = cls
            for a in (cls.name, *cls.aliases):
                _ALIAS_TO_NAME[a] = cls.name

    def params(self) -> dict:
        """Parameters as a dict; keys carry their units (``sigma0_kPa``, ``t_act_s``, ...)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def to_dict(self) -> dict:
        """``{"name": ..., **params()}``; inverse of :func:`profile_from_dict`."""
        return {"name": self.name, **self.params()}

    def with_onset(self, t0_s: float):
        """The same profile with PA onset moved to ``t0_s``."""
        return replace(self, t0_s=t0_s)

    def time_span_s(self) -> tuple[float, float]:  # pragma: no cover - overridden
        """(start, end) [s] outside of which σ_act is (numerically) zero."""
        raise NotImplementedError

    def sample(self, t_grid_s: np.ndarray, dt_s: float) -> np.ndarray:
        """σ_act [kPa] on a simulation grid of step ``dt_s`` (point values; see Rectangular)."""
        return np.asarray(self(t_grid_s), dtype=float)

    # -- construction --------------------------------------------------------------------
    @classmethod
    def parameter_names(cls, onset: bool = False) -> tuple[str, ...]:
        """Free parameters in constructor order; ``t0_s`` (the onset) only with ``onset``."""
        return tuple(f.name for f in fields(cls) if onset or f.name != "t0_s")

    @classmethod
    def from_params(cls, params: Mapping):
        """The profile from unit-carrying parameters, each name checked (``InputError``)."""
        allowed = [f.name for f in fields(cls)]
        unknown = [k for k in params if k not in allowed]
        if unknown:
            raise InputError(f"{unknown[0]}: not a parameter of the {cls.name} profile; allowed: "
                             f"{', '.join(allowed) or '(none)'}")
        missing = [n for n in cls.parameter_names() if n not in params]
        if missing:
            raise InputError(f"{missing[0]}: required by the {cls.name} profile ({', '.join(allowed)})")
        return cls(**params)

    @classmethod
    def unchecked(cls, t0_s: float, values) -> "_Profile":
        """The profile from already valid reported values (the fit's inner loop: no checks)."""
        obj = object.__new__(cls)
        for k, v in zip(cls.parameter_names(), values):
            object.__setattr__(obj, k, float(v))
        object.__setattr__(obj, "t0_s", float(t0_s))
        return obj

    @classmethod
    def unchecked_batch(cls, t0_s: float, rows: np.ndarray) -> "_Profile":
        """k profiles at once: each parameter a column (k, 1) of ``rows`` (k, p), so that
        ``sample`` on a time grid (N,) gives (k, N) (the fit's vectorised finite differences)."""
        obj = object.__new__(cls)
        for i, k in enumerate(cls.parameter_names()):
            object.__setattr__(obj, k, rows[:, i:i + 1])
        object.__setattr__(obj, "t0_s", float(t0_s))
        return obj

    # -- fit parametrisation (identity by default) ---------------------------------------
    @classmethod
    def fit_from_internal(cls, th: np.ndarray) -> np.ndarray:
        """Reported (constructor) values from the internal parameters θ."""
        return np.array(th, dtype=float)

    @classmethod
    def fit_to_internal(cls, reported: np.ndarray) -> np.ndarray:
        """θ from the reported values (inverse of :meth:`fit_from_internal`)."""
        return np.array(reported, dtype=float)

    @classmethod
    def fit_transform(cls) -> np.ndarray:
        """d(reported)/d(internal), a constant matrix (the map is linear)."""
        return np.eye(len(cls.fit_names))

    @classmethod
    def fit_bounds(cls, span_s: float, dt_s: float, sigma_max_kPa: float) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) of θ for ``span_s`` of data after PA, simulation step ``dt_s`` and an
        upper bound of σ0."""
        raise NotImplementedError(f"the {cls.name} profile cannot be fitted")

    @classmethod
    def fit_guesses(cls, f: Mapping) -> list[np.ndarray]:
        """Starting θ from features of the stress estimate (``peak`` [kPa]; ``t_up``,
        ``t_peak``, ``t_down``, ``t_end`` [s from onset]: half rise, peak, half fall, tenth;
        ``dt`` [s]), for five (width, time) scalings."""
        return [np.array(cls._fit_guess(f, a, b), dtype=float) for a, b in _GUESS_SCALINGS]

    @classmethod
    def _fit_guess(cls, f: Mapping, a: float, b: float) -> list:
        raise NotImplementedError


#: (width, time) scalings of the starting values of :meth:`_Profile.fit_guesses`
_GUESS_SCALINGS = ((1.0, 1.0), (0.6, 0.6), (1.6, 1.6), (0.6, 1.6), (1.6, 0.6))


# --------------------------------------------------------------------------- profiles
@dataclass(frozen=True)
class Rectangular(_Profile, register=True):
    """Eq. 32: σ0 for ``t0 ≤ t ≤ t0 + t_act`` (``t_act_s`` a duration), 0 elsewhere.

    Examples
    --------
    >>> from optocell import Rectangular
    >>> p = Rectangular(1.5, 60.0)
    >>> float(p(30.0)), float(p(90.0))
    (1.5, 0.0)
    """

    sigma0_kPa: float
    t_act_s: float
    t0_s: float = 0.0
    name: ClassVar[str] = "rectangular"
    aliases: ClassVar[tuple] = ("rect", "rectangle")
    fit_names: ClassVar[tuple] = ("sigma0_kPa", "t_act_s")
    fit_scan_duration: ClassVar[bool] = True  # nothing in sampled data says where the edge fell

    def __post_init__(self):
        _set(self, "sigma0_kPa", _nonneg(self.sigma0_kPa, "sigma0_kPa", "kPa"))
        _set(self, "t_act_s", _positive(self.t_act_s, "t_act_s", "s (duration of the rectangular pulse)"))
        _set(self, "t0_s", _finite(self.t0_s, "t0_s"))

    def __call__(self, t_s):
        t, scalar = _as_times(t_s)
        tp = t - self.t0_s
        out = np.where((tp >= 0.0) & (tp <= self.t_act_s), self.sigma0_kPa, 0.0)
        return _ret(out, scalar)

    @property
    def sigma_max_kPa(self) -> float:
        return self.sigma0_kPa

    def peak_time_s(self) -> float:
        return self.t0_s

    def time_span_s(self) -> tuple[float, float]:
        return self.t0_s, self.t0_s + self.t_act_s

    def sample(self, t_grid_s: np.ndarray, dt_s: float) -> np.ndarray:
        """The fraction of each grid cell [t_k ± dt/2] the pulse covers, times σ0: the energy
        then depends continuously (and almost everywhere differentiably) on the duration."""
        a, b = self.t0_s, self.t0_s + self.t_act_s
        lo = np.maximum(t_grid_s - 0.5 * dt_s, a)
        hi = np.minimum(t_grid_s + 0.5 * dt_s, b)
        return self.sigma0_kPa * np.clip(hi - lo, 0.0, None) / dt_s

    @classmethod
    def fit_bounds(cls, span_s, dt_s, sigma_max_kPa):
        """σ0 ∈ [0, σ_max], duration t_act ∈ [dt, T]."""
        return np.array([0.0, dt_s]), np.array([sigma_max_kPa, span_s])

    @classmethod
    def _fit_guess(cls, f, a, b):
        return [f["peak"], max(f["t_down"] * b, f["dt"])]


@dataclass(frozen=True)
class Exponential(_Profile, register=True):
    """Eq. 33 / listing lines 156-162: saturating rise with τ_act for ``t_act_s`` seconds after
    the onset, then exponential relaxation with τ_rel from the value reached.

    Examples
    --------
    >>> from optocell import Exponential
    >>> float(Exponential(1.0, 100.0, 20.0, 50.0)(0.0))
    0.0
    """

    sigma0_kPa: float
    t_act_s: float
    tau_act_s: float
    tau_rel_s: float
    t0_s: float = 0.0
    name: ClassVar[str] = "exponential"
    aliases: ClassVar[tuple] = ("exp",)
    fit_names: ClassVar[tuple] = ("sigma0_kPa", "t_act_s", "tau_act_s", "tau_rel_s")

    def __post_init__(self):
        _set(self, "sigma0_kPa", _nonneg(self.sigma0_kPa, "sigma0_kPa", "kPa"))
        _set(self, "t_act_s", _positive(self.t_act_s, "t_act_s", "s (duration of the activation phase)"))
        _set(self, "tau_act_s", _positive(self.tau_act_s, "tau_act_s", "s"))
        _set(self, "tau_rel_s", _positive(self.tau_rel_s, "tau_rel_s", "s"))
        _set(self, "t0_s", _finite(self.t0_s, "t0_s"))

    def __call__(self, t_s):
        t, scalar = _as_times(t_s)
        tp = t - self.t0_s
        rising = -np.expm1(-np.clip(tp, 0.0, None) / self.tau_act_s)
        decay = np.exp(-np.clip(tp - self.t_act_s, 0.0, None) / self.tau_rel_s)
        reached = -np.expm1(-self.t_act_s / self.tau_act_s)  # (numpy: also on parameter columns)
        out = np.where(tp < 0.0, 0.0, np.where(tp <= self.t_act_s, rising, reached * decay)) * self.sigma0_kPa
        return _ret(out, scalar)

    @property
    def sigma_max_kPa(self) -> float:
        return self.sigma0_kPa * -math.expm1(-self.t_act_s / self.tau_act_s)

    def peak_time_s(self) -> float:
        return self.t0_s + self.t_act_s

    def time_span_s(self) -> tuple[float, float]:
        return self.t0_s, self.t0_s + self.t_act_s + 40.0 * self.tau_rel_s

    @classmethod
    def fit_bounds(cls, span_s, dt_s, sigma_max_kPa):
        """σ0 ∈ [0, σ_max], duration t_act ∈ [dt, T], τ_act ∈ [dt/5, T], τ_rel ∈ [dt/5, 2T]."""
        w = dt_s / 5.0
        return np.array([0.0, dt_s, w, w]), np.array([sigma_max_kPa, span_s, span_s, 2.0 * span_s])

    @classmethod
    def _fit_guess(cls, f, a, b):
        dt, t_pk = f["dt"], f["t_peak"]
        return [f["peak"] * 1.1, max(t_pk * b, dt), max(a * max(f["t_up"], dt) / math.log(2.0), dt),
                max(a * max(f["t_down"] - t_pk, dt) / math.log(2.0), dt)]


@dataclass(frozen=True)
class DoubleSigmoid(_Profile, register=True):
    """Eq. 34 with ``t → t - t0``; zero before the onset ``t0_s``.

    ``t_act_s`` and ``t_rel_s`` are the centres (from the onset) of the rising and the falling
    sigmoid, ``tau_act_s`` and ``tau_rel_s`` their widths.

    Examples
    --------
    >>> from optocell import DoubleSigmoid
    >>> round(DoubleSigmoid(1.8, 79, 416, 33, 60).sigma_max_kPa, 3)  # Table 3 prints 1.7
    1.711
    """

    sigma0_kPa: float
    t_act_s: float
    t_rel_s: float
    tau_act_s: float
    tau_rel_s: float
    t0_s: float = 0.0
    name: ClassVar[str] = "double-sigmoid"
    aliases: ClassVar[tuple] = ("sigmoid", "doublesigmoid")
    #: Δ = t_rel - t_act > 0 instead of t_rel, so that t_rel > t_act holds by construction
    fit_names: ClassVar[tuple] = ("sigma0_kPa", "t_act_s", "t_rel_s-t_act_s", "tau_act_s", "tau_rel_s")

    def __post_init__(self):
        _set(self, "sigma0_kPa", _nonneg(self.sigma0_kPa, "sigma0_kPa", "kPa"))
        _set(self, "t_act_s", _nonneg(self.t_act_s, "t_act_s", "s (centre of the activating sigmoid, from the onset)"))
        _set(self, "t_rel_s", _finite(self.t_rel_s, "t_rel_s"))
        if not self.t_rel_s > self.t_act_s:
            raise InputError(f"t_rel_s: must be > t_act_s = {self.t_act_s:g} s (centre of the relaxing sigmoid), got {self.t_rel_s:g}")
        _set(self, "tau_act_s", _positive(self.tau_act_s, "tau_act_s", "s"))
        _set(self, "tau_rel_s", _positive(self.tau_rel_s, "tau_rel_s", "s"))
        _set(self, "t0_s", _finite(self.t0_s, "t0_s"))

    def _shape(self, tp: np.ndarray) -> np.ndarray:
        """Eq. 34 / σ0 at onset-relative times (no cut at t' < 0)."""
        return _expit((tp - self.t_act_s) / self.tau_act_s) * _expit(-(tp - self.t_rel_s) / self.tau_rel_s)

    def __call__(self, t_s):
        t, scalar = _as_times(t_s)
        tp = t - self.t0_s
        out = np.where(tp < 0.0, 0.0, self.sigma0_kPa * self._shape(tp))
        return _ret(out, scalar)

    @cached_property
    def _peak_tp(self) -> float:
        """Onset-relative time of the peak (t' ≥ 0).

        d/dt' log σ = (1 - S_a)/τ_act - S_r/τ_rel decreases strictly from 1/τ_act to -1/τ_rel,
        so it has exactly one root; the peak is there, or at t' = 0 if the root is negative.
        """
        ta, tr, wa, wr = self.t_act_s, self.t_rel_s, self.tau_act_s, self.tau_rel_s

        def dlog(tp: float) -> float:
            return float(_expit(-(tp - ta) / wa)) / wa - float(_expit((tp - tr) / wr)) / wr

        lo, hi = ta - 50.0 * wa, tr + 50.0 * wr
        while dlog(lo) <= 0.0:
            lo -= 50.0 * wa
        while dlog(hi) >= 0.0:
            hi += 50.0 * wr
        root = _bisect_decreasing(dlog, lo, hi)
        root = max(root, 0.0)
        # cross-check on a dense grid (guards against any surprise in the analysis above)
        grid = np.linspace(0.0, tr + 20.0 * wr, 20001)
        g = self._shape(grid)
        if float(g.max()) > float(self._shape(np.array([root]))[0]) * (1.0 + 1e-9):  # pragma: no cover
            log.warning("double sigmoid: root-based peak below grid peak; using bounded refinement")
            from scipy.optimize import minimize_scalar

            i = int(g.argmax())
            a, b = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
            res = minimize_scalar(lambda x: -float(self._shape(np.array([x]))[0]), bounds=(a, b), method="bounded",
                                  options={"xatol": 1e-10})
            root = float(res.x)
        return float(root)

    @property
    def sigma_max_kPa(self) -> float:
        return float(self.sigma0_kPa * self._shape(np.array([self._peak_tp]))[0])

    def peak_time_s(self) -> float:
        return self.t0_s + self._peak_tp

    def time_span_s(self) -> tuple[float, float]:
        return self.t0_s, self.t0_s + self.t_rel_s + 40.0 * self.tau_rel_s

    @classmethod
    def fit_from_internal(cls, th):
        th = np.asarray(th, dtype=float)
        return np.array([th[0], th[1], th[1] + th[2], th[3], th[4]])

    @classmethod
    def fit_to_internal(cls, reported):
        v = np.asarray(reported, dtype=float)
        return np.array([v[0], v[1], v[2] - v[1], v[3], v[4]])

    @classmethod
    def fit_transform(cls):
        T = np.eye(5)
        T[2, 1] = 1.0  # t_rel = t_act + Δ
        return T

    @classmethod
    def fit_bounds(cls, span_s, dt_s, sigma_max_kPa):
        """σ0 ∈ [0, σ_max], centre t_act ∈ [0, T], Δ ∈ [dt, 2T], τ_act ∈ [dt/5, T], τ_rel ∈ [dt/5, 2T]."""
        w, T = dt_s / 5.0, span_s
        return np.array([0.0, 0.0, dt_s, w, w]), np.array([sigma_max_kPa, T, 2.0 * T, T, 2.0 * T])

    @classmethod
    def _fit_guess(cls, f, a, b):
        dt, t_up, t_dn = f["dt"], f["t_up"], f["t_down"]
        w_act = max(a * (f["t_peak"] - t_up) / 3.0, dt / 2)
        w_rel = max(a * (f["t_end"] - t_dn) / 2.5, dt / 2)
        return [f["peak"] * 1.05, max(t_up * b, 0.0), max((t_dn - t_up) * b, dt), w_act, w_rel]


@dataclass(frozen=True)
class NoActivation(_Profile, register=True):
    """σ_act ≡ 0 (baseline only).

    Examples
    --------
    >>> from optocell import NoActivation
    >>> float(NoActivation()(100.0))
    0.0
    """

    name: ClassVar[str] = "none"
    aliases: ClassVar[tuple] = ("no-activation",)

    def __call__(self, t_s):
        t, scalar = _as_times(t_s)
        return _ret(np.zeros_like(t), scalar)

    @property
    def sigma_max_kPa(self) -> float:
        return 0.0

    def with_onset(self, t0_s: float):
        return self

    def peak_time_s(self) -> float:
        return 0.0

    def time_span_s(self) -> tuple[float, float]:
        return 0.0, 0.0


@dataclass(frozen=True)
class PulseTrain(_Profile, register=True):
    """Several PA pulses in one protocol; their stresses add. Each pulse is any profile with
    its own onset ``t0_s``.

    Examples
    --------
    >>> from optocell import PulseTrain, Rectangular
    >>> p = PulseTrain((Rectangular(1.0, 10.0), Rectangular(1.0, 10.0, t0_s=5.0)))
    >>> float(p(7.0))  # the stresses of overlapping pulses add
    2.0
    """

    pulses: tuple
    name: ClassVar[str] = "pulse-train"
    composite: ClassVar[bool] = True

    def __post_init__(self):
        pulses = self.pulses
        if isinstance(pulses, Mapping) or not hasattr(pulses, "__iter__"):
            raise InputError("pulses: expected a sequence of activation profiles")
        pulses = tuple(pulses)
        for i, p in enumerate(pulses):
            if not isinstance(p, _Profile):
                raise InputError(f"pulses[{i}]: expected an activation profile, got {type(p).__name__}")
        _set(self, "pulses", pulses)

    def __call__(self, t_s):
        t, scalar = _as_times(t_s)
        out = np.zeros_like(t)
        for p in self.pulses:
            out = out + np.asarray(p(t), dtype=float)
        return _ret(out, scalar)

    def params(self) -> dict:
        return {"pulses": [p.to_dict() for p in self.pulses]}

    def sample(self, t_grid_s: np.ndarray, dt_s: float) -> np.ndarray:
        out = np.zeros_like(np.asarray(t_grid_s, dtype=float))
        for p in self.pulses:
            out = out + p.sample(t_grid_s, dt_s)
        return out

    @classmethod
    def from_params(cls, params: Mapping):
        """From ``{"pulses": [dict or profile, ...]}`` (the nested form of :meth:`to_dict`)."""
        d = dict(params)
        pulses = d.pop("pulses", None)
        if pulses is None:
            raise InputError("pulses: required by the pulse-train profile")
        if d:
            raise InputError(f"{next(iter(d))}: not a parameter of the pulse-train profile; allowed: pulses")
        return cls(tuple(p if isinstance(p, _Profile) else profile_from_dict(p) for p in pulses))

    def with_onset(self, t0_s: float):
        """Shift the whole train so that its first pulse starts at ``t0_s``."""
        if not self.pulses:
            return self
        shift = float(t0_s) - self.time_span_s()[0]
        return PulseTrain(tuple(p.with_onset(p.time_span_s()[0] + shift) if not isinstance(p, NoActivation) else p
                                for p in self.pulses))

    def time_span_s(self) -> tuple[float, float]:
        spans = [p.time_span_s() for p in self.pulses if not isinstance(p, NoActivation)]
        if not spans:
            return 0.0, 0.0
        return min(s[0] for s in spans), max(s[1] for s in spans)

    @cached_property
    def _peak(self) -> tuple[float, float]:
        active = [p for p in self.pulses if not isinstance(p, NoActivation)]
        if not active:
            return 0.0, 0.0
        start, end = self.time_span_s()
        # candidate times: dense grid, every pulse's edges and own peak (± a hair for jumps)
        cands = [np.linspace(start, end, 40001)]
        for p in active:
            a, b = p.time_span_s()
            pk = p.peak_time_s()
            cands.append(np.array([a, b, pk, np.nextafter(a, np.inf), np.nextafter(b, -np.inf)]))
        grid = np.unique(np.concatenate(cands))
        vals = np.asarray(self(grid))
        i = int(vals.argmax())
        best_t, best_v = float(grid[i]), float(vals[i])
        from scipy.optimize import minimize_scalar

        lo, hi = float(grid[max(i - 1, 0)]), float(grid[min(i + 1, grid.size - 1)])
        if hi > lo:
            res = minimize_scalar(lambda x: -float(self(x)), bounds=(lo, hi), method="bounded", options={"xatol": 1e-9})
            if -res.fun > best_v:
                best_t, best_v = float(res.x), float(-res.fun)
        return best_t, best_v

    @property
    def sigma_max_kPa(self) -> float:
        return self._peak[1]

    def peak_time_s(self) -> float:
        return self._peak[0]


# --------------------------------------------------------------------------- registry
#: the fittable single-pulse shapes (Section 7 / Fig. 4 has three), in definition order
PROFILE_CLASSES: dict[str, type] = {n: c for n, c in _REGISTRY.items() if c.fit_names}
#: their names
PROFILE_NAMES: tuple[str, ...] = tuple(PROFILE_CLASSES)
#: every accepted spelling of a profile name, for every command (``simulate``, ``fit``, ``batch``, ...)
PROFILE_ALIASES: dict[str, str] = {a: n for a, n in _ALIAS_TO_NAME.items() if a != n}


def profile_class(name, fittable: bool = False, composite: bool = False) -> type:
    """The profile class of a name or alias (the one lookup of a profile by its name; a class
    passes through). ``fittable``: only the shapes of :data:`PROFILE_NAMES`; ``composite``:
    also the pulse train. Unknown → ``InputError`` naming ``profile`` and the choices."""
    if isinstance(name, type) and issubclass(name, _Profile):
        cls = name
    else:
        key = str(name).strip().lower().replace("_", "-").replace(" ", "-")
        cls = _REGISTRY.get(_ALIAS_TO_NAME.get(key, key))
    ok = cls is not None and (composite or not cls.composite) and (not fittable or bool(cls.fit_names))
    if not ok:
        extra = "" if fittable else ", none"
        raise InputError(f"profile: unknown PA profile {name!r}; choose one of {', '.join(PROFILE_NAMES)}{extra}")
    return cls


def canonical_profile(name) -> str:
    """The canonical profile name (``rectangular``, ``exponential``, ``double-sigmoid``, ``none``)."""
    return profile_class(name).name


def param_names(name) -> tuple[str, ...]:
    """Free parameters (without ``t0_s``) of the profile ``name``, in constructor order."""
    return profile_class(name).parameter_names()


def make_profile(name: str, **params: Any):
    """Build a profile by name (``rectangular``, ``exponential``, ``double-sigmoid``; also
    ``none``) from unit-carrying keyword parameters, e.g.
    ``make_profile("double-sigmoid", sigma0_kPa=1.8, t_act_s=79, t_rel_s=416, tau_act_s=33, tau_rel_s=60)``.

    Examples
    --------
    >>> from optocell import make_profile
    >>> make_profile("sigmoid", sigma0_kPa=1.8, t_act_s=79, t_rel_s=416, tau_act_s=33, tau_rel_s=60).name
    'double-sigmoid'
    """
    return profile_class(name).from_params(params)


def profile_from_dict(d: Mapping) -> _Profile:
    """Inverse of ``profile.to_dict()`` (also handles ``pulse-train`` with nested pulses)."""
    if not isinstance(d, Mapping) or "name" not in d:
        raise InputError("profile: expected a mapping with a 'name' key")
    d = dict(d)
    return profile_class(d.pop("name"), composite=True).from_params(d)
