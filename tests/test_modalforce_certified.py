"""F_tot from modes, certified for every motor, half-cell PA and every law (issue 22 item 2).

Each case runs ``simulate`` on a coarse disc (mesh 3 µm) and compares its F_tot with an
independent exact per-point sum: the full FE field u(t) = Φ c(t) put through
:func:`optocell.observables.total_force_nN` (the adhesive quadrature applied to u, not to the
modal fields). Checked:

* the error to that sum is ≤ RTOL (1e-10) of max |F| for every motor, law and PA option;
* when the series was used, its reported bound holds (error ≤ bound) and is not vacuous (it is
  positive and ≤ RTOL / 2, i.e. it certifies the tolerance on its own);
* when the exact sum was used, the two evaluations agree to round-off;
* which method was used, so a silent fall back for a Kelvin–Voigt motor fails a test.
"""

from __future__ import annotations

import numpy as np
import pytest

from optocell import activation as act
from optocell import modalforce as mf
from optocell import observables as obs
from optocell import patterns
from optocell.mesh import HalfPlane
from optocell.params import Model
from optocell.reduced_cache import reduced_model
from optocell.system import build_system
from optocell.timecourse import Protocol, simulate

MODEL = Model(lp=4.0)
H = 3.0
RTOL = 1e-10
ROUND_OFF = 1e-13  # two evaluations of the same quadrature in a different order
PROFILE = act.DoubleSigmoid(1.8, 79.0, 416.0, 33.0, 60.0)
LAWS = ("elastic", "kelvin-voigt", "viscous", "maxwell")
MOTORS = {  # every kind of motor field motor.motor_field accepts
    "isotropic": ("disc", "isotropic", None),
    "x": ("disc", "x", None),
    "y": ("disc", "y", None),
    "angle-30": ("disc", 30.0, None),
    "aic": ("disc", "aic:0.5", None),
    "tensor": ("disc", "tensor:0.7,0.3,0.2", None),
    "hazard": ("hazard", "hazard", None),
    "half-cell-y": ("disc", "y", HalfPlane(0.0, 0.0)),
    "half-cell-iso": ("disc", "isotropic", HalfPlane(0.0, 0.0)),
}


@pytest.fixture(scope="module")
def systems():
    pats = {"disc": patterns.disc(1000.0), "hazard": patterns.hazard(1000.0)}
    return {k: build_system(pats[p], MODEL, m, H, pa_region=pa) for k, (p, m, pa) in MOTORS.items()}


def _check(system, law, sigma_back=4.0):
    """simulate()'s F_tot against the FE-level exact sum; returns (error, info, F, exact)."""
    seen = {}
    real = obs.total_force_modal_nN

    def spy(Y, bq, w, c, **kw):
        seen["c"] = c
        return real(Y, bq, w, c, **kw)

    obs.total_force_modal_nN = spy
    try:
        tc = simulate(system, Protocol(sigma_back, PROFILE, law, -50.0, 400.0, 1.0))
    finally:
        obs.total_force_modal_nN = real
    assert tc.backend == "reduced"
    c = seen["c"]  # the modal trajectory simulate() summed, evaluated here as a full field
    rm = reduced_model(system, system.ops.pa_separate)
    U = rm.phi(rm.modal_set(c.shape[1])) @ c.T
    exact = obs.total_force_nN(system.ops, system.Y, U)
    F = tc.total_force_nN
    top = float(np.max(np.abs(exact)))
    err = float(np.max(np.abs(F - exact)) / top) if top > 0 else float(np.max(np.abs(F)))
    return err, tc.info, F, exact


def _assert_certified(err, info, label):
    method = info["force_evaluation"]
    assert err <= RTOL, (label, info, err)
    if method == "series":
        bound = info["force_bound_relative"]
        assert 0.0 < bound <= 0.5 * RTOL, (label, info)  # positive and certifying on its own
        assert err <= bound + ROUND_OFF, (label, err, bound)  # the certificate holds
    else:
        assert method in ("exact", "rank-1"), (label, info)
        assert err <= ROUND_OFF, (label, info, err)


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("motor", MOTORS)
def test_every_motor_law_and_pa_matches_the_exact_sum(systems, motor, law, record_property):
    err, info, _, _ = _check(systems[motor], law)
    record_property(f"force_{motor}_{law}", f"{info['force_evaluation']} {err:.1e} "
                                            f"{info.get('force_bound_relative', 0.0):.1e}")
    _assert_certified(err, info, (motor, law))


@pytest.mark.parametrize("law", ["elastic", "kelvin-voigt"])
@pytest.mark.parametrize("motor", MOTORS)
def test_the_series_certificate_holds_for_every_motor_and_pa(systems, motor, law, monkeypatch, record_property):
    """With the planner's cost guard off, the series is taken wherever it can be certified at all
    (here: every motor and both PA options with the elastic and Kelvin-Voigt laws; the elastic law
    with global PA is rank 1 and needs no series); its bound must hold and certify on its own.
    simulate() may still prefer the exact sum when it is estimated cheaper (short protocols)."""
    monkeypatch.setattr(mf, "MAX_COST", np.inf)
    err, info, _, _ = _check(systems[motor], law)
    record_property(f"series_{motor}_{law}", f"{info['force_evaluation']} {err:.1e} "
                                             f"{info.get('force_bound_relative', 0.0):.1e}")
    if law == "elastic" and MOTORS[motor][2] is None:
        assert info["force_evaluation"] == "rank-1"
    else:
        assert info["force_evaluation"] == "series", (motor, law, info)
    _assert_certified(err, info, (motor, law))


def test_zero_background_passes_through_zero_and_stays_exact(systems):
    """σ_back = 0: the state starts at zero (a zero step), then PA; still within the tolerance."""
    for motor in ("y", "half-cell-y"):
        for law in ("kelvin-voigt", "maxwell"):
            err, info, F, exact = _check(systems[motor], law, sigma_back=0.0)
            _assert_certified(err, info, (motor, law, 0.0))
            assert F[0] == exact[0] == 0.0  # before PA, no stress at all


def test_truncated_sum_bound_holds_and_drops_directions():
    """F in the leading directions only: the Cauchy–Schwarz bound on the dropped tail holds at
    every step, and with fast-decaying directions it lets several of them go."""
    rng = np.random.default_rng(5)
    r, nq, n = 8, 400, 60
    B = rng.normal(size=(r, 2 * nq))
    w = rng.uniform(0.1, 1.0, nq)
    a = rng.normal(size=(n, r)) * (10.0 ** (-2.0 * np.arange(r)))  # 1, 1e-2, ..., 1e-14
    exact = mf.exact_sum(a, B, w)
    vals, bound, k = mf.truncated_sum(a, B, w, 1e-9 * float(exact.max()))
    assert 1 <= k < r - 2  # the tail below the budget is dropped
    assert np.all(np.abs(vals - exact) <= bound)
    assert float(bound.max()) <= 1.01e-9 * float(exact.max())  # budget + the round-off term
    # a budget of zero keeps every direction (and is then exact up to round-off)
    vals0, bound0, k0 = mf.truncated_sum(a, B, w, 0.0)
    assert k0 == r and np.all(np.abs(vals0 - exact) <= bound0 + 1e-15 * exact)
