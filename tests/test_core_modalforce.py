"""F_tot from modes (optocell.modalforce): the certified series equals the exact sum over all
quadrature points to ≤ 1e-10 of max |F| for every law, profile, motor and PA option, its bound
holds, it falls back to the exact sum when it cannot certify, and it is deterministic.

Coarse meshes (h = 2.5 µm) and a short protocol keep this fast; the claim under test is the
equality of two evaluations of the same quadrature.
"""

from __future__ import annotations

import numpy as np
import pytest

from optocell import activation as act
from optocell import modalforce as mf
from optocell import observables as obs
from optocell import patterns
from optocell.blas import single_thread_blas
from optocell.mesh import HalfPlane
from optocell.params import Model
from optocell.reduced_cache import reduced_model
from optocell.system import build_system
from optocell.timecourse import Protocol, simulate

MODEL = Model(lp=4.0)
H = 2.5
RTOL = 1e-10
PULSE = act.DoubleSigmoid(1.2, 20.0, 60.0, 5.0, 5.0)
PROFILES = {
    "double-sigmoid": act.DoubleSigmoid(1.8, 79.0, 416.0, 33.0, 60.0),
    "rectangular": act.Rectangular(1.5, 100.0),
    "pulse-train": act.PulseTrain((PULSE, PULSE.with_onset(200.0))),
}
LAWS = ("elastic", "kelvin-voigt", "maxwell", "viscous")


@pytest.fixture(scope="module")
def systems():
    disc = patterns.disc(1000.0)
    return {
        "isotropic": build_system(disc, MODEL, "isotropic", H),
        "y": build_system(disc, MODEL, "y", H),
        "tensor": build_system(disc, MODEL, np.array([[0.7, 0.2], [0.2, 0.3]]), H),
        "hazard": build_system(patterns.hazard(1000.0), MODEL, "default", H),
        "half-cell": build_system(disc, MODEL, "y", H, pa_region=HalfPlane(0.0, 0.0)),
        "pa-motor": build_system(disc, MODEL, "isotropic", H, pa_motor="y"),
    }


def _trajectory(system, protocol):
    """The modal trajectory simulate() sums F_tot of, its quadrature data, and simulate's result."""
    seen = {}
    real = obs.total_force_modal_nN

    def spy(Y, bq, w, c, **kw):
        seen.update(bq=bq, w=w, c=c)
        return real(Y, bq, w, c, **kw)

    obs.total_force_modal_nN = spy
    try:
        tc = simulate(system, protocol)
    finally:
        obs.total_force_modal_nN = real
    return seen["bq"], seen["w"], seen["c"], tc


def _compare(bq, w, c, Y=1.0, **kw):
    st = {}
    with single_thread_blas():  # as simulate() runs it (the BLAS thread count changes round-off)
        fast = obs.total_force_modal_nN(Y, bq, w, c, stats=st, **kw)
        exact = obs.total_force_modal_nN(Y, bq, w, c, method="exact")
    err = float(np.max(np.abs(fast - exact)) / np.max(np.abs(exact))) if np.any(exact) else 0.0
    return err, st, fast, exact


@pytest.mark.parametrize("pname", PROFILES)
@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("sname", ["isotropic", "y", "half-cell"])
def test_fast_equals_exact_every_law_profile(systems, sname, law, pname, record_property):
    s = systems[sname]
    pr = Protocol(4.0, PROFILES[pname], law, -50.0, 400.0, 1.0)
    bq, w, c, tc = _trajectory(s, pr)
    err, st, fast, _ = _compare(bq, w, c, s.Y)
    record_property(f"force_{sname}_{law}_{pname}", f"{st['method']} {err:.2e}")
    assert err <= RTOL, (st, err)
    if st["method"] == "series":  # the certificate is honest
        assert err <= st["bound_rel"] <= 0.5 * RTOL
    # simulate() reports the same numbers and how it got them
    np.testing.assert_array_equal(tc.total_force_nN, fast)
    assert tc.info["force_evaluation"] == st["method"]


