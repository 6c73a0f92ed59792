"""Photoactivation fit (supplement Section 8, Tables 3-4): the PA stress profile parameters
from a measured strain-energy curve.

Forward model. :class:`Forward` wraps an energy trace function ``trace(law, t_grid_s,
sigma_back_kPa, sigma_act_kPa) -> U_s [pJ]`` (for a real cell:
``optocell.timecourse.energy_trace`` bound to a :class:`~optocell.system.System`, see
:func:`system_trace` / :func:`build_trace`) on one uniform simulation grid from the first to
the last data time (dt ≤ ``dt_max_s``, default 1 s). The system starts at the first data time
(static equilibrium for solids, rest for fluids). Model energies are interpolated linearly to
the data times. The system is built once, before any fit; the optimizer only calls the trace.

Sampling of σ_act on the grid: point values, except for the rectangular profile whose
discontinuous edge is sampled as the fraction of each grid cell [t_k ± dt/2] it covers, so that
the energy depends continuously (and differentiably, almost everywhere) on the duration t_act.

Fit. Weighted least squares (``scipy.optimize.least_squares``, trust-region reflective, with
bounds) of all data points, r_i = (U_model - U_data)/s_i (s_i from the curve's std/sem, or 1 pJ).
σ_back is taken from the baseline fit (the paper's two-stage procedure; ``free_background=True``
fits it jointly). Parameters and bounds (T = data span after PA, dt = simulation step):

* rectangular: σ0 ∈ [0, 10 σ_back + 1] kPa, duration t_act ∈ [dt, T];
* exponential: σ0 as above, duration t_act ∈ [dt, T], τ_act ∈ [dt/5, T], τ_rel ∈ [dt/5, 2T];
* double-sigmoid: σ0 as above, centre t_act ∈ [0, T], t_rel - t_act ∈ [dt, 2T],
  τ_act ∈ [dt/5, T], τ_rel ∈ [dt/5, 2T].

For the double sigmoid the optimizer works with Δ = t_rel - t_act > 0 (so t_rel > t_act holds
by construction); covariances are transformed back to t_rel exactly (linear map).

Robustness to the starting point: a quasi-static inversion of the data gives a direct estimate
of the stress history, σ_est(t) = sqrt(U(t)/U_unit) - σ_back (exact for the elastic model,
since σ_act acts along the same tensor as σ_back, Section 7; a lagged approximation for the
viscoelastic ones). Each profile is first fitted to σ_est from several starts (cheap: no forward
model), and the best distinct candidates (plus a user/preset start) are then polished with the
full forward model; the lowest cost wins. For the rectangular profile the cost is piecewise
constant in the duration between sampling times (nothing in the data says where between two
frames the stress switched off), so its duration is additionally scanned over the data times
(± dt/2, σ0 in closed form) before polishing.

Uncertainties: covariance from the Jacobian of the weighted residuals (see :mod:`.stats`),
standard errors, correlations, σ_max with a delta-method error; RSS, reduced χ², AIC, BIC.
Parameters on a bound, with a relative error > 1 or |correlation| > 0.95 are reported (logged
and in ``warnings``) as not identifiable.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Callable, Mapping, Optional

import numpy as np

from ..activation import NoActivation, PROFILE_NAMES, PulseTrain, Rectangular, make_profile, param_names  # noqa: F401
from ..errors import InputError, require_positive
from ..laws import LAW_CLASSES
from . import stats

log = logging.getLogger(__name__)

TraceFn = Callable[[str, np.ndarray, float, np.ndarray], np.ndarray]

#: the constitutive laws a curve can be fitted with (Section 2), in name order: every law of
#: :data:`optocell.laws.LAW_CLASSES` whose ``fit_excluded`` is empty
FIT_LAWS = tuple(sorted(n for n, c in LAW_CLASSES.items() if not c.fit_excluded))
#: laws excluded from fitting, with the reason
EXCLUDED_LAWS = {n: f"excluded: {c.fit_excluded}" for n, c in LAW_CLASSES.items() if c.fit_excluded}
#: keys of the command-line/JSON contract, in order
CONTRACT_KEYS = ("sigma_back_kPa", "sigma0_kPa", "sigma_max_kPa", "t_act_s", "t_rel_s", "tau_act_s", "tau_rel_s")


def check_law(law: str) -> str:
    """Normalised law name for fitting (the alias table of :mod:`optocell.laws`); the viscous
    fluid and unknown names → InputError."""
    from ..laws import canonical_law

    try:
        key = canonical_law(law)
    except InputError:
        raise InputError(f"model: unknown model {law!r}; choose one of {', '.join(FIT_LAWS)}") from None
    if key in EXCLUDED_LAWS:
        raise InputError(f"model: {key} cannot be fitted; {EXCLUDED_LAWS[key]}")
    return key


def check_profile(name: str) -> str:
    """Normalised PA profile name for fitting (the aliases of :mod:`optocell.activation`)."""
    from ..activation import canonical_profile

    try:
        key = canonical_profile(name)
    except InputError:
        key = None
    if key not in PROFILE_NAMES:
        raise InputError(f"profile: unknown PA profile {name!r}; choose one of {', '.join(PROFILE_NAMES)}")
    return key


# --------------------------------------------------------------------------- forward model
def system_trace(system) -> TraceFn:
    """The energy trace of a built system (``optocell.timecourse.energy_trace``); a system built
    with a PA region gives a *local* trace (σ_act only inside the region, ``trace.local_pa``),
    one built with ``pa_motor`` applies σ_act with its own orientation (``trace.pa_motor``).
    Either way σ_act no longer simply adds to σ_back (``trace.separate_pa``)."""
    from ..timecourse import energy_trace

    local = not bool(np.all(system.mesh.pa))
    own = getattr(system.ops, "pa_motor", None) is not None

    def trace(law, t_grid_s, sigma_back_kPa, sigma_act_kPa):
        return energy_trace(system, law, t_grid_s, sigma_back_kPa, sigma_act_kPa, local_pa=local)

    trace.system = system  # type: ignore[attr-defined]
    trace.local_pa = local  # type: ignore[attr-defined]
    trace.pa_motor = own  # type: ignore[attr-defined]
    trace.separate_pa = local or own  # type: ignore[attr-defined]
    return trace


def build_trace(pattern="disc", area_um2: float = 1000.0, lp_um: Optional[float] = None, motor="default",
                mesh_size_um: Optional[float] = None, model=None, pa_region=None, mesh_grading=None,
                pa_motor=None) -> TraceFn:
    """Build (once; cached by :func:`optocell.system.build_system`) the system of a pattern and
    return its energy trace function. ``pattern``: a name or a built
    :class:`~optocell.patterns.Pattern`; ``motor``: a spec or a built
    :class:`~optocell.motor.MotorField`; ``pa_region``: a region object (see
    ``optocell.specs.build.build_pa_region``) for local PA (a pattern with further options, a
    pattern file or an image: build it first, e.g. with ``optocell.specs.build.build_pattern``);
    ``pa_motor``: orientation of the PA stress (default: ``motor``'s); ``lp_um``: the l_p of a
    default :class:`~optocell.params.Model` (None: its default), or give ``model`` (with its l_p)."""
    from ..motor import MotorField, motor_field
    from ..params import Model
    from ..patterns import make_pattern
    from ..system import build_system

    pat = make_pattern(pattern, area_um2) if isinstance(pattern, str) else pattern
    if model is not None and lp_um is not None:
        raise TypeError("build_trace: give l_p in the model or as lp_um, not both")
    mdl = model if model is not None else Model() if lp_um is None else Model(lp=lp_um)
    mot = motor if isinstance(motor, MotorField) else motor_field(motor, pat)
    kw = {"pa_region": pa_region} if pa_region is not None else {}
    if mesh_grading is not None:
        kw["mesh_grading"] = mesh_grading
    if pa_motor is not None:
        kw["pa_motor"] = pa_motor
    system = build_system(pat, mdl, mot, mesh_size_um=mesh_size_um, **kw)
    return system_trace(system)


def sample_profile(profile, t_grid_s: np.ndarray, dt_s: float) -> np.ndarray:
    """σ_act on the simulation grid (rectangular edges as covered fractions, see module doc)."""
    if isinstance(profile, Rectangular):
        a, b = profile.t0_s, profile.t0_s + profile.t_act_s
        lo = np.maximum(t_grid_s - 0.5 * dt_s, a)
        hi = np.minimum(t_grid_s + 0.5 * dt_s, b)
        return profile.sigma0_kPa * np.clip(hi - lo, 0.0, None) / dt_s
    if isinstance(profile, PulseTrain):
        out = np.zeros_like(t_grid_s)
        for p in profile.pulses:
            out = out + sample_profile(p, t_grid_s, dt_s)
        return out
    return np.asarray(profile(t_grid_s), dtype=float)


#: a simulation step up to this many data intervals is accepted with a warning; beyond, refused
DT_REFUSE_INTERVALS = 10.0
_DT_WARNED: set = set()


def _check_dt(dt_max: float, t: np.ndarray) -> None:
    """The simulation step must resolve the data (and so the PA profile's time constants, which
    the data resolve): warn beyond the median data interval, refuse beyond DT_REFUSE_INTERVALS
    of them (``fit --dt 5000`` on 60-s data gave σ_max 0.30 instead of 1.72 kPa with exit 0)."""
    d = np.diff(t)
    d = d[d > 0]
    if not d.size or dt_max <= 1.0:
        return
    step = float(np.median(d))
    if dt_max > DT_REFUSE_INTERVALS * step:
        raise InputError(f"dt: must be at most {DT_REFUSE_INTERVALS:g} × the data interval ({DT_REFUSE_INTERVALS * step:g} s "
                         f"for {step:g}-s data; best ≤ {step:g} s), got {dt_max:g} s: a coarser step cannot follow the "
                         "PA profile the data resolve")
    if dt_max > step and (dt_max, step) not in _DT_WARNED:
        _DT_WARNED.add((dt_max, step))  # once per run, not once per fitted law
        log.warning("dt: %g s is coarser than the data interval %g s: the simulated PA rise and decay are resolved "
                    "to %g s only; use `dt` ≤ %g s", dt_max, step, dt_max, step)


class Forward:
    """One law on one simulation grid covering a curve's times; U_unit precomputed."""

    def __init__(self, trace: TraceFn, law: str, time_s, dt_max_s: float = 1.0):
        self.trace = trace
        self.law = check_law(law)
        t = np.asarray(time_s, dtype=float)
        dt_max = require_positive(dt_max_s, "dt", "s")  # the simulation step
        t0, t1 = float(t[0]), float(t[-1])
        n = max(2, int(math.ceil((t1 - t0) / dt_max - 1e-9)) + 1)
        if n > 2_000_000:
            raise InputError(f"dt: {dt_max:g} s gives {n} simulation steps for {t1 - t0:g} s of data; use a larger step")
        _check_dt(dt_max, t)
        self.time_s = t
        self.t_grid = np.linspace(t0, t1, n)
        self.dt_s = (t1 - t0) / (n - 1)
        # linear interpolation grid → data, precomputed
        idx = np.clip(np.searchsorted(self.t_grid, t, side="right") - 1, 0, n - 2)
        self._i = idx
        self._w = (t - self.t_grid[idx]) / self.dt_s
        self.n_evals = 0
        t_start = time.perf_counter()
        self.unit_grid = self._run(1.0, np.zeros(n))
        self.setup_s = time.perf_counter() - t_start
        self.unit_data = self.at_data(self.unit_grid)

    def _run(self, sigma_back_kPa: float, sigma_act_kPa: np.ndarray) -> np.ndarray:
        self.n_evals += 1
        U = np.asarray(self.trace(self.law, self.t_grid, float(sigma_back_kPa), sigma_act_kPa), dtype=float)
        if U.shape != self.t_grid.shape:
            raise RuntimeError(f"energy trace returned shape {U.shape}, expected {self.t_grid.shape}")
        return U

    def pa_ratios(self) -> tuple[float, float]:
        """(U_ba/U_bb, U_aa/U_bb) of the static quadratic form U = σb² U_bb + 2 σb σa U_ba +
        σa² U_aa (elastic, constant stresses); (1, 1) for global PA, where σ_act adds to σ_back."""
        if not getattr(self.trace, "separate_pa", getattr(self.trace, "local_pa", False)):
            return 1.0, 1.0
        if not hasattr(self, "_ratios"):
            tg = self.t_grid[:2]
            zero, one = np.zeros(2), np.ones(2)
            ubb = float(np.asarray(self.trace("elastic", tg, 1.0, zero))[-1])
            uaa = float(np.asarray(self.trace("elastic", tg, 0.0, one))[-1])
            u11 = float(np.asarray(self.trace("elastic", tg, 1.0, one))[-1])
            uba = 0.5 * (u11 - ubb - uaa)
            self._ratios = (uba / ubb, uaa / ubb) if ubb > 0 else (1.0, 1.0)
        return self._ratios

    def at_data(self, U_grid: np.ndarray) -> np.ndarray:
        return U_grid[self._i] * (1.0 - self._w) + U_grid[self._i + 1] * self._w

    def sample(self, profile) -> np.ndarray:
        return sample_profile(profile, self.t_grid, self.dt_s)

    def energy_grid(self, sigma_back_kPa: float, profile) -> np.ndarray:
        if isinstance(profile, NoActivation) or profile is None:
            return sigma_back_kPa**2 * self.unit_grid
        return self._run(sigma_back_kPa, self.sample(profile))

    def energy_data(self, sigma_back_kPa: float, profile) -> np.ndarray:
        return self.at_data(self.energy_grid(sigma_back_kPa, profile))


# --------------------------------------------------------------------------- parametrisations
class _Param:
    """Internal parameter vector θ ↔ profile and reported parameters for one profile shape."""

    def __init__(self, name: str, t_span: float, dt: float, sigma_back: float, offsets=None):
        self.name = name
        self.reported = param_names(name)
        self._cls = None  # the profile class, once make_profile has resolved the name
        #: pulse train: onsets relative to the first, every pulse with the same parameters
        self.offsets = None if offsets is None or len(offsets) < 2 else tuple(float(o) for o in offsets)
        T = max(t_span, 2.0 * dt)
        smax = 10.0 * sigma_back + 1.0
        wmin = dt / 5.0
        if name == "rectangular":
            self.internal = ("sigma0_kPa", "t_act_s")
            self.lower = np.array([0.0, dt])
            self.upper = np.array([smax, T])
        elif name == "exponential":
            self.internal = ("sigma0_kPa", "t_act_s", "tau_act_s", "tau_rel_s")
            self.lower = np.array([0.0, dt, wmin, wmin])
            self.upper = np.array([smax, T, T, 2.0 * T])
        else:  # double-sigmoid
            self.internal = ("sigma0_kPa", "t_act_s", "t_rel_s-t_act_s", "tau_act_s", "tau_rel_s")
            self.lower = np.array([0.0, 0.0, dt, wmin, wmin])
            self.upper = np.array([smax, T, 2.0 * T, T, 2.0 * T])
        self.scale = np.array([max(sigma_back, 0.1)] + [T / 4.0] * (len(self.internal) - 1))

    def reported_values(self, th: np.ndarray) -> np.ndarray:
        th = np.asarray(th, float)
        if self.name == "double-sigmoid":
            return np.array([th[0], th[1], th[1] + th[2], th[3], th[4]])
        return th.copy()

    def transform(self) -> np.ndarray:
        """d(reported)/d(internal) (constant)."""
        p = len(self.internal)
        T = np.eye(p)
        if self.name == "double-sigmoid":
            T[2, 1] = 1.0
        return T

    def from_reported(self, values: Mapping) -> np.ndarray:
        v = [float(values[k]) for k in self.reported]
        if self.name == "double-sigmoid":
            v = [v[0], v[1], v[2] - v[1], v[3], v[4]]
        return self.clip(np.array(v))

    def clip(self, th: np.ndarray) -> np.ndarray:
        lo, hi = self.lower, self.upper
        eps = 1e-6 * (hi - lo)
        return np.clip(th, lo + eps, hi - eps)

    def profile(self, th: np.ndarray, t0: float):
        vals = dict(zip(self.reported, self.reported_values(th)))
        if self._cls is None:  # names checked once by make_profile; then the class directly
            one = make_profile(self.name, t0_s=t0, **vals)  # (its lookup was ~10 % of a batch fit)
            self._cls = type(one)
        else:
            one = self._cls(t0_s=t0, **vals)
        if self.offsets is None:
            return one
        return PulseTrain(tuple(one.with_onset(t0 + o) for o in self.offsets))

    def guesses(self, f: dict) -> list[np.ndarray]:
        """Starting points from features of the quasi-static stress estimate."""
        P, t_up, t_pk, t_dn, t_end, dt = f["peak"], f["t_up"], f["t_peak"], f["t_down"], f["t_end"], f["dt"]
        out = []
        for a, b in ((1.0, 1.0), (0.6, 0.6), (1.6, 1.6), (0.6, 1.6), (1.6, 0.6)):
            if self.name == "rectangular":
                th = [P, max(t_dn * b, dt)]
            elif self.name == "exponential":
                th = [P * 1.1, max(t_pk * b, dt), max(a * max(t_up, dt) / math.log(2.0), dt),
                      max(a * max(t_dn - t_pk, dt) / math.log(2.0), dt)]
            else:
                w_act = max(a * (t_pk - t_up) / 3.0, dt / 2)
                w_rel = max(a * (t_end - t_dn) / 2.5, dt / 2)
                th = [P * 1.05, max(t_up * b, 0.0), max((t_dn - t_up) * b, dt), w_act, w_rel]
            out.append(self.clip(np.array(th, float)))
        return out


def _stress_features(t_rel: np.ndarray, s: np.ndarray, dt: float) -> dict:
    """Peak, half-rise, half-fall times of an estimated σ_act (times from onset)."""
    post = t_rel >= 0
    tp, sp = t_rel[post], np.nan_to_num(s[post], nan=0.0, posinf=0.0, neginf=0.0)
    if tp.size == 0:
        return {"peak": 1e-3, "t_up": 0.0, "t_peak": 0.0, "t_down": dt, "t_end": 2 * dt, "dt": max(dt, 1e-3), "span": 1.0}
    if sp.size >= 3:  # light smoothing against noise
        ss = np.convolve(np.pad(sp, 1, mode="edge"), np.ones(3) / 3.0, mode="valid")
    else:
        ss = sp
    i = int(np.argmax(ss))
    P = float(max(ss[i], 1e-3))
    half = ss >= 0.5 * P
    half[i] = True
    i_up = int(np.flatnonzero(half)[0])
    after = np.flatnonzero(half[i:])
    i_dn = i + int(after[-1])
    tenth = np.flatnonzero(ss[i:] >= 0.1 * P)
    i_end = i + int(tenth[-1]) if tenth.size else i_dn
    T = float(tp[-1]) if tp.size else 1.0
    return {"peak": P, "t_up": float(tp[i_up]), "t_peak": float(tp[i]), "t_down": float(tp[i_dn]),
            "t_end": float(max(tp[i_end], tp[i_dn] + dt)), "dt": max(dt, 1e-3), "span": T}


# --------------------------------------------------------------------------- result
@dataclass
class PAFit:
    """Result of a photoactivation fit (all units in the field names / keys)."""

    law: str
    profile_name: str
    profile: object
    sigma_back_kPa: float
    sigma_back_stderr_kPa: float
    background_free: bool
    names: tuple  #: reported PA parameter names
    values: dict
    stderr: dict
    correlation: np.ndarray  #: over (sigma_back_kPa if free) + names
    correlation_names: tuple
    sigma_max_kPa: float
    sigma_max_stderr_kPa: float
    statistics: dict
    bounds: dict
    warnings: list
    success: bool
    message: str
    nfev: int
    n_model_evaluations: int  #: forward-model runs of this fit (+ 1: the forward model's σ_back-only run)
    dt_sim_s: float
    pa_time_s: float
    time_s: np.ndarray = field(repr=False)
    data_pJ: np.ndarray = field(repr=False)
    sigma_pJ: Optional[np.ndarray] = field(repr=False)
    model_pJ: np.ndarray = field(repr=False)
    t_grid_s: np.ndarray = field(repr=False)
    model_grid_pJ: np.ndarray = field(repr=False)
    sigma_act_grid_kPa: np.ndarray = field(repr=False)
    baseline: Optional[object] = None
    start: dict = field(default_factory=dict)
    timing_s: float = 0.0
    drift: Optional[object] = None  #: :class:`~optocell.fit.drift.Drift` (``--baseline-drift linear``) or None
    diagnostics: Optional[object] = None  #: :class:`~optocell.fit.diagnostics.ResidualDiagnostics`
    pulse_onsets_s: Optional[tuple] = None  #: a pulse train's onsets (one shared set of parameters)
    local_pa: bool = False  #: σ_act only inside a PA region
    baseline_grid_pJ: Optional[np.ndarray] = field(default=None, repr=False)  #: model without PA (+ drift)

    @property
    def residual_pJ(self) -> np.ndarray:
        return self.data_pJ - self.model_pJ

    @property
    def aic(self) -> float:
        return self.statistics["aic"]

    def contract(self) -> dict:
        """The command-line contract: the seven keys + ``stderr`` (None where not applicable)."""
        vals = {"sigma_back_kPa": self.sigma_back_kPa, "sigma_max_kPa": self.sigma_max_kPa}
        errs = {"sigma_back_kPa": self.sigma_back_stderr_kPa, "sigma_max_kPa": self.sigma_max_stderr_kPa}
        for k in CONTRACT_KEYS:
            if k in self.values:
                vals[k] = self.values[k]
                errs[k] = self.stderr[k]
        out = {k: _num(vals.get(k)) for k in CONTRACT_KEYS}
        out["stderr"] = {k: _num(errs.get(k)) for k in CONTRACT_KEYS}
        return out

    def to_dict(self) -> dict:
        d = {"model": self.law, "profile": self.profile_name}
        d.update(self.contract())
        d["parameters"] = {k: {"value": _num(self.values[k]), "stderr": _num(self.stderr[k]),
                               "lower": _num(self.bounds[k][0]), "upper": _num(self.bounds[k][1])} for k in self.names}
        d["sigma_back_fitted_jointly"] = self.background_free
        d["profile_parameters"] = self.profile.params()
        d["statistics"] = {k: _num(v) for k, v in self.statistics.items()}
        d["correlation"] = {"names": list(self.correlation_names),
                            "matrix": [[_num(x) for x in row] for row in np.asarray(self.correlation)]}
        d["warnings"] = list(self.warnings)
        d["optimizer"] = {"success": self.success, "message": self.message, "nfev": self.nfev,
                          "n_model_evaluations": self.n_model_evaluations, "start": self.start,
                          "time_s": self.timing_s}
        d["simulation_dt_s"] = self.dt_sim_s
        d["pa_time_s"] = self.pa_time_s
        d["baseline_drift"] = {"model": "none"} if self.drift is None else self.drift.to_dict()
        d["residual_diagnostics"] = None if self.diagnostics is None else self.diagnostics.to_dict()
        d["pulse_onsets_s"] = None if self.pulse_onsets_s is None else list(self.pulse_onsets_s)
        d["local_pa"] = self.local_pa
        if self.baseline is not None:
            d["baseline"] = self.baseline.to_dict()
        return d


def _num(v):
    if v is None or isinstance(v, (bool, np.bool_)):
        return v if v is None else bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    v = float(v)
    return v if math.isfinite(v) else None


# --------------------------------------------------------------------------- the fit
@dataclass
class _Problem:
    """One fit's parameter layout x = [σ_back (if free)] + θ (profile) + [β (if drift)]."""

    forward: Forward
    spec: _Param
    pa: float
    U: np.ndarray
    s: np.ndarray
    sb0: float
    nb: int
    nd: int
    beta0: float
    lower: np.ndarray
    upper: np.ndarray
    xscale: np.ndarray

    @property
    def tau(self) -> np.ndarray:
        return self.forward.time_s - self.pa

    def unpack(self, x):
        sb = x[0] if self.nb else self.sb0
        th = x[self.nb:len(x) - self.nd]
        beta = x[-1] if self.nd else 0.0
        return sb, th, beta

    def names(self) -> tuple:
        return (("sigma_back_kPa",) * self.nb) + tuple(self.spec.internal) + (("drift_pJ_per_s",) * self.nd)


def _problem(curve, forward, spec, baseline, free_background: bool, drift: bool) -> _Problem:
    from .drift import slope_scale

    sb0 = float(baseline.sigma_back_kPa)
    U = curve.strain_energy_pJ
    sig = curve.sigma_pJ
    s = np.ones_like(U) if sig is None else np.asarray(sig, float)
    nb, nd = int(bool(free_background)), int(bool(drift))
    beta0 = float(baseline.drift.slope_pJ_per_s) if (nd and baseline.drift is not None) else 0.0
    bscale = slope_scale(U, forward.time_s)
    lower = np.concatenate([[0.0] * nb, spec.lower, [-np.inf] * nd])
    upper = np.concatenate([[10.0 * sb0 + 1.0] * nb, spec.upper, [np.inf] * nd])
    xscale = np.concatenate([[max(sb0, 0.1)] * nb, spec.scale, [bscale] * nd])
    return _Problem(forward, spec, float(curve.pa_time_s), U, s, sb0, nb, nd, beta0, lower, upper, xscale)


def _proxy_starts(prob: _Problem, n_polish: int, window: Optional[float]) -> list:
    """Stage 1: starts from the quasi-static stress estimate (no forward model).

    Quasi-statically U = unit (σb² + 2 σb σa r_ba + σa² r_aa) (global PA: r_ba = r_aa = 1, so
    σa = √(U/unit) - σb). When the PA stress has its own orientation or region the energy can
    first *fall* as σa grows (r_ba < 0): the inversion then has two branches, and the proxy
    is fitted in energy space from starts of both branches (and of the continuous path
    small → large → small root), so that it never depends on choosing one."""
    from scipy.optimize import least_squares

    fwd, spec, pa, U, s = prob.forward, prob.spec, prob.pa, prob.U, prob.s
    t = fwd.time_s
    sb0 = prob.sb0
    unit = np.where(fwd.unit_data > 0, fwd.unit_data, np.nan)
    if not np.all(np.isfinite(unit)):
        unit = np.full_like(U, float(np.nanmedian(unit)) if np.any(np.isfinite(unit)) else 1.0)
    r_ba, r_aa = fwd.pa_ratios()
    Ud = np.maximum(U - prob.beta0 * prob.tau, 0.0)
    disc = np.maximum((sb0 * r_ba) ** 2 - r_aa * (sb0 ** 2 - Ud / unit), 0.0)
    root = np.sqrt(disc)
    s_est = (root - sb0 * r_ba) / r_aa
    s_err = s / (2.0 * unit * np.maximum(root, 1e-6 * max(sb0, 1e-3)))
    tr = t - pa
    feat_mask = tr <= window if window is not None else np.ones_like(tr, bool)
    variants = [s_est]
    two_branches = r_ba < 0
    if two_branches:
        small = np.maximum((-root - sb0 * r_ba) / r_aa, 0.0)
        variants += [small, _continuous_branch(tr, Ud, small, s_est)]

        def proxy_resid(th):
            sa = sample_profile(spec.profile(th, pa), t, fwd.dt_s)
            return (unit * (sb0**2 + 2 * sb0 * sa * r_ba + sa * sa * r_aa) - Ud) / s
    else:
        def proxy_resid(th):
            return (sample_profile(spec.profile(th, pa), t, fwd.dt_s) - s_est) / s_err

    cands = []
    for v in variants:
        for g in spec.guesses(_stress_features(tr[feat_mask], v[feat_mask], fwd.dt_s)):
            try:
                r = least_squares(proxy_resid, g, bounds=(spec.lower, spec.upper), x_scale=spec.scale, max_nfev=200)
                cands.append((float(r.cost), spec.clip(r.x)))
            except Exception as exc:  # pragma: no cover - defensive: a proxy start failing is not fatal
                log.debug("proxy start failed: %s", exc)
    if spec.name == "rectangular" and not two_branches:
        cands += _rectangular_scan(prob, s_est, s_err, proxy_resid, window)
    cands.sort(key=lambda c: c[0])
    starts: list = []
    for _, th in cands:
        if all(np.max(np.abs(th - o) / spec.scale) > 0.05 for _, o in starts):
            starts.append(("data", th))
        if len(starts) >= max(int(n_polish), 1):
            break
    return starts


def _continuous_branch(tr, U, small, large) -> np.ndarray:
    """σa on the small root until the post-PA energy's first minimum, on the large root until
    its last minimum after the maximum, then small again (a single rise and fall through the
    energy minimum of a non-monotonic U(σa))."""
    out = small.copy()
    post = np.flatnonzero(tr >= 0)
    if post.size < 3:
        return out
    u = np.convolve(np.pad(U[post], 1, mode="edge"), np.ones(3) / 3.0, mode="valid")
    i_max = int(np.argmax(u))
    i1 = int(np.argmin(u[: i_max + 1]))
    i2 = i_max + int(np.argmin(u[i_max:]))
    out[post[i1]:post[i2] + 1] = large[post[i1]:post[i2] + 1]
    return out


def _rectangular_scan(prob: _Problem, s_est, s_err, proxy_resid, window) -> list:
    """The proxy cost is piecewise constant in the duration: scan it over the data times
    (σ0 in closed form for each duration), so the edge lands in the right sampling interval."""
    fwd, spec, pa = prob.forward, prob.spec, prob.pa
    t = fwd.time_s
    w = 1.0 / s_err**2
    tp = t - pa
    lim = window if window is not None else np.inf
    offsets = fwd.dt_s * np.array([-0.5, -0.25, 0.0, 0.25, 0.5])
    base = tp[(tp > 0) & (tp <= lim)]
    durations = np.unique(np.clip((base[:, None] + offsets[None, :]).ravel(), spec.lower[1], spec.upper[1]))
    out = []
    for D in durations:
        ind = sample_profile(spec.profile(np.array([1.0, float(D)]), pa), t, fwd.dt_s)
        den = float(np.sum(w * ind * ind))
        if den <= 0:
            continue
        s0 = float(np.clip(np.sum(w * ind * s_est) / den, spec.lower[0], spec.upper[0]))
        th = spec.clip(np.array([s0, D]))
        out.append((0.5 * float(np.sum(proxy_resid(th) ** 2)), th))
    return out


def _polish(prob: _Problem, starts: list, max_nfev: int):
    """Stage 2: least squares with the full forward model from every start; the best wins.

    With a drift the slope β enters the residuals linearly with a constant column τ/s: it is
    eliminated by variable projection (Golub & Pereyra 1973; for a constant linear column the
    projected residual P⊥ r and its Jacobian P⊥ J are exact), so the nonlinear search runs over
    σ_back and θ only; the result carries the full x and Jacobian (:func:`_drift_result`)."""
    from scipy.optimize import least_squares

    fwd, spec, pa = prob.forward, prob.spec, prob.pa
    cache: dict = {}
    n_nl = len(prob.lower) - prob.nd
    lo, hi, xs = prob.lower[:n_nl], prob.upper[:n_nl], prob.xscale[:n_nl]

    def model_resid(y):  # residuals without the drift, at the nonlinear parameters y
        key = y.tobytes()
        if key not in cache:
            sb, th, _ = prob.unpack(np.concatenate([y, [0.0] * prob.nd]))
            if len(cache) > 64:
                cache.clear()
            cache[key] = (fwd.energy_data(sb, spec.profile(th, pa)) - prob.U) / prob.s
        return cache[key]

    proj = _DriftProjection(prob.tau / prob.s) if prob.nd else None
    resid = model_resid if proj is None else (lambda y: proj.apply(model_resid(y)))

    def jac(y):
        J = _forward_jacobian(model_resid, y, lo, hi, xs)
        return J if proj is None else proj.apply(J)

    best, best_label, nfev = None, None, 0
    for label, th in starts:
        x0 = np.concatenate([[prob.sb0] * prob.nb, th])
        span = np.where(np.isfinite(hi - lo), hi - lo, 0.0)
        x0 = np.clip(x0, lo + 1e-9 * span, hi - 1e-9 * span)
        r = least_squares(resid, x0, jac=jac, bounds=(lo, hi), x_scale=xs, max_nfev=max_nfev,
                          xtol=1e-10, ftol=1e-10, gtol=1e-10)
        nfev += int(r.nfev) + int(r.njev or 0) * len(x0)
        log.debug("start %s: cost %.6g (%d evaluations)", label, r.cost, r.nfev)
        if best is None or r.cost < best.cost:
            best, best_label = r, label
    if proj is not None:
        best = _drift_result(best, model_resid, proj, lo, hi, xs)
        nfev += n_nl + 1
    return best, best_label, nfev


class _DriftProjection:
    """Least squares in the one linear column ``c`` (the weighted drift τ/s): β(r) = -c·r / c·c
    minimizes |r + β c|, and P⊥ r = r + β(r) c."""

    def __init__(self, c: np.ndarray):
        self.c = c
        self.cc = float(c @ c)

    def beta(self, r: np.ndarray):
        return -(self.c @ r) / self.cc

    def apply(self, r: np.ndarray) -> np.ndarray:
        b = self.beta(r)
        return r + (self.c * b if r.ndim == 1 else np.outer(self.c, b))


def _drift_result(best, model_resid, proj: _DriftProjection, lo, hi, xs):
    """The projected fit as the joint one: x = [y, β(y)], the residuals at it and the full
    Jacobian [J_model, τ/s] (all parameters, for the reported errors)."""
    y = best.x
    m = model_resid(y)
    beta = float(proj.beta(m))
    best.x = np.concatenate([y, [beta]])
    best.fun = m + beta * proj.c
    best.cost = 0.5 * float(best.fun @ best.fun)
    best.jac = np.column_stack([_forward_jacobian(model_resid, y, lo, hi, xs), proj.c])
    return best


def _uncertainties(prob: _Problem, best, absolute_sigma: bool) -> dict:
    """Covariance of the reported parameters, standard errors, σ_max with its delta-method error."""
    spec, nb, nd = prob.spec, prob.nb, prob.nd
    x = best.x
    sb, th, beta = prob.unpack(x)
    r = best.fun
    st = stats.information_criteria(float(np.sum(r * r)), r.size, len(spec.internal) + 1 + nd)
    cov_int, rank = stats.covariance(best.jac, 1.0 if absolute_sigma else st["chi2_red"])
    p = len(x)
    Tm = np.eye(p)
    Tm[nb:p - nd, nb:p - nd] = spec.transform()
    inf_int = ~np.isfinite(np.diag(cov_int))
    cov_fin = np.where(np.isfinite(cov_int), cov_int, 0.0)
    cov = Tm @ cov_fin @ Tm.T
    inf_rep = (np.abs(Tm) @ inf_int.astype(float)) > 0
    cov[inf_rep, :] = np.inf
    cov[:, inf_rep] = np.inf
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    rep = spec.reported_values(th)
    prof = spec.profile(th, prob.pa)
    g = np.zeros(p)
    for i in range(len(th)):
        h = 1e-5 * max(abs(th[i]), spec.scale[i] * 1e-2)
        tp_, tm_ = th.copy(), th.copy()
        tp_[i] = min(th[i] + h, spec.upper[i])
        tm_[i] = max(th[i] - h, spec.lower[i])
        if tp_[i] > tm_[i]:
            g[nb + i] = (spec.profile(tp_, prob.pa).sigma_max_kPa
                         - spec.profile(tm_, prob.pa).sigma_max_kPa) / (tp_[i] - tm_[i])
    var_smax = float("inf") if np.any((g != 0) & inf_int) else float(g @ cov_fin @ g)
    return {"x": x, "sb": float(sb), "th": th, "beta": float(beta), "profile": prof, "rep": rep, "cov": cov,
            "se": se, "rank": rank, "stats": st, "corr": stats.correlation(cov),
            "smax": float(prof.sigma_max_kPa), "smax_se": math.sqrt(var_smax) if var_smax >= 0 else float("nan")}


def _warnings(prob: _Problem, best, u: dict, law: str, quiet: bool) -> list:
    spec, nb, nd = prob.spec, prob.nb, prob.nd
    corr_names = (("sigma_back_kPa",) * nb) + tuple(spec.reported) + (("drift_pJ_per_s",) * nd)
    rep_x = np.concatenate([[u["sb"]] * nb, u["rep"], [u["beta"]] * nd])
    warns = stats.identifiability(prob.names()[:len(prob.names()) - nd], u["x"][:len(u["x"]) - nd],
                                  prob.lower[:len(prob.lower) - nd], prob.upper[:len(prob.upper) - nd])
    warns += stats.identifiability(corr_names[:len(corr_names) - nd], rep_x[:len(rep_x) - nd],
                                   stderr=u["se"][:len(u["se"]) - nd], corr=u["corr"][:len(rep_x) - nd, :len(rep_x) - nd])
    if nd:  # the drift may well be ~0: only its correlations are flagged
        c = u["corr"]
        for i, n in enumerate(corr_names[:-1]):
            if np.isfinite(c[i, -1]) and abs(c[i, -1]) > stats.CORRELATION_LIMIT:
                warns.append(f"{n}, drift_pJ_per_s: correlation {c[i, -1]:+.3f} (not separately identifiable)")
    if u["rank"] < len(u["x"]):
        warns.append(f"Jacobian rank {u['rank']} < {len(u['x'])} parameters: some combinations are not determined "
                     "by the data")
    if not best.success:
        warns.append(f"optimizer did not converge: {best.message}")
    for w in warns:
        log.log(logging.INFO if quiet else logging.WARNING, "%s + %s fit: %s", law, spec.name, w)
    return warns


def unweighted_statistics(st: dict, weighted: bool) -> dict:
    """The statistics named for what they are: without per-point std/sem the "chi2_red" key
    (kept for old readers) is RSS/dof in pJ², not a reduced χ²; then ``rss_pJ2``,
    ``rss_per_dof_pJ2`` and ``noise_estimate_pJ`` = √(RSS/dof) (the ±2σ band of fit.png) say
    so, and ``weighted`` is False."""
    if weighted:
        return {"weighted": True}
    q = st.get("chi2_red")
    return {"weighted": False, "rss_pJ2": st.get("rss"), "rss_per_dof_pJ2": q,
            "noise_estimate_pJ": math.sqrt(q) if q is not None and math.isfinite(q) and q >= 0 else None}


def fit_photoactivation(curve, forward: Forward, profile: str = "double-sigmoid", baseline=None,
                        start: Optional[Mapping] = None, free_background: bool = False, n_polish: int = 2,
                        absolute_sigma: bool = False, max_nfev: int = 400, quiet: bool = False,
                        pulse_onsets_s=None, drift: str = "none", tried: tuple = ()) -> PAFit:
    """Fit a PA stress profile to ``curve`` (see the module docstring).

    ``baseline``: a :class:`~optocell.fit.baseline.BaselineFit` for this law (fitted here if
    None); ``start``: optional starting values by reported name (e.g. a preset), always polished
    in addition to the data-driven starts; ``n_polish``: number of data-driven candidates
    polished with the full model; ``quiet``: log identifiability warnings at INFO instead of
    WARNING (used by the model selection for the combinations nobody asked for);
    ``pulse_onsets_s``: a pulse train (absolute onsets [s], the first one the curve's PA onset),
    every pulse with the same profile parameters; ``drift``: ``"none"`` or ``"linear"``
    (:mod:`.drift`; σ_back is then always fitted jointly with the slope: held at its baseline
    value the level at PA onset would be taken as exact and the slope's error underestimated,
    by ≈ 2× on the synthetic test curves). A local-PA forward model (``trace.local_pa``) fits
    the PA inside its region.
    """
    from .baseline import fit_baseline
    from .diagnostics import residual_diagnostics
    from .drift import Drift, check_drift

    t_begin = time.perf_counter()
    n_evals0 = forward.n_evals  # a Forward serves several fits (selection): count this one's only
    name = check_profile(profile)
    linear = check_drift(drift) == "linear"
    onsets = _check_onsets(pulse_onsets_s, curve)
    if baseline is None:
        baseline = fit_baseline(curve, forward, drift=drift)
    elif linear and baseline.drift is None:
        raise InputError("baseline_drift: the given baseline was fitted without drift")
    pa = float(curve.pa_time_s)
    offsets = None if onsets is None else [o - pa for o in onsets]
    window = offsets[1] if offsets else None
    spec = _Param(name, float(forward.time_s[-1] - pa), forward.dt_s, float(baseline.sigma_back_kPa), offsets)
    prob = _problem(curve, forward, spec, baseline, free_background or linear, linear)
    starts = _proxy_starts(prob, n_polish, window)
    if start:
        try:
            starts.insert(0, ("given", spec.from_reported(start)))
        except KeyError as exc:
            raise InputError(f"start: missing parameter {exc.args[0]} for the {name} profile") from None
    best, best_label, nfev = _polish(prob, starts, max_nfev)
    u = _uncertainties(prob, best, absolute_sigma)
    warns = _warnings(prob, best, u, forward.law, quiet)
    nb, nd = prob.nb, prob.nd
    dr = Drift(u["beta"], float(u["se"][-1]), pa, stage="joint") if nd else None
    base_grid = u["sb"] ** 2 * forward.unit_grid + (dr.at(forward.t_grid) if dr else 0.0)
    U_grid = forward.energy_grid(u["sb"], u["profile"]) + (dr.at(forward.t_grid) if dr else 0.0)
    model = forward.at_data(U_grid)
    used = tuple(dict.fromkeys(tuple(tried) + (("baseline_drift",) if linear else ())))
    diag = residual_diagnostics((curve.strain_energy_pJ - model) / prob.s, data=curve.strain_energy_pJ,
                                raw_residuals=curve.strain_energy_pJ - model, tried=used)
    if diag.exact:
        log.info("%s + %s fit: %s", forward.law, name, diag.message())
    if diag.systematic:
        warns.append(diag.message())
        log.log(logging.INFO if quiet else logging.WARNING, "%s + %s fit: %s", forward.law, name, diag.message())
    elapsed = time.perf_counter() - t_begin
    st = {**u["stats"], **unweighted_statistics(u["stats"], curve.sigma_pJ is not None)}
    log.info("%s + %s: cost %.6g, aic %.4g, %d evaluations, %.3f s", forward.law, name, best.cost, st["aic"], nfev,
             elapsed)
    _check_stress_range(u["sb"], u["smax"])
    se = u["se"]
    return PAFit(
        law=forward.law, profile_name=name, profile=u["profile"], sigma_back_kPa=u["sb"],
        sigma_back_stderr_kPa=float(se[0]) if nb else float(baseline.sigma_back_stderr_kPa),
        background_free=bool(nb), names=tuple(spec.reported), values=dict(zip(spec.reported, map(float, u["rep"]))),
        stderr=dict(zip(spec.reported, map(float, se[nb:len(se) - nd]))), correlation=u["corr"],
        correlation_names=(("sigma_back_kPa",) * nb) + tuple(spec.reported) + (("drift_pJ_per_s",) * nd),
        sigma_max_kPa=u["smax"], sigma_max_stderr_kPa=u["smax_se"], statistics=st, bounds=_bounds(prob),
        warnings=warns, success=bool(best.success), message=str(best.message), nfev=nfev,
        n_model_evaluations=1 + forward.n_evals - n_evals0, dt_sim_s=forward.dt_s, pa_time_s=pa, time_s=forward.time_s,
        data_pJ=curve.strain_energy_pJ, sigma_pJ=curve.sigma_pJ, model_pJ=model, t_grid_s=forward.t_grid,
        model_grid_pJ=U_grid, sigma_act_grid_kPa=forward.sample(u["profile"]), baseline=baseline,
        start={"chosen": best_label, "candidates": [lbl for lbl, _ in starts]}, timing_s=elapsed, drift=dr,
        diagnostics=diag, pulse_onsets_s=None if onsets is None else tuple(onsets),
        local_pa=bool(getattr(forward.trace, "local_pa", False)), baseline_grid_pJ=base_grid,
    )


#: the stress range [kPa] a result is trusted in (the limits of `sigma_back`)
STRESS_MAX_KPA = 1e6


class StressRangeError(InputError):
    """A fit whose stresses leave the trusted range (``--select`` records the combination as
    failed and goes on; refused if every combination fails so)."""


def _check_stress_range(sigma_back_kPa: float, sigma_max_kPa: float) -> None:
    """Refuse a fit whose stresses leave the stress range (``fit --lp 1e4`` reported σ_back 2.9e6
    kPa with exit 0): the inputs, most often l_p far beyond the pattern, cannot describe the data."""
    worst = max(abs(float(sigma_back_kPa)), abs(float(sigma_max_kPa)))
    if worst > STRESS_MAX_KPA or not math.isfinite(worst):
        raise StressRangeError(f"lp: the fit needs stresses of {worst:.3g} kPa (σ_back {sigma_back_kPa:.3g}, σ_max "
                         f"{sigma_max_kPa:.3g} kPa), beyond the stress range [-{STRESS_MAX_KPA:g}, {STRESS_MAX_KPA:g}] "
                         "kPa: check `lp` (an l_p far beyond the pattern leaves the substrate almost no energy) and "
                         "the energy unit of the data")


def _check_onsets(pulse_onsets_s, curve) -> Optional[list]:
    if pulse_onsets_s is None:
        return None
    try:
        onsets = sorted(float(o) for o in pulse_onsets_s)
    except (TypeError, ValueError):
        raise InputError(f"pulse_onsets: expected numbers [s], got {pulse_onsets_s!r}") from None
    if not onsets or not all(math.isfinite(o) for o in onsets):
        raise InputError("pulse_onsets: give at least one finite onset time [s]")
    if len(set(onsets)) < len(onsets):
        raise InputError("pulse_onsets: onset times must differ")
    if abs(onsets[0] - curve.pa_time_s) > 1e-9 * max(1.0, abs(onsets[0])):
        raise InputError(f"pulse_onsets: the first onset ({onsets[0]:g} s) must be the PA onset of the curve "
                         f"({curve.pa_time_s:g} s); give `pa_time` {onsets[0]:g} or leave `pa_time` out")
    if onsets[-1] >= float(curve.time_s[-1]):
        raise InputError(f"pulse_onsets: the last onset ({onsets[-1]:g} s) is after the data end ({curve.time_s[-1]:g} s)")
    return onsets


def _bounds(prob: _Problem) -> dict:
    spec = prob.spec
    bounds = {k: (float(lo), float(hi)) for k, lo, hi in
              zip(spec.reported, spec.reported_values(spec.lower), spec.reported_values(spec.upper))}
    if spec.name == "double-sigmoid":  # t_rel bounds follow from t_act + Δ
        bounds["t_rel_s"] = (float(spec.lower[1] + spec.lower[2]), float(spec.upper[1] + spec.upper[2]))
    if prob.nb:
        bounds["sigma_back_kPa"] = (float(prob.lower[0]), float(prob.upper[0]))
    return bounds


def _forward_jacobian(fun, x, lower, upper, scale, rel: float = 1e-6) -> np.ndarray:
    """One-sided finite-difference Jacobian with steps ``rel · max(|x_i|, scale_i)`` (absolute
    steps that stay finite at x_i = 0), stepping away from the nearer bound."""
    f0 = fun(x)
    J = np.empty((f0.size, x.size))
    for i in range(x.size):
        h = rel * max(abs(float(x[i])), float(scale[i]))
        if x[i] + h > upper[i]:
            h = -h
        xp = x.copy()
        xp[i] = x[i] + h
        J[:, i] = (fun(xp) - f0) / h
    return J


def fit_curve(curve, trace: TraceFn, law: str = "kelvin-voigt", profile: str = "double-sigmoid",
              dt_max_s: float = 1.0, lp_um: Optional[float] = None, lp_stderr_um: Optional[float] = None,
              lp_source: str = "given", decay=None, drift: str = "none", forwards: Optional[dict] = None,
              **kw) -> PAFit:
    """Baseline + PA fit of one (law, profile) combination with an already built trace.

    ``forwards``: a dict that receives ``{law: (Forward, BaselineFit)}``, for
    :func:`~optocell.fit.selection.select_models` (same curve, trace and options) to reuse."""
    from .baseline import fit_baseline

    fwd = Forward(trace, law, curve.time_s, dt_max_s)
    base = fit_baseline(curve, fwd, lp_um=lp_um, lp_stderr_um=lp_stderr_um, lp_source=lp_source, decay=decay,
                        drift=drift)
    if forwards is not None:
        forwards[fwd.law] = (fwd, base)
    return fit_photoactivation(curve, fwd, profile, baseline=base, drift=drift, **kw)
