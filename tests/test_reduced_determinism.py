"""Results of the reduced model are a function of their inputs, not of the cache history.

The Ritz-mode model of a system grows its basis for the protocols it serves (and a grown model
can come from the disk cache). Whatever ran before on the same system — other laws, step sizes,
protocols, local PA — an energy trace, a simulation or a fit must give exactly the numbers of a
cold process (bit for bit: every engine of a batch must agree, tests/test_batch_engines.py).
"""

from __future__ import annotations

import numpy as np
import pytest

import optocell as oc
from optocell import activation as act
from optocell.laws import get_law, run_in_steps
from optocell.reduced import build_reduced_model
from optocell.reduced_cache import reduced_model
from optocell.timecourse import Protocol, energy_trace, simulate

SB = 2.0
PROF = act.DoubleSigmoid(1.8, 79.0, 416.0, 33.0, 60.0)


@pytest.fixture(scope="module")
def system():
    return oc.build_system(oc.disc(500.0), oc.Model(lp=2.65), motor="y", mesh_size_um=2.0)


def _cold(system):
    """Forget the reduced models of ``system``, in memory and in the disk cache (the next call
    builds them anew)."""
    from optocell import cache

    for key in ("reduced:global", "reduced:local"):
        system._cache.pop(key, None)
    cache.clear(["reduced"])


def _warm(system):
    """Grow the system's reduced model with other laws, step sizes and a pulse train."""
    for law, dt in (("maxwell", 1.0), ("viscous", 0.5), ("kelvin-voigt", 5.0), ("maxwell", 0.25)):
        simulate(system, Protocol(SB, PROF, law, -50.0, 600.0, dt), with_force=False)
    simulate(system, Protocol(SB, PROF, "viscous", -50.0, 4000.0, 0.5), with_force=False)  # a long creep: many modes
    pulses = act.PulseTrain(tuple(act.Rectangular(3.0, 2.0, 10.0 * k) for k in range(5)))
    simulate(system, Protocol(SB, pulses, "kelvin-voigt", -20.0, 200.0, 1.0))


def test_energy_trace_same_after_other_runs(system):
    t = np.arange(-300.0, 1000.0 + 1e-9, 1.0)
    _cold(system)
    cold = {law: energy_trace(system, law, t, SB, PROF(t)) for law in ("kelvin-voigt", "elastic", "maxwell")}
    m_cold = reduced_model(system, False).m
    _warm(system)
    assert reduced_model(system, False).m > m_cold  # the other runs grew the basis
    for law, ref in cold.items():
        np.testing.assert_array_equal(energy_trace(system, law, t, SB, PROF(t)), ref, err_msg=law)


def test_first_and_later_calls_agree(system):
    """The first (checked) energy trace of a law equals the later (unchecked) ones bit for bit."""
    t = np.arange(-100.0, 600.0 + 1e-9, 1.0)
    _cold(system)
    first = energy_trace(system, "kelvin-voigt", t, SB, PROF(t))
    np.testing.assert_array_equal(energy_trace(system, "kelvin-voigt", t, SB, PROF(t)), first)


def test_protocol_order_does_not_matter(system):
    """A protocol gives the same numbers whether or not another protocol of the same law ran first."""
    pulses = act.PulseTrain(tuple(act.Rectangular(4.0, 3.0, 30.0 * k) for k in range(8)))
    p1 = Protocol(SB, pulses, "kelvin-voigt", -20.0, 300.0, 1.0)
    p2 = Protocol(SB, PROF, "kelvin-voigt", -300.0, 1000.0, 1.0)
    _cold(system)
    ref = simulate(system, p2, snapshot_every=200)
    _cold(system)
    simulate(system, p1)
    again = simulate(system, p2, snapshot_every=200)
    assert again.info["modes"] == ref.info["modes"]
    np.testing.assert_array_equal(again.strain_energy_pJ, ref.strain_energy_pJ)
    np.testing.assert_array_equal(again.total_force_nN, ref.total_force_nN)
    for (_, ua, _, _), (_, ub, _, _) in zip(again.snapshots, ref.snapshots):
        np.testing.assert_array_equal(ua, ub)


