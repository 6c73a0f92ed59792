"""Law objects and the two modal integrators: backward Euler (the paper's method, default) and
the exact exponential integrator (exact for σ_act linear between grid times).

Checks: the exact integrator is exact for piecewise-linear stress (a coarse step gives the fine
step's values), backward Euler differs from it by O(dt) (order ≈ 1), the step coefficients
against closed forms and their limits, the default is unchanged, and a new law is one class.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from optocell import activation as act
from optocell import laws, patterns
from optocell.errors import InputError
from optocell.params import Model
from optocell.system import build_system
from optocell.timecourse import Protocol, energy_trace, simulate

SB = 4.0
DYNAMIC = ("kelvin-voigt", "maxwell", "viscous")


@pytest.fixture(scope="module")
def disc():
    return build_system(patterns.disc(1000.0), Model(lp=4.0), "y", 2.0)


def _ramps(t):
    """Piecewise-linear σ_act [kPa] with kinks at multiples of 20 s (0 before t = 0)."""
    knots = np.array([-100.0, 0.0, 20.0, 60.0, 140.0, 200.0, 300.0])
    vals = np.array([0.0, 0.0, 1.5, 1.0, 2.0, 0.2, 0.0])
    return np.interp(t, knots, vals)


def _smooth(t):
    """Eq. 34 without the cut at the onset (smooth, ≈ 0.026 kPa at t = -40 s) [kPa]."""
    from scipy.special import expit

    return 1.8 * expit((t - 79.0) / 33.0) * expit(-(t - 416.0) / 60.0)


def _energy(system, law, profile, dt, integrator, t0=-100.0, t1=300.0):
    # any callable σ_act(t) serves as the profile; the fluids run in for 40 s (a multiple of dt)
    p = Protocol(SB, profile, law, t0, t1, dt, run_in_s=40.0, integrator=integrator)
    return simulate(system, p, with_force=False).strain_energy_pJ


@pytest.mark.parametrize("law", DYNAMIC + ("elastic",))
def test_exact_integrator_is_exact_for_piecewise_linear_stress(disc, law):
    Uc = _energy(disc, law, _ramps, 20.0, "exact")
    Uf = _energy(disc, law, _ramps, 0.5, "exact")
    d = np.max(np.abs(Uf[::40] - Uc) / Uc)
    assert d < 1e-10, d
    # backward Euler is not: the coarse step is visibly off
    Ub = _energy(disc, law, _ramps, 20.0, "backward-euler")
    if law != "elastic":
        assert np.max(np.abs(Ub - Uc) / Uc) > 1e-3
    else:  # quasi-static: no memory, both integrators give the static solution at every time
        np.testing.assert_allclose(Ub, Uc, rtol=1e-12)


@pytest.mark.parametrize("law", DYNAMIC)
def test_backward_euler_minus_exact_is_first_order(disc, law, record_property):
    errs = []
    dts = (2.0, 1.0, 0.5, 0.25)
    for dt in dts:
        be = _energy(disc, law, _smooth, dt, "backward-euler", -40.0, 600.0)
        ex = _energy(disc, law, _smooth, dt, "exact", -40.0, 600.0)
        step = int(round(4.0 / dt))  # common times every 4 s
        errs.append(float(np.max(np.abs(be[::step] - ex[::step]) / np.abs(ex[::step]))))
    orders = [math.log2(errs[i] / errs[i + 1]) for i in range(len(errs) - 1)]
    record_property(f"be_vs_exact_{law}", errs)
    record_property(f"be_vs_exact_order_{law}", orders)
    assert all(e > 1e-6 for e in errs)  # a real difference, not round-off
    # pre-asymptotic at the coarsest step (modes with τκ < dt), then order 1
    assert all(0.75 < o < 1.15 for o in orders) and 0.9 < orders[-1] < 1.1, (errs, orders)


def test_exact_and_backward_euler_converge_to_each_other(disc):
    prof = act.Exponential(1.5, 100.0, 30.0, 40.0)
    kw = dict(t_start_s=-50.0, t_end_s=400.0)
    ex = simulate(disc, Protocol(SB, prof, "kelvin-voigt", dt_s=0.25, integrator="exact", **kw), with_force=False)
    be = simulate(disc, Protocol(SB, prof, "kelvin-voigt", dt_s=0.25, **kw), with_force=False)
    rel = np.max(np.abs(be.strain_energy_pJ - ex.strain_energy_pJ) / ex.strain_energy_pJ)
    assert 1e-6 < rel < 5e-3
    assert ex.info["integrator"] == "exact" and be.info["integrator"] == "backward-euler"


def test_default_is_backward_euler_and_unchanged(disc):
    prof = act.DoubleSigmoid(1.8, 79.0, 416.0, 33.0, 60.0)
    p = Protocol(SB, prof, "kelvin-voigt", -50.0, 400.0, 1.0)
    assert p.integrator == "backward-euler" and p.describe()["integrator"] == "backward-euler"
    a = simulate(disc, p, with_force=False).strain_energy_pJ
    b = simulate(disc, Protocol(SB, prof, "kelvin-voigt", -50.0, 400.0, 1.0, integrator="be"),
                 with_force=False).strain_energy_pJ
    full = simulate(disc, p, backend="full", with_force=False).strain_energy_pJ
    np.testing.assert_array_equal(a, b)
    assert np.max(np.abs(a - full) / full) < 1e-8


def test_exact_needs_the_reduced_backend(disc):
    p = Protocol(SB, act.NoActivation(), "kelvin-voigt", -10.0, 10.0, 1.0, integrator="exact")
    with pytest.raises(InputError, match="integrator"):
        simulate(disc, p, backend="full")
    with pytest.raises(InputError, match="integrator: must be one of backward-euler, exact"):
        Protocol(SB, act.NoActivation(), "kelvin-voigt", integrator="rk4")


def test_step_coefficients_closed_forms():
    # a x' + b x = f, f linear over one step: x(dt) from the exact solution
    a = np.array([2.0, 0.3, 1e-3, 7.0, 0.0])
    b = np.array([1.0, 0.5, 2.0, 0.0, 4.0])
    dt, x0, f0, f1 = 0.7, 0.4, 1.3, -0.6
    E, p, q = laws.step_coefficients(a, b, dt, "exact")
    for i in range(len(a)):
        if a[i] == 0:
            want = f1 / b[i]
        elif b[i] == 0:
            want = x0 + dt * (f0 + f1) / (2 * a[i])
        else:
            lam = b[i] / a[i]
            s = (f1 - f0) / dt
            xp = lambda t: (f0 + s * t) / b[i] - s * a[i] / b[i] ** 2  # noqa: E731  particular solution
            want = xp(dt) + (x0 - xp(0.0)) * math.exp(-lam * dt)
        got = E[i] * x0 + p[i] * f0 + q[i] * f1
        assert got == pytest.approx(want, rel=1e-13, abs=1e-15), i
    Eb, pb, qb = laws.step_coefficients(a, b, dt, "backward-euler")
    np.testing.assert_allclose(Eb * x0 + qb * f1, (a * x0 + dt * f1) / (a + b * dt), rtol=1e-15)
    assert np.all(pb == 0)


def test_law_aliases_one_table():
    assert laws.canonical_law("solid") == "elastic" == laws.canonical_law("elastic-solid")
    assert laws.canonical_law("Kelvin_Voigt") == "kelvin-voigt" == laws.canonical_law("KV")
    assert laws.canonical_law("viscoelastic fluid") == "maxwell"
    assert laws.canonical_law("fluid") == "viscous" == laws.canonical_law("viscous-fluid")
    assert laws.canonical_law(laws.get_law("maxwell")) == "maxwell"
    with pytest.raises(InputError, match="model: must be one of kelvin-voigt, elastic, maxwell, viscous"):
        laws.canonical_law("plastic")
    assert laws.FLUIDS == ("maxwell", "viscous") and laws.SOLIDS == ("kelvin-voigt", "elastic")
    assert act.canonical_profile("sigmoid") == "double-sigmoid" == act.canonical_profile("Double_Sigmoid")
    assert act.canonical_profile("rect") == "rectangular"
    with pytest.raises(InputError, match="profile"):
        act.canonical_profile("gaussian")


def test_a_new_law_is_one_class(disc, monkeypatch):
    """A law defined in one class (here a Kelvin-Voigt copy) runs on both backends."""

    class KVCopy(laws.KelvinVoigt):
        name = "kv-copy"

    monkeypatch.setitem(laws.LAW_CLASSES, "kv-copy", KVCopy)
    prof = act.Rectangular(1.5, 100.0)
    ref = simulate(disc, Protocol(SB, prof, "kelvin-voigt", -20.0, 200.0, 1.0), with_force=False).strain_energy_pJ
    for backend in ("reduced", "full"):
        new = simulate(disc, Protocol(SB, prof, "kv-copy", -20.0, 200.0, 1.0), backend=backend, with_force=False)
        np.testing.assert_allclose(new.strain_energy_pJ, ref, rtol=1e-8)


def test_a_law_keeps_its_checked_modes_when_the_basis_grows(monkeypatch):
    """KV checked with m0 modes gives the same numbers after Maxwell grew the shared basis."""
    from optocell.reduced_cache import reduced_model
    from optocell.system import System

    # a fresh System (empty in-process caches) and no disk cache: a basis grown by an earlier
    # test of this process (same content, same SYSTEMS entry) or stored on disk must not be
    # reused, or Maxwell has nothing left to grow (the order-dependent 'assert 40 > 40')
    monkeypatch.setenv("OPTOCELL_CACHE_DIR", "off")
    shared = build_system(patterns.disc(1000.0), Model(lp=3.9), "y", 2.0)
    s = System(shared.pattern, shared.model, shared.ops)
    prof = act.DoubleSigmoid(1.8, 79.0, 416.0, 33.0, 60.0)
    kv = Protocol(SB, prof, "kelvin-voigt", -50.0, 600.0, 1.0)
    first = simulate(s, kv)
    rm = reduced_model(s, False)
    m0 = rm.m
    # a long fluid run: its check window grows with the run, so it needs clearly more modes than KV
    # (32 -> 72 here; a run as short as KV's asked for 40, and KV itself took 40 in some xdist orders)
    simulate(s, Protocol(SB, prof, "maxwell", -50.0, 4000.0, 1.0), with_force=False)
    assert rm.m > m0  # the fluid needed more modes
    again = simulate(s, kv, snapshot_every=100)
    np.testing.assert_array_equal(again.strain_energy_pJ, first.strain_energy_pJ)
    np.testing.assert_allclose(again.total_force_nN, first.total_force_nN, rtol=1e-12)
    full = simulate(s, kv, backend="full", snapshot_every=100)
    for (_, ur, _, _), (_, uf, _, _) in zip(again.snapshots, full.snapshots):
        assert np.linalg.norm(ur - uf) <= 1e-7 * np.linalg.norm(uf)
    t = kv.times_s
    U = energy_trace(s, "kelvin-voigt", t, SB, prof(t))
    np.testing.assert_allclose(U, first.strain_energy_pJ, rtol=1e-13)
    # the public run() gives the same displacements in the coordinates of the grown basis
    from optocell.timecourse import _tensions

    Tn = _tensions(s, kv, t, False)
    ck, _, modes = rm.run_modal("kelvin-voigt", s.model.cell.tau_c, 1.0, Tn)
    assert modes.size == m0 < rm.m
    cm = rm.run("kelvin-voigt", s.model.cell.tau_c, 1.0, Tn)
    idx = [0, 100, 300, 650]
    ref = rm.phi(modes) @ ck[idx].T
    assert np.linalg.norm(rm.Phi @ cm[idx].T - ref) <= 1e-12 * np.linalg.norm(ref)


@pytest.mark.parametrize("law", ("kelvin-voigt", "elastic", "maxwell", "viscous"))
@pytest.mark.parametrize("integrator", ("backward-euler", "exact"))
def test_energy_trace_equals_simulate(disc, law, integrator):
    """The fit's forward model (energy only, no trajectory formed) gives simulate's U_s."""
    prof = act.DoubleSigmoid(1.8, 79.0, 416.0, 33.0, 60.0)
    p = Protocol(SB, prof, law, -100.0, 900.0, 1.0, integrator=integrator)
    ref = simulate(disc, p, with_force=False).strain_energy_pJ
    t = p.times_s
    for _ in range(2):  # first call checks the trajectory, the second takes the energy-only path
        U = energy_trace(disc, law, t, SB, prof(t), integrator=integrator)
        np.testing.assert_allclose(U, ref, rtol=1e-13)


def test_energy_trace_two_loads_equals_simulate():
    from optocell.mesh import HalfPlane

    s = build_system(patterns.disc(1000.0), Model(lp=4.0), "y", 2.0, pa_region=HalfPlane(0.0, 0.0))
    prof = act.Exponential(1.5, 100.0, 30.0, 40.0)
    for law in ("kelvin-voigt", "maxwell", "elastic"):
        p = Protocol(SB, prof, law, -50.0, 500.0, 1.0)
        ref = simulate(s, p, with_force=False).strain_energy_pJ
        t = p.times_s
        for _ in range(2):
            np.testing.assert_allclose(energy_trace(s, law, t, SB, prof(t), local_pa=True), ref, rtol=1e-13)


@pytest.mark.parametrize("n", [0, 1, 15, 16, 17, 255, 257, 4000])
def test_linear_scan_equals_the_step_by_step_recursion(n):
    """The blocked scan behind every modal run is the recursion x_{k+1} = E x_k + g_k (to
    rounding), for every block boundary case, quasi-static modes (E = 0) and E = 1 (fluids)."""
    from optocell.laws import filter_modes, linear_scan

    rng = np.random.default_rng(n)
    m = 7
    E = np.concatenate([[0.0, 1.0], rng.uniform(0.0, 1.0, m - 2)])
    g = rng.normal(size=(m, n))
    x0 = rng.normal(size=m)
    ref = np.empty((m, n + 1))
    ref[:, 0] = x0
    for k in range(n):
        ref[:, k + 1] = E * ref[:, k] + g[:, k]
    x = linear_scan(E, g, x0)
    assert x.shape == (m, n + 1)
    assert np.allclose(x, ref, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(ref).max()))
    assert np.array_equal(x[0, 1:], g[0])  # E = 0: x = g exactly
    # filter_modes with a shared input row is the same recursion with g = s (p f_k + q f_{k+1})
    f = rng.normal(size=n + 1)
    p, q, s = rng.normal(size=m), rng.normal(size=m), rng.normal(size=m)
    gs = s[:, None] * (p[:, None] * f[None, :-1] + q[:, None] * f[None, 1:])
    assert np.allclose(filter_modes(E, p, q, f, x0, scale=s), linear_scan(E, gs, x0), rtol=1e-13, atol=1e-13)