@pytest.mark.parametrize("sname", ["tensor", "hazard", "pa-motor"])
@pytest.mark.parametrize("law", ["kelvin-voigt", "maxwell"])
def test_fast_equals_exact_motors_and_pa(systems, sname, law, record_property):
    s = systems[sname]
    for sb in (4.0, 0.0):  # σ_back = 0: the state passes through zero before PA
        pr = Protocol(sb, PROFILES["double-sigmoid"], law, -50.0, 400.0, 1.0)
        bq, w, c, _ = _trajectory(s, pr)
        err, st, _, _ = _compare(bq, w, c, s.Y)
        record_property(f"force_{sname}_{law}_sb{sb:g}", f"{st['method']} {err:.2e}")
        assert err <= RTOL, (sname, law, sb, st, err)


def test_series_taken_for_the_listing_like_protocol(systems):
    """Global PA, isotropic disc, Kelvin-Voigt: the series certifies without exact points."""
    pr = Protocol(4.0, PROFILES["double-sigmoid"], "kelvin-voigt", -50.0, 400.0, 1.0)
    bq, w, c, _ = _trajectory(systems["isotropic"], pr)
    err, st, _, _ = _compare(bq, w, c)
    assert st["method"] == "series" and st["exact_steps"] == 0
    assert err <= st["bound_rel"] <= 0.5 * RTOL
    assert err < 1e-11  # in practice below the certificate


def _random_spread(rng, m, n, spread):
    """A trajectory c = λ(t) (e + spread·(decaying random directions)) in m modal coordinates."""
    base = rng.normal(size=m)
    dirs = rng.normal(size=(6, m)) * (10.0 ** -np.arange(6))[:, None]
    coef = rng.uniform(-1, 1, size=(n, 6))
    lam = 1.0 + 0.5 * np.sin(np.linspace(0, 7, n))
    return lam[:, None] * (base + spread * coef @ dirs)


def test_random_trajectories_with_small_spread(systems):
    s = systems["y"]
    rm = reduced_model(s, False)
    bq = rm.quadrature_values()
    _, w = s.ops.adhesive_quadrature
    rng = np.random.default_rng(7)
    methods = []
    for spread in (1e-4, 1e-3, 3e-3):
        c = _random_spread(rng, bq.shape[1], 400, spread)
        err, st, _, _ = _compare(bq, w, c)
        methods.append(st["method"])
        assert err <= RTOL, (spread, st, err)
        if st["method"] == "series":
            assert err <= st["bound_rel"]
    assert methods[0] == "series"


def test_adversarial_trajectories_fall_back(systems):
    """Sign changes, a pass through zero and a full rotation cannot be certified by one series:
    those steps (or everything) are summed exactly, and the result stays exact."""
    s = systems["y"]
    rm = reduced_model(s, False)
    bq = rm.quadrature_values()
    _, w = s.ops.adhesive_quadrature
    rng = np.random.default_rng(3)
    m = bq.shape[1]
    t = np.linspace(0, 2 * np.pi, 300)
    e1, e2 = rng.normal(size=m), rng.normal(size=m)
    rotating = np.cos(t)[:, None] * e1 + np.sin(t)[:, None] * e2
    through_zero = np.linspace(-1, 1, 301)[:, None] * (e1 + 1e-3 * rng.normal(size=(301, m)))
    noise = rng.normal(size=(200, m))
    for name, c in {"rotating": rotating, "through-zero": through_zero, "noise": noise}.items():
        err, st, _, _ = _compare(bq, w, c)
        assert err <= RTOL, (name, st, err)
        assert st["method"] == "exact" or st["exact_steps"] > 0, (name, st)


def test_fallback_when_the_tolerance_cannot_be_certified(systems):
    pr = Protocol(4.0, PROFILES["double-sigmoid"], "kelvin-voigt", -50.0, 400.0, 1.0)
    bq, w, c, _ = _trajectory(systems["isotropic"], pr)
    err, st, fast, exact = _compare(bq, w, c, rtol=1e-17)  # below the floating-point allowance
    assert st["method"] == "exact"
    np.testing.assert_array_equal(fast, exact)


