"""The forward model of the PA fit (supplement Section 8): a measured curve's times on one
uniform simulation grid, and the energy trace of a built system on it.

:class:`Forward` wraps an energy trace function ``trace(law, t_grid_s, sigma_back_kPa,
sigma_act_kPa) -> U_s [pJ]`` (for a real cell: ``optocell.timecourse.energy_trace`` bound to a
:class:`~optocell.system.System`, see :func:`system_trace` / :func:`build_trace`) on one uniform
simulation grid from the first to the last data time (dt ≤ ``dt_max_s``, default 1 s). The
system starts at the first data time (static equilibrium for solids, rest for fluids). Model
energies are interpolated linearly to the data times. The system is built once, before any
fit; the optimizer only calls the trace. σ_act is sampled on the grid by the profile itself
(:meth:`optocell.activation._Profile.sample`; the rectangular edge as covered fractions).
"""

from __future__ import annotations

import logging
import math
import time
from typing import Callable, Optional

import numpy as np

from ..activation import NoActivation
from ..errors import InputError, require_positive
from ..laws import fittable_law
from ..params import DEFAULT_AREA_UM2

log = logging.getLogger(__name__)

__all__ = ["TraceFn", "system_trace", "build_trace", "Forward",
           "DT_REFUSE_INTERVALS", "check_dt"]

TraceFn = Callable[[str, np.ndarray, float, np.ndarray], np.ndarray]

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


def build_trace(pattern="disc", area_um2: float = DEFAULT_AREA_UM2, lp_um: Optional[float] = None, motor="default",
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


#: a simulation step up to this many data intervals is accepted with a warning; beyond, refused
DT_REFUSE_INTERVALS = 10.0
_DT_WARNED: set = set()


def check_dt(dt_max: float, t: np.ndarray) -> None:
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
        self.law = fittable_law(law)
        t = np.asarray(time_s, dtype=float)
        dt_max = require_positive(dt_max_s, "dt", "s")  # the simulation step
        t0, t1 = float(t[0]), float(t[-1])
        n = max(2, int(math.ceil((t1 - t0) / dt_max - 1e-9)) + 1)
        if n > 2_000_000:
            raise InputError(f"dt: {dt_max:g} s gives {n} simulation steps for {t1 - t0:g} s of data; use a larger step")
        check_dt(dt_max, t)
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

    def stress_quadratic(self) -> bool:
        """Whether U is a quadratic form of (σ_back, σ_act), U(λσb, λσa) = λ² U(σb, σa) and
        quadratic along σa (checked once on this grid, to 1e-9 of the energies; four runs not
        counted in ``n_evals``): true of every linear law from equilibrium or rest. The solver
        then takes the σ_back and σ0 columns of its Jacobian from the form (:mod:`.solver`)."""
        if not hasattr(self, "_quadratic"):
            sa = np.linspace(0.0, 1.0, self.t_grid.size)

            def U(sb, k):
                return np.asarray(self.trace(self.law, self.t_grid, sb, k * sa), dtype=float)

            u0, u1, u2, u3, h = U(1.0, 0.0), U(1.0, 1.0), U(1.0, 2.0), U(1.0, 3.0), U(2.0, 2.0)
            tol = 1e-9 * max(float(np.max(np.abs([u0, u1, u2, u3]))), 1e-300)
            self._quadratic = bool(np.max(np.abs(u3 - 3.0 * u2 + 3.0 * u1 - u0)) <= tol
                                   and np.max(np.abs(h - 4.0 * u1)) <= 4.0 * tol
                                   and np.max(np.abs(u0 - self.unit_grid)) <= tol)
        return self._quadratic

    def at_data(self, U_grid: np.ndarray) -> np.ndarray:
        return U_grid[self._i] * (1.0 - self._w) + U_grid[self._i + 1] * self._w

    def sample(self, profile) -> np.ndarray:
        return profile.sample(self.t_grid, self.dt_s)

    def energy_grid(self, sigma_back_kPa: float, profile) -> np.ndarray:
        if isinstance(profile, NoActivation) or profile is None:
            return sigma_back_kPa**2 * self.unit_grid
        return self._run(sigma_back_kPa, self.sample(profile))

    def energy_data(self, sigma_back_kPa: float, profile) -> np.ndarray:
        return self.at_data(self.energy_grid(sigma_back_kPa, profile))
