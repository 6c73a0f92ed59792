"""The exact Ritz-mode reduced model vs full FE backward-Euler time stepping (≤ 1e-8 relative
in U_s(t)) for every law × every PA profile, the hazard pattern, local PA and a pulse train.

Coarse meshes (h = 2 µm) and a short protocol (t = -50 ... 400 s) keep this fast; the claim
under test is the equivalence of the two backends on the same discretisation.
"""

from __future__ import annotations

import numpy as np
import pytest

from optocell import activation as act
from optocell import patterns
from optocell.mesh import HalfPlane
from optocell.params import Model
from optocell.system import build_system
from optocell.timecourse import Protocol, simulate

SB = 4.0
MODEL = Model(lp=4.0)
H = 2.0
PROFILES = {
    "rectangular": act.Rectangular(1.5, 100.0),
    "exponential": act.Exponential(1.5, 100.0, 30.0, 40.0),
    "double-sigmoid": act.DoubleSigmoid(1.8, 79.0, 416.0, 33.0, 60.0),
}
LAWS = ("elastic", "kelvin-voigt", "maxwell", "viscous")
TOL = 1e-8


@pytest.fixture(scope="module")
def disc():
    return build_system(patterns.disc(1000.0), MODEL, "y", H)


@pytest.fixture(scope="module")
def hazard():
    return build_system(patterns.hazard(1000.0), MODEL, "default", H)


@pytest.fixture(scope="module")
def disc_local():
    # PA on the left half x ≤ 0 of the disc
    return build_system(patterns.disc(1000.0), MODEL, "y", H, pa_region=HalfPlane(0.0, 0.0))


def _compare(system, protocol, label, record_property, force=False):
    full = simulate(system, protocol, backend="full", with_force=force)
    red = simulate(system, protocol, backend="reduced", with_force=force)
    assert full.backend == "full" and red.backend == "reduced"
    Uf, Ur = full.strain_energy_pJ, red.strain_energy_pJ
    assert np.all(np.isfinite(Uf)) and np.all(Uf > 0)
    d = float(np.max(np.abs(Ur - Uf) / np.abs(Uf)))
    record_property(f"reduced_vs_full_{label}", d)
    assert d <= TOL, (label, d)
    if force:
        dF = float(np.max(np.abs(red.total_force_nN - full.total_force_nN) / np.abs(full.total_force_nN)))
        record_property(f"reduced_vs_full_force_{label}", dF)
        assert dF <= TOL, (label, dF)
    return full, red


@pytest.mark.parametrize("pname", PROFILES)
@pytest.mark.parametrize("law", LAWS)
def test_disc_every_law_every_profile(disc, law, pname, record_property):
    pr = Protocol(SB, PROFILES[pname], law, -50.0, 400.0, 1.0)
    full, red = _compare(disc, pr, f"disc-{law}-{pname}", record_property, force=(pname == "double-sigmoid"))
    # PA raises the energy for every law
    t = full.time_s
    assert full.strain_energy_pJ[t > 0].max() > full.strain_energy_pJ[t < 0].max()


@pytest.mark.parametrize("law", ["kelvin-voigt", "maxwell"])
def test_hazard(hazard, law, record_property):
    pr = Protocol(SB, PROFILES["double-sigmoid"], law, -50.0, 400.0, 1.0)
    _compare(hazard, pr, f"hazard-{law}", record_property, force=True)


@pytest.mark.parametrize("law", ["kelvin-voigt", "viscous"])
def test_local_pa_half_plane(disc, disc_local, law, record_property):
    assert 0.4 < disc_local.mesh.pa.mean() < 0.6
    pr = Protocol(SB, PROFILES["double-sigmoid"], law, -50.0, 400.0, 1.0)
    full, red = _compare(disc_local, pr, f"local-{law}", record_property, force=True)
    assert red.info["local_pa"] and full.info["local_pa"]
    # activating half the cell gives a smaller, but positive, energy increase than activating all
    glob = simulate(disc, pr, with_force=False)
    t = full.time_s
    dU_local = full.strain_energy_pJ[t >= 0].max() - full.strain_energy_pJ[0]
    dU_glob = glob.strain_energy_pJ[t >= 0].max() - glob.strain_energy_pJ[0]
    assert 0.0 < dU_local < dU_glob
    # the same mesh without PA (σ_act = 0) gives the same baseline as the global system
    assert full.strain_energy_pJ[0] == pytest.approx(glob.strain_energy_pJ[0], rel=1e-3)


