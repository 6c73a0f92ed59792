"""PA stress profiles (Eqs. 32-34) and the σ_max columns of Tables 3 and 4."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optocell.activation import (
    DoubleSigmoid,
    Exponential,
    NoActivation,
    PROFILE_NAMES,
    PulseTrain,
    Rectangular,
    make_profile,
    param_names,
    profile_from_dict,
)
from optocell.errors import InputError

# (σ0, t_act, t_rel, τ_act, τ_rel, printed σ_max) -- Table 3 (100 ms PA)
TABLE3 = {
    "Disc 500": (1.2, 46, 291, 13, 42, 1.2),
    "Disc 1000": (1.8, 79, 416, 33, 60, 1.7),
    "Disc 1500": (1.8, 66, 343, 19, 52, 1.7),
    "Hazard": (0.8, 59, 335, 20, 78, 0.7),
}
_DUR = [10, 20, 50, 100, 150, 200]
_T4 = {
    "Disc": dict(s0=[0.6, 1.1, 1.5, 1.7, 1.9, 1.9], sm=[0.6, 1.1, 1.4, 1.6, 1.9, 1.8], ta=[72, 71, 89, 105, 96, 105],
                 tr=[255, 324, 382, 453, 462, 465], wa=[10, 21, 30, 33, 49, 48], wr=[34, 35, 48, 53, 39, 67]),
    "Hazard": dict(s0=[0.9, 1.0, 0.9, 0.9, 0.9, 0.9], sm=[0.3, 0.5, 0.7, 0.8, 0.9, 0.8], ta=[34, 49, 50, 63, 62, 77],
                   tr=[130, 186, 267, 278, 350, 275], wa=[16, 27, 16, 15, 12, 14], wr=[141, 102, 74, 54, 45, 57]),
}
TABLE4 = {
    f"{k} {d} ms": (v["s0"][i], v["ta"][i], v["tr"][i], v["wa"][i], v["wr"][i], v["sm"][i])
    for k, v in _T4.items() for i, d in enumerate(_DUR)
}
# σ_max of Eq. 34 from the printed (rounded) parameters; columns that do NOT round to the
# printed σ_max are listed in KNOWN_MISMATCH (the formula is not bent to match them):
EXPECTED_PEAK = {
    "Disc 500": 1.1763, "Disc 1000": 1.7115, "Disc 1500": 1.7368, "Hazard": 0.7267,
    "Disc 10 ms": 0.5843, "Disc 20 ms": 1.0771, "Disc 50 ms": 1.4341, "Disc 100 ms": 1.6436,
    "Disc 150 ms": 1.8424, "Disc 200 ms": 1.7463,
    "Hazard 10 ms": 0.5009, "Hazard 20 ms": 0.6143, "Hazard 50 ms": 0.7852, "Hazard 100 ms": 0.8366,
    "Hazard 150 ms": 0.8905, "Hazard 200 ms": 0.8162,
}
KNOWN_MISMATCH = {"Disc 150 ms", "Disc 200 ms", "Hazard 10 ms", "Hazard 20 ms", "Hazard 50 ms"}
ALL = {**TABLE3, **TABLE4}


def _brute_peak(p, t_end=3000.0):
    t = np.linspace(0.0, t_end, 600001)
    return float(np.max(p(t)))


@pytest.mark.parametrize("col", list(ALL))
def test_sigma_max_tables(col):
    s0, ta, tr, wa, wr, printed = ALL[col]
    p = DoubleSigmoid(s0, ta, tr, wa, wr)
    assert p.sigma_max_kPa == pytest.approx(EXPECTED_PEAK[col], abs=6e-5)
    assert p.sigma_max_kPa == pytest.approx(_brute_peak(p), rel=1e-7)
    assert p.sigma_max_kPa <= s0
    rounds = round(p.sigma_max_kPa + 1e-12, 1) == printed
    assert rounds == (col not in KNOWN_MISMATCH)


def test_disc1000_example():
    p = DoubleSigmoid(sigma0_kPa=1.8, t_act_s=79, t_rel_s=416, tau_act_s=33, tau_rel_s=60)
    assert round(p.sigma_max_kPa, 1) == 1.7
    # the peak is a stationary point of Eq. 34
    tp = p.peak_time_s()
    h = 1e-3
    assert p(tp) >= p(tp - h) and p(tp) >= p(tp + h)


def test_double_sigmoid_equation_and_onset():
    p = DoubleSigmoid(1.5, 50, 300, 10, 40, t0_s=100.0)
    t = np.array([50.0, 99.999, 100.0, 150.0, 400.0, 2000.0])
    tp = t - 100.0
    eq34 = 1.5 / (1 + np.exp(-(tp - 50) / 10)) * (1 - 1 / (1 + np.exp(-(tp - 300) / 40)))
    expected = np.where(tp < 0, 0.0, eq34)
    np.testing.assert_allclose(p(t), expected, rtol=1e-12, atol=1e-15)
    assert p(t[3]) == pytest.approx(0.75, rel=3e-3)  # centre of the rising sigmoid: half height
    # shifting the onset shifts the peak time, not the peak
    q = p.with_onset(0.0)
    assert q.sigma_max_kPa == pytest.approx(p.sigma_max_kPa, rel=1e-12)
    assert p.peak_time_s() - q.peak_time_s() == pytest.approx(100.0)


def test_double_sigmoid_overlap_peak_below_sigma0_and_clamped_at_onset():
    # strongly overlapping sigmoids: peak well below σ0
    p = DoubleSigmoid(2.0, 10, 20, 30, 30)
    assert p.sigma_max_kPa < 1.0
    assert p.sigma_max_kPa == pytest.approx(_brute_peak(p), rel=1e-7)
    # unconstrained maximum of Eq. 34 would lie before t0: the peak is at the onset
    q = DoubleSigmoid(1.0, 0.0, 5.0, 50.0, 2.0)
    assert q.peak_time_s() == pytest.approx(0.0, abs=1e-9)
    assert q.sigma_max_kPa == pytest.approx(float(q(0.0)), rel=1e-12)


def test_rectangular():
    p = Rectangular(1.2, 30.0, t0_s=10.0)
    t = np.array([0.0, 9.99, 10.0, 25.0, 40.0, 40.01])
    np.testing.assert_array_equal(p(t), [0, 0, 1.2, 1.2, 1.2, 0])
    assert p.sigma_max_kPa == 1.2
    assert p.name == "rectangular"
    assert p.params() == {"sigma0_kPa": 1.2, "t_act_s": 30.0, "t0_s": 10.0}


def test_exponential_matches_listing():
    # supplement listing lines 156-162 with σ0 = 5, τ_act = 30, duration 300, τ_rel = 40
    p = Exponential(5.0, 300.0, 30.0, 40.0, t0_s=300.0)
    for t in [0.0, 299.0, 300.0, 315.0, 600.0, 615.0, 900.0]:
        newT = t - 300.0
        if newT < 0:
            ref = 0.0
        elif newT <= 300:
            ref = 5.0 * (1 - math.exp(-newT / 30))
        else:
            ref = 5.0 * (1 - math.exp(-300 / 30)) * math.exp(-(newT - 300) / 40)
        assert p(t) == pytest.approx(ref, rel=1e-12, abs=1e-15)
    assert p.sigma_max_kPa == pytest.approx(5.0 * (1 - math.exp(-10)))
    assert p.sigma_max_kPa == pytest.approx(_brute_peak(p), rel=1e-9)
    # continuous at the end of activation
    assert p(600.0) == pytest.approx(p(600.0 + 1e-9), rel=1e-8)


def test_pulse_train_adds_and_peak():
    a = DoubleSigmoid(1.0, 40, 200, 10, 30, t0_s=0.0)
    b = DoubleSigmoid(1.0, 40, 200, 10, 30, t0_s=120.0)
    train = PulseTrain((a, b))
    t = np.linspace(-10, 1500, 3001)
    np.testing.assert_allclose(train(t), a(t) + b(t))
    assert train.sigma_max_kPa > a.sigma_max_kPa
    assert train.sigma_max_kPa == pytest.approx(float(np.max(train(np.linspace(0, 1500, 1500001)))), rel=1e-7)
    # well separated pulses: peak of one pulse
    far = PulseTrain([a, a.with_onset(2000.0)])
    assert far.sigma_max_kPa == pytest.approx(a.sigma_max_kPa, rel=1e-7)
    # mixed shapes with a jump: rectangular on top of an exponential
    mix = PulseTrain((Exponential(1.0, 100, 20, 30), Rectangular(0.5, 10, t0_s=95.0)))
    assert mix.sigma_max_kPa == pytest.approx(1.0 * (1 - math.exp(-5)) + 0.5, rel=1e-9)
    assert train.name == "pulse-train"
    d = train.to_dict()
    assert d["name"] == "pulse-train" and len(d["pulses"]) == 2
    assert profile_from_dict(d) == train


def test_no_activation():
    p = NoActivation()
    np.testing.assert_array_equal(p(np.arange(5.0)), 0.0)
    assert p.sigma_max_kPa == 0.0 and p.name == "none" and p.params() == {}


def test_scalar_and_shape():
    p = DoubleSigmoid(1.8, 79, 416, 33, 60)
    assert isinstance(p(100.0), float)
    assert p(np.zeros((3, 4))).shape == (3, 4)


def test_factory_and_params_roundtrip():
    assert PROFILE_NAMES == ("rectangular", "exponential", "double-sigmoid")
    for p in [Rectangular(1.0, 30.0), Exponential(1.0, 100.0, 20.0, 40.0), DoubleSigmoid(1.8, 79, 416, 33, 60, t0_s=5.0)]:
        q = make_profile(p.name, **p.params())
        assert q == p
        assert profile_from_dict(p.to_dict()) == p
        assert all(k.endswith(("_kPa", "_s")) for k in p.params())
    assert param_names("double-sigmoid") == ("sigma0_kPa", "t_act_s", "t_rel_s", "tau_act_s", "tau_rel_s")
    assert make_profile("none") == NoActivation()


@pytest.mark.parametrize(
    "ctor, field",
    [
        (lambda: Rectangular(-1.0, 10.0), "sigma0_kPa"),
        (lambda: Rectangular(1.0, 0.0), "t_act_s"),
        (lambda: Rectangular(1.0, float("nan")), "t_act_s"),
        (lambda: Rectangular(1.0, 10.0, t0_s=float("inf")), "t0_s"),
        (lambda: Exponential(1.0, 10.0, 0.0, 5.0), "tau_act_s"),
        (lambda: Exponential(1.0, 10.0, 5.0, -5.0), "tau_rel_s"),
        (lambda: DoubleSigmoid(1.0, 100.0, 50.0, 10.0, 10.0), "t_rel_s"),
        (lambda: DoubleSigmoid(1.0, 100.0, 100.0, 10.0, 10.0), "t_rel_s"),
        (lambda: DoubleSigmoid(1.0, 10.0, 50.0, 0.0, 10.0), "tau_act_s"),
        (lambda: DoubleSigmoid(1.0, 10.0, 50.0, 10.0, float("nan")), "tau_rel_s"),
        (lambda: DoubleSigmoid("abc", 10.0, 50.0, 10.0, 10.0), "sigma0_kPa"),
        (lambda: make_profile("gaussian", sigma0_kPa=1.0), "profile"),
        (lambda: make_profile("rectangular", sigma0_kPa=1.0, t_act_s=5.0, tau_act_s=3.0), "tau_act_s"),
        (lambda: make_profile("rectangular", sigma0_kPa=1.0), "t_act_s"),
        (lambda: PulseTrain((1.0, 2.0)), "pulses[0]"),
    ],
)
def test_validation(ctor, field):
    with pytest.raises(InputError) as exc:
        ctor()
    msg = str(exc.value)
    assert msg.startswith(field + ":") and "\n" not in msg