def test_fit_same_after_other_runs(system):
    """One photoactivation fit, cold and after the cache was grown by other protocols."""
    from optocell.fit.data import curve_from_arrays
    from optocell.fit.forward import system_trace
    from optocell.fit.photoactivation import fit_curve

    trace = system_trace(system)
    tg = np.arange(-300.0, 1500.0 + 1e-9, 1.0)
    u = trace("kelvin-voigt", tg, SB, PROF(tg))
    keep = slice(0, None, 60)
    rng = np.random.default_rng(3)
    curve = curve_from_arrays(tg[keep], u[keep] * (1 + 0.01 * rng.standard_normal(u[keep].size)))
    _cold(system)
    ref = fit_curve(curve, trace, "kelvin-voigt", "double-sigmoid", lp_um=2.65)
    _cold(system)
    _warm(system)
    again = fit_curve(curve, trace, "kelvin-voigt", "double-sigmoid", lp_um=2.65)
    assert again.values == ref.values and again.stderr == ref.stderr
    assert again.sigma_back_kPa == ref.sigma_back_kPa and again.statistics == ref.statistics
    assert again.nfev == ref.nfev


def test_fresh_model_equals_grown_model(system):
    """A model grown far beyond a law's needs gives that law the numbers of a fresh model."""
    t = np.arange(-50.0, 400.0 + 1e-9, 0.5)
    T = ((SB + PROF(t)) * system.tension_per_kPa)[:, None]
    tau = system.model.cell.tau_c
    fresh = build_reduced_model(system, False)
    ref = fresh.energy_trace("kelvin-voigt", tau, 0.5, T)
    grown = build_reduced_model(system, False)
    grown.run_modal("viscous", tau, 0.1, T)
    grown.run_modal("maxwell", tau, 0.5, np.repeat(T, 8, axis=0), n_run_in=100)  # a long creep: many modes
    assert grown.m > fresh.m
    np.testing.assert_array_equal(grown.energy_trace("kelvin-voigt", tau, 0.5, T), ref)


def test_long_fluid_run_gets_its_own_check(system):
    """A fluid creeps without bound, so a long run needs more modes than a short one of the same
    law and step; it gets them whether or not the short run came first, and both equal cold runs."""
    tau = system.model.cell.tau_c
    short = np.arange(-50.0, 300.0 + 1e-9, 1.0)
    long = np.arange(-50.0, 3000.0 + 1e-9, 1.0)
    _cold(system)
    ref_long = energy_trace(system, "maxwell", long, SB, PROF(long))
    _cold(system)
    ref_short = energy_trace(system, "maxwell", short, SB, PROF(short))
    rm = reduced_model(system, False)
    np.testing.assert_array_equal(energy_trace(system, "maxwell", long, SB, PROF(long)), ref_long)
    sizes = {k[-1]: v for k, v in rm.trusted.items() if k[0] == "maxwell"}
    assert len(sizes) == 2 and sizes[max(sizes)] > sizes[min(sizes)]  # the long run has more modes
    np.testing.assert_array_equal(energy_trace(system, "maxwell", short, SB, PROF(short)), ref_short)
    # and it is accurate: its own full-space trajectory residual is within the model's tolerance
    T = ((SB + PROF(long)) * system.tension_per_kPa)[:, None]
    n_run_in = run_in_steps("maxwell", None, tau, 1.0)
    ms = rm.modal_set(sizes[max(sizes)])
    c, w = rm._integrate(get_law("maxwell"), ms, tau, 1.0, T, n_run_in, "backward-euler", True)
    assert rm.trajectory_residual("maxwell", tau, 1.0, c, w, T, modes=ms) <= rm.traj_rtol