@pytest.mark.parametrize("law", ["kelvin-voigt", "maxwell"])
def test_pulse_train_two_pulses(disc, law, record_property):
    pulse = act.DoubleSigmoid(1.2, 20.0, 60.0, 5.0, 5.0)  # σ_act < 1e-12 kPa by t' = 200 s
    train = act.PulseTrain((pulse, pulse.with_onset(200.0)))
    assert train.sigma_max_kPa == pytest.approx(pulse.sigma_max_kPa, rel=1e-9)
    pr = Protocol(SB, train, law, -50.0, 400.0, 1.0)
    full, red = _compare(disc, pr, f"pulsetrain-{law}", record_property)
    if law == "kelvin-voigt":
        # two separated identical pulses on a solid give two identical responses (the first
        # pulse's memory has decayed by ≤ (τ/(τ+dt))^140 ≈ 1.6e-6 of its excess at t = 200 s)
        U, t = full.strain_energy_pJ, full.time_s
        base = U[0]
        first = U[(t >= 0) & (t < 200)] - base
        second = U[(t >= 200) & (t < 400)] - base
        assert np.max(np.abs(first - second)) < 2e-6 * first.max()
    else:
        # the Maxwell fluid keeps creeping: the second response sits on a higher baseline
        U, t = full.strain_energy_pJ, full.time_s
        assert U[t == 199.0][0] > U[t == -1.0][0]


def test_local_pa_dt_change_reuses_model(disc_local, record_property):
    """A new step size on the same reduced model (new shift z = dt/τ) stays exact."""
    pr = Protocol(SB, PROFILES["rectangular"], "kelvin-voigt", -20.0, 300.0, 2.5)
    _compare(disc_local, pr, "local-kelvin-voigt-dt2.5", record_property)


def test_hazard_local_pa(record_property):
    s = build_system(patterns.hazard(1000.0), MODEL, "default", H, pa_region=HalfPlane(0.0, 0.0))
    pr = Protocol(SB, PROFILES["double-sigmoid"], "kelvin-voigt", -50.0, 400.0, 1.0)
    _compare(s, pr, "hazard-local-kelvin-voigt", record_property)


@pytest.mark.parametrize("eta, dt", [(10.0, 1.0), (10.0, 2.0), (1e4, 1.0)], ids=["tau=dt", "tau<dt", "tau>>dt"])
@pytest.mark.parametrize("law", ["viscous", "maxwell", "kelvin-voigt"])
def test_step_size_edge_cases(law, eta, dt, record_property):
    """τ_c = dt (the viscous shift z = dt/(τ-dt) is infinite), τ_c < dt (negative shift), τ_c ≫ dt."""
    from optocell.params import Cell

    s = build_system(patterns.disc(1000.0), Model(cell=Cell(eta_c=eta), lp=4.0), "y", H)
    pr = Protocol(SB, PROFILES["double-sigmoid"], law, -50.0, 400.0, dt)
    _compare(s, pr, f"edge-{law}-eta{eta:g}-dt{dt:g}", record_property)


def _snapshot_stresses(system, snaps):
    from optocell import observables as obs

    lam, mu = system.lame
    out = []
    for t, u, hist, tens in snaps:
        T_el = np.full(system.mesh.n_triangles, np.atleast_1d(tens)[0])
        out.append(obs.stress_per_element(system.ops, lam, mu, u, T_el, w_hist=hist))
    return out


@pytest.mark.parametrize("law", ["kelvin-voigt", "elastic"])
def test_snapshots_agree_solids(disc, law):
    pr = Protocol(SB, PROFILES["double-sigmoid"], law, -50.0, 400.0, 1.0)
    f = simulate(disc, pr, backend="full", snapshot_every=100, with_force=False)
    r = simulate(disc, pr, backend="reduced", snapshot_every=100, with_force=False)
    assert [s[0] for s in f.snapshots] == [s[0] for s in r.snapshots] == [-50.0, 50.0, 150.0, 250.0, 350.0]
    for a, b in zip(f.snapshots, r.snapshots):
        assert np.max(np.abs(a[1] - b[1])) <= 1e-8 * np.max(np.abs(a[1]))
        assert a[2] is None and b[2] is None
    for Sa, Sb in zip(_snapshot_stresses(disc, f.snapshots), _snapshot_stresses(disc, r.snapshots)):
        assert np.max(np.abs(Sa - Sb)) <= 1e-8 * np.max(np.abs(Sa))


def test_snapshots_agree_maxwell(disc):
    pr = Protocol(SB, PROFILES["double-sigmoid"], "maxwell", -50.0, 400.0, 1.0)
    f = simulate(disc, pr, backend="full", snapshot_every=100, with_force=False)
    r = simulate(disc, pr, backend="reduced", snapshot_every=100, with_force=False)
    for a, b in zip(f.snapshots, r.snapshots):
        assert np.max(np.abs(a[1] - b[1])) <= 1e-8 * np.max(np.abs(a[1]))  # u agrees (passes)
    for Sa, Sb in zip(_snapshot_stresses(disc, f.snapshots), _snapshot_stresses(disc, r.snapshots)):
        assert np.max(np.abs(Sa - Sb)) <= 1e-8 * np.max(np.abs(Sa))