def test_zero_and_rank_one():
    rng = np.random.default_rng(0)
    bq, w = rng.normal(size=(40, 5)), rng.uniform(0.1, 1.0, 20)
    st = {}
    assert np.all(obs.total_force_modal_nN(2.0, bq, w, np.zeros((7, 5)), stats=st) == 0) and st["method"] == "zero"
    c = np.outer(np.linspace(-1, 2, 9), rng.normal(size=5))  # F(λ a) = |λ| F(a)
    err, st, _, _ = _compare(bq, w, c, 2.0)
    assert st["method"] == "rank-1" and err < 1e-14


def test_deterministic(systems):
    pr = Protocol(4.0, PROFILES["rectangular"], "kelvin-voigt", -50.0, 400.0, 1.0)
    bq, w, c, _ = _trajectory(systems["hazard"], pr)
    a = obs.total_force_modal_nN(1.0, bq, w, c)
    mf.structure.cache_clear()
    b = obs.total_force_modal_nN(1.0, bq, w, c.copy())
    np.testing.assert_array_equal(a, b)


def test_majorant_bounds_one_point():
    """Per point: |h(P, G) - kept monomials| ≤ h̄ - kept majorant, for random small forms."""
    rng = np.random.default_rng(11)
    d = 3
    S = mf.monomial_set(np.array([0.05, 0.01, 0.002]), 1e-9)
    st = mf.structure(S)
    for _ in range(50):
        b = rng.normal(size=(d, 1)) * np.array([[0.05], [0.01], [0.002]])
        g = rng.normal(size=(d, 1)) * np.array([[0.05], [0.01], [0.002]])
        xi = rng.uniform(-1, 1, size=(d, 1))
        Bm, Gm = mf.monomials(b, st), mf.monomials(g, st, "gamma")
        mom = np.bincount(st.alpha, weights=st.coeff * (Gm @ Bm.T)[st.gpos, st.beta], minlength=len(S))
        approx = float(mom @ mf.monomials(xi, st)[:, 0])
        P, G = float(b[:, 0] @ xi[:, 0]), float(g[:, 0] @ xi[:, 0])
        exact = np.hypot(1 + P, G)
        excess, ok, _ = mf._majorant_excess(b, g, np.zeros(1, dtype=bool))
        kept = float(np.abs(Gm[1:, 0]) @ (st.tail_abs @ np.abs(Bm[:, 0])))
        assert ok[0] and abs(exact - approx) <= excess[0] - kept + 1e-15


def test_lax_cutoff_falls_back_to_the_exact_choice_of_points(systems, monkeypatch):
    """If the sample's per-point cutoff lets too much through, the points are chosen again over
    all points (largest bounds summed exactly) and the result is still certified."""
    pr = Protocol(4.0, PROFILES["rectangular"], "kelvin-voigt", -50.0, 400.0, 1.0)
    bq, w, c, _ = _trajectory(systems["isotropic"], pr)
    _, st0, _, _ = _compare(bq, w, c)
    assert st0["method"] == "series" and st0["exact_points"] > 0
    real = mf._plan

    def lax(*args):
        plan = real(*args)
        return None if plan is None else (plan[0], np.inf)

    monkeypatch.setattr(mf, "_plan", lax)
    err, st, _, _ = _compare(bq, w, c)
    assert st["method"] == "series" and st["exact_points"] > 0
    assert err <= st["bound_rel"] <= 0.5 * RTOL


def test_no_plan_cheaper_than_exact_means_exact(systems, monkeypatch):
    pr = Protocol(4.0, PROFILES["double-sigmoid"], "kelvin-voigt", -50.0, 400.0, 1.0)
    bq, w, c, _ = _trajectory(systems["isotropic"], pr)
    monkeypatch.setattr(mf, "MAX_COST", 0.0)
    err, st, fast, exact = _compare(bq, w, c)
    assert st["method"] == "exact"
    np.testing.assert_array_equal(fast, exact)
