"""Time courses U_s(t) before, during and after photoactivation (Sections 2, 7; Fig. 4).

``simulate(system, protocol)`` integrates one of the four laws of :mod:`optocell.laws` under
σ_m(x, t) = (σ_bck + σ_act(x, t)) N(x) and returns a :class:`TimeCourse`. Two backends give the
same numbers (tested to ≤ 1e-8 relative in U_s):

* ``"full"``: backward Euler on the full FE system, one factorization per (law, dt), reused
  every step;
* ``"reduced"``: the exact Ritz-mode model of :mod:`optocell.reduced`.

``backend="auto"`` (default) uses the reduced model; it verifies its own accuracy for the
protocol's step size and grows its basis, or raises, rather than degrade silently.

Times are in s relative to PA onset (t0 = 0 unless the profile says otherwise); the grid is
t_n = t_start + n dt for n = 0..N with t_N = t_end.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from . import activation as act
from . import observables as obs
from .errors import InputError, require, require_finite, require_positive
from .laws import FullContext, canonical_integrator, canonical_law, get_law, run_in_steps
from .reduced import ReducedModelError
from .reduced_cache import reduced_model
from .system import System

__all__ = ["MAX_STEPS", "Protocol", "TimeCourse", "simulate", "energy_trace", "summarize"]

log = logging.getLogger(__name__)

MAX_STEPS = 2_000_000


@dataclass(frozen=True)
class Protocol:
    """What to simulate: background stress, PA profile, law and time grid (lab units).

    Examples
    --------
    >>> from optocell import DoubleSigmoid, Protocol
    >>> p = Protocol(3.91, DoubleSigmoid(1.8, 79, 416, 33, 60), "kelvin-voigt", -300.0, 1000.0, 1.0)
    >>> p.n_steps, p.law
    (1300, 'kelvin-voigt')
    """

    sigma_back_kPa: float
    profile: object = field(default_factory=act.NoActivation)
    law: str = "kelvin-voigt"
    t_start_s: float = -300.0
    t_end_s: float = 1000.0
    dt_s: float = 1.0
    run_in_s: Optional[float] = None  # fluids only: run-in from rest before t_start (default 3 τ_c)
    integrator: str = "backward-euler"  # or "exact" (reduced backend; see optocell.laws)

    def __post_init__(self):
        object.__setattr__(self, "sigma_back_kPa", require_finite(self.sigma_back_kPa, "sigma_back"))
        object.__setattr__(self, "law", canonical_law(self.law))
        object.__setattr__(self, "integrator", canonical_integrator(self.integrator))
        t0 = require_finite(self.t_start_s, "t_start")
        t1 = require_finite(self.t_end_s, "t_end")
        dt = require_positive(self.dt_s, "dt", "s")
        require(t1 > t0, "t_end", f"must be later than t_start ({t0:g} s), got {t1:g}")
        n = (t1 - t0) / dt
        require(n <= MAX_STEPS, "dt", f"gives {n:.3g} steps; at most {MAX_STEPS} allowed")
        require(abs(round(n) * dt - (t1 - t0)) <= 1e-9 * (t1 - t0), "dt",
                f"must divide t_end - t_start = {t1 - t0:g} s into whole steps, got {dt:g} s")
        if self.run_in_s is not None:
            r = require_finite(self.run_in_s, "run_in")
            require(r >= 0, "run_in", f"must be ≥ 0 s, got {r:g}")

    @property
    def n_steps(self) -> int:
        return int(round((self.t_end_s - self.t_start_s) / self.dt_s))

    @property
    def times_s(self) -> np.ndarray:
        return self.t_start_s + self.dt_s * np.arange(self.n_steps + 1)

    def run_in_steps(self, tau_c: float) -> int:
        return run_in_steps(self.law, self.run_in_s, tau_c, self.dt_s)

    def describe(self) -> dict:
        d = {
            "law": self.law,
            "sigma_back_kPa": self.sigma_back_kPa,
            "t_start_s": self.t_start_s,
            "t_end_s": self.t_end_s,
            "dt_s": self.dt_s,
            "integrator": self.integrator,
            "profile": getattr(self.profile, "name", str(self.profile)),
        }
        d.update(self.profile.params() if hasattr(self.profile, "params") else {})
        return d


@dataclass(eq=False)
class TimeCourse:
    """Result of :func:`simulate` (arrays over the time grid, lab units in the names).

    Examples
    --------
    See :func:`simulate` (a run checked against the static solution); ``TimeCourse.summary()``
    holds the numbers ``optocell simulate`` prints.
    """

    time_s: np.ndarray
    sigma_act_kPa: np.ndarray
    strain_energy_pJ: np.ndarray
    total_force_nN: Optional[np.ndarray]
    protocol: Protocol
    backend: str
    info: dict = field(default_factory=dict)
    snapshots: list = field(default_factory=list)  # [(t_s, u, w_or_None, tensions)]; w: Maxwell history field

    def summary(self) -> dict:
        return summarize(self)


def _tensions(system: System, protocol: Protocol, t: np.ndarray, local: bool) -> np.ndarray:
    """(n_steps, J) motor tensions [nN/µm] multiplying the load fields."""
    h = system.tension_per_kPa
    sa = np.asarray(protocol.profile(t), dtype=float)
    if local:
        return np.column_stack([np.full_like(t, protocol.sigma_back_kPa * h), sa * h])
    return ((protocol.sigma_back_kPa + sa) * h)[:, None]


def _loads(system: System, local: bool) -> np.ndarray:
    ops = system.ops
    return np.column_stack([ops.f_motor, ops.f_pa]) if local else ops.f_motor[:, None]


def simulate(*args, **kw) -> "TimeCourse":
    """Integrate ``protocol`` on ``system``; see the module docstring for the backends.

    ``simulate(system, protocol, backend="auto", with_force=True, snapshot_every=0, progress=None)``

    Parameters
    ----------
    system : System
    protocol : Protocol
    backend : {"auto", "reduced", "full"}
        ``auto``: the reduced model, checked against the full one a posteriori.

    Returns
    -------
    TimeCourse

    Examples
    --------
    >>> from optocell import DoubleSigmoid, Model, Protocol, build_system, disc, simulate
    >>> s = build_system(disc(300.0), Model(lp=4.0), "y", mesh_size_um=3.0)
    >>> tc = simulate(s, Protocol(3.0, DoubleSigmoid(1.8, 79, 416, 33, 60), "kelvin-voigt", -50.0, 600.0, 1.0))
    >>> d = tc.summary()
    >>> from optocell import solve_static  # the baseline is the static equilibrium at σ_back
    >>> abs(d["baseline_strain_energy_pJ"] / solve_static(s, 3.0).strain_energy_pJ - 1) < 1e-12
    True
    >>> d["peak_strain_energy_pJ"] > d["baseline_strain_energy_pJ"]
    True
    """
    from .blas import single_thread_blas

    with single_thread_blas():
        return _simulate(*args, **kw)


def _reduced_outputs(system, rm, c, w_hist, modes, T, t, with_force, snapshot_every):
    """``(U_s, F_tot or None, snapshots, info)`` of a modal trajectory ``c``."""
    U = rm.energy_pJ(c, modes)
    F = None
    info = {"modes": modes.size, "reduced_residual_rtol": rm.rtol}
    if with_force:  # how F_tot was summed: series (certified ≤ 1e-10 of max), exact, rank-1
        _, wq = system.ops.adhesive_quadrature
        fstats = {}
        F = obs.total_force_modal_nN(system.Y, rm.quadrature_values(modes), wq, c, stats=fstats)
        info["force_evaluation"] = fstats.get("method")
        info["force_bound_relative"] = fstats.get("bound_rel", 0.0)
    snaps = []
    if snapshot_every:
        Phi = rm.phi(modes)
        for n in range(0, len(t), snapshot_every):
            w_n = None if w_hist is None else Phi @ w_hist[n]
            snaps.append((float(t[n]), Phi @ c[n], w_n, T[n]))
    return U, F, snaps, info


def _simulate(
    system: System,
    protocol: Protocol,
    backend: str = "auto",
    with_force: bool = True,
    snapshot_every: int = 0,
    progress: Optional[Callable[[int, int], None]] = None,
) -> TimeCourse:
    if backend not in ("auto", "full", "reduced"):
        raise InputError(f"backend: must be auto, full or reduced, got {backend!r}")
    t = protocol.times_s
    local = system.ops.pa_separate  # local PA or a separate PA orientation: two load fields
    T = _tensions(system, protocol, t, local)
    tau = system.model.cell.tau_c
    n_run_in = protocol.run_in_steps(tau)
    t_wall = time.perf_counter()
    chosen = "reduced" if backend == "auto" else backend
    exact = protocol.integrator == "exact"
    if exact and chosen == "full":
        raise InputError("integrator: 'exact' integrates the modal equations of the reduced model; "
                         "use backend auto or reduced, or integrator backward-euler with the full backend")
    snaps = []
    rm = c = None
    if chosen == "reduced":
        rm = reduced_model(system, local)
        try:
            c, w_hist, modes = rm.run_modal(protocol.law, tau, protocol.dt_s, T, n_run_in, with_history=True,
                                            integrator=protocol.integrator)
        except ReducedModelError as exc:
            if backend == "reduced" or exact:
                raise
            log.warning("reduced model not accurate enough here (%s); using full FE time stepping", exc)
            chosen = "full"
    if chosen == "reduced":
        U, F, snaps, info = _reduced_outputs(system, rm, c, w_hist, modes, T, t, with_force, snapshot_every)
    else:
        from .resources import check_time_steps

        check_time_steps(n_run_in + protocol.n_steps, system.ops.n_dofs)  # bounded: refuse what cannot finish
        U, F, snaps = _full(system, protocol, T, n_run_in, with_force, snapshot_every, progress)
        info = {"factorization": system.static_solver.backend}
    info["wall_s"] = time.perf_counter() - t_wall
    info["run_in_steps"] = n_run_in
    info["integrator"] = protocol.integrator
    info["local_pa"] = local
    sa = np.asarray(protocol.profile(t), dtype=float)
    return TimeCourse(t, sa, np.asarray(U), None if F is None else np.asarray(F), protocol, chosen, info, snaps)


def _full(system, protocol, T, n_run_in, with_force, snapshot_every, progress):
    """Backward Euler on the full FE system with the law's step (one factorization per dt)."""
    law = get_law(protocol.law)
    tau = system.model.cell.tau_c
    dt = protocol.dt_s
    K, A, M_Y = system.K, system.A, system.M_Y
    loads = _loads(system, T.shape[1] == 2)
    nsteps = T.shape[0]
    U = np.empty(nsteps)
    Fo = np.empty(nsteps) if with_force else None
    snaps = []
    ops = system.ops
    coeff = system.energy_coeff

    def record(n, u, w=None):
        U[n] = obs.strain_energy_pJ(ops, coeff, u)
        if with_force:
            Fo[n] = obs.total_force_nN(ops, system.Y, u)
        if snapshot_every and n % snapshot_every == 0:
            snaps.append((float(protocol.times_s[n]), u.copy(), None if w is None else w.copy(), T[n].copy()))
        if progress is not None:
            progress(n, nsteps)

    M, name = law.step_matrix(K, A, M_Y, tau, dt)
    ctx = FullContext(K, A, M_Y, tau, dt, system.static_solver, system.factor(name, lambda: M))
    u, w = law.full_start(ctx, loads @ T[0], n_run_in)
    record(0, u, w)
    for n in range(1, nsteps):
        u, w = law.full_step(ctx, u, w, loads @ T[n])
        record(n, u, w)
    return U, Fo, snaps


def energy_trace(system: System, law: str, t_grid_s, sigma_back_kPa: float, sigma_act_kPa,
                 local_pa: bool = False, integrator: str = "backward-euler") -> np.ndarray:
    """Fast U_s(t) [pJ] on a uniform grid for a PA stress history (the fit's forward model).

    Solids start from equilibrium at ``t_grid_s[0]``; fluids from rest with the default
    run-in (3 τ_c) under σ_back. Uses the cached reduced model (no re-assembly, no
    re-factorization). ``local_pa``: σ_act acts only on the system's PA region (built with
    ``pa_region``), σ_back everywhere; otherwise σ_act adds to σ_back on the whole cell.
    A system built with ``pa_motor`` applies σ_act with its own orientation (and only in the
    PA region, if the system has one). ``integrator`` as in :class:`Protocol`.

    Examples
    --------
    >>> import numpy as np
    >>> from optocell import Model, build_system, disc, energy_trace
    >>> s = build_system(disc(300.0), Model(lp=4.0), "y", mesh_size_um=3.0)
    >>> t = np.arange(-10.0, 100.0, 1.0)
    >>> U = energy_trace(s, "elastic", t, 3.0, np.where(t >= 0, 1.0, 0.0))
    >>> round(float(U[-1] / U[0]), 9)  # elastic: U_s ∝ σ², (3 + 1)² / 3² after the step
    1.777777778
    """
    t = np.asarray(t_grid_s, dtype=float)
    law = canonical_law(law)
    if t.ndim != 1 or t.size < 2:
        raise InputError("t_grid: needs at least two times")
    dts = np.diff(t)
    dt = float(dts[0])
    if dt <= 0 or np.max(np.abs(dts - dt)) > 1e-9 * max(1.0, abs(dt)):
        raise InputError("t_grid: must be uniform and increasing")
    tau = system.model.cell.tau_c
    h = system.tension_per_kPa
    sa = np.broadcast_to(np.asarray(sigma_act_kPa, dtype=float), t.shape)
    # a PA stress with its own orientation (system built with pa_motor) always needs its own
    # load f_pa (T_bck f + T_act f_pa), as does local PA
    two = bool(local_pa) or system.ops.pa_motor is not None
    if two:
        T = np.column_stack([np.full(t.shape, float(sigma_back_kPa) * h), sa * h])
    else:
        T = ((float(sigma_back_kPa) + sa) * h)[:, None]
    n_run_in = run_in_steps(law, None, tau, dt)
    from .blas import single_thread_blas

    with single_thread_blas():
        rm = reduced_model(system, local_pa=two)
        return rm.energy_trace(law, tau, dt, T, n_run_in, integrator=integrator)


def summarize(tc: TimeCourse) -> dict:
    """Baseline, peak, time of peak, relative increase, half-return time (keys carry units).

    * baseline: mean U_s over the frames before PA onset (t < t0, at least the first frame);
    * peak: max U_s at t ≥ t0; relative increase = (peak - baseline) / baseline;
    * half_return_time_s: first time after the peak at which U_s is back below
      baseline + (peak - baseline)/2 (None if it never returns within the run).
    """
    t, U = tc.time_s, tc.strain_energy_pJ
    t0 = _onset(tc.protocol.profile)
    pre = t < t0
    if not np.any(pre):
        pre = np.zeros_like(t, dtype=bool)
        pre[0] = True
    base = float(np.mean(U[pre]))
    post = ~pre
    idx = np.flatnonzero(post) if np.any(post) else np.arange(len(t))
    top = float(np.max(U[idx]))
    # first frame of the maximum (a plateau must not be decided by round-off)
    i_peak = int(idx[np.flatnonzero(U[idx] >= top - 1e-12 * abs(top))[0]])
    peak = float(U[i_peak])
    half = base + 0.5 * (peak - base)
    after = np.flatnonzero((np.arange(len(t)) > i_peak) & (U <= half))
    half_t = float(t[after[0]]) if after.size and peak > base else None
    drift = None
    if np.sum(pre) >= 2:
        u_pre = U[pre]
        drift = float((u_pre[-1] - u_pre[0]) / u_pre[0]) if u_pre[0] != 0 else None
    out = {
        "baseline_strain_energy_pJ": base,
        "peak_strain_energy_pJ": peak,
        "peak_time_s": float(t[i_peak]),
        "relative_increase": (peak - base) / base if base > 0 else None,
        "half_return_time_s": half_t,
        "half_return_after_peak_s": None if half_t is None else half_t - float(t[i_peak]),
        "final_strain_energy_pJ": float(U[-1]),
        "final_over_baseline": float(U[-1] / base) if base > 0 else None,
        "baseline_drift_relative": drift,
        "sigma_max_kPa": float(getattr(tc.protocol.profile, "sigma_max_kPa", float(np.max(tc.sigma_act_kPa)))),
        "sigma_act_peak_on_grid_kPa": float(np.max(tc.sigma_act_kPa)),
        "backend": tc.backend,
    }
    if tc.total_force_nN is not None:
        F = tc.total_force_nN
        out["baseline_total_force_nN"] = float(np.mean(F[pre]))
        out["peak_total_force_nN"] = float(np.max(F[post])) if np.any(post) else float(np.max(F))
    if get_law(tc.protocol.law).fluid:
        n = tc.info.get("run_in_steps", 0)
        out["baseline_treatment"] = (
            f"fluid started at rest (u = 0) with sigma_back switched on {n * tc.protocol.dt_s:g} s before t_start; "
            "no steady state exists, the baseline drifts (see baseline_drift_relative)"
        )
    else:
        out["baseline_treatment"] = "exact static equilibrium under sigma_back at t_start"
    return out


def _onset(profile) -> float:
    t0 = getattr(profile, "t0_s", None)
    if t0 is not None:
        return float(t0)
    pulses = getattr(profile, "pulses", None)
    if pulses:
        return min(_onset(p) for p in pulses)
    return 0.0
