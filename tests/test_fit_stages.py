"""The PA fit's stages and the profile classes' fit parametrisation (fit/parameters, fit/starts)."""

from __future__ import annotations

import numpy as np
import pytest

from optocell.activation import PROFILE_CLASSES, DoubleSigmoid, Exponential, Rectangular, profile_class
from optocell.errors import InputError
from optocell.fit import starts
from optocell.fit.forward import Forward
from optocell.fit.parameters import ProfileParameters, check_profile
from optocell.fit.photoactivation import fit_photoactivation

from test_fit_helpers import synthetic_curve, toy_trace


@pytest.mark.parametrize("cls", list(PROFILE_CLASSES.values()))
def test_internal_and_reported_parameters_map_both_ways(cls):
    spec = ProfileParameters(cls, 1000.0, 1.0, 2.0)
    rng = np.random.default_rng(0)
    th = spec.lower + (spec.upper - spec.lower) * rng.uniform(0.1, 0.9, spec.lower.size)
    rep = spec.reported_values(th)
    assert np.allclose(cls.fit_to_internal(rep), th, rtol=1e-14)
    # the transform is the Jacobian of the (linear) map
    h = 1e-3
    J = np.column_stack([(spec.reported_values(th + h * e) - rep) / h for e in np.eye(th.size)])
    assert np.allclose(J, spec.transform(), atol=1e-9)
    # the profile of θ is the class with the reported values
    p = spec.profile(th, 5.0)
    assert type(p) is cls and p.t0_s == 5.0 and np.allclose([getattr(p, n) for n in spec.reported], rep)


@pytest.mark.parametrize("cls", list(PROFILE_CLASSES.values()))
def test_vectorised_sampling_equals_row_by_row(cls):
    spec = ProfileParameters(cls, 600.0, 1.0, 2.0)
    rng = np.random.default_rng(1)
    TH = spec.lower + (spec.upper - spec.lower) * rng.uniform(0.05, 0.95, (7, spec.lower.size))
    t = np.linspace(-50.0, 700.0, 301)
    rows = np.array([spec.profile(th, 3.0).sample(t, 0.7) for th in TH])
    assert np.allclose(spec.sample_batch(TH, 3.0, t, 0.7), rows, rtol=1e-13, atol=1e-15)


def test_rectangular_sampling_keeps_the_area_and_the_others_are_point_values():
    t = np.arange(0.0, 100.0, 1.0)
    r = Rectangular(1.3, 37.5, t0_s=10.2)
    assert r.sample(t, 1.0).sum() == pytest.approx(1.3 * 37.5, rel=1e-12)
    e = Exponential(1.0, 30.0, 5.0, 20.0, t0_s=3.0)
    assert np.array_equal(e.sample(t, 1.0), e(t))


def test_batch_jacobian_matches_the_derivative():
    def rows(TH):
        return np.column_stack([TH[:, 0] ** 2, np.sin(TH[:, 1]), TH[:, 0] * TH[:, 1]])

    th = np.array([1.5, 0.3])
    J = starts._batch_jacobian(rows, th, np.array([0.0, 0.0]), np.array([10.0, 0.3 + 1e-12]))  # θ1 on its bound
    exact = np.array([[3.0, 0.0], [0.0, np.cos(0.3)], [0.3, 1.5]])
    assert np.allclose(J, exact, atol=1e-6)


def test_rounding_of_the_proxy_inputs_is_to_12_significant_digits():
    assert starts._round(3.887845936983835) == starts._round(3.887845936983834)
    a = np.array([0.0, -1.234567890123456e-7, 5e300, np.inf])
    r = starts._round(a)
    assert r[0] == 0 and r[3] == np.inf and np.allclose(r[1:3], a[1:3], rtol=1e-11)


def test_a_fit_gives_the_same_starts_and_result_alone_and_after_others():
    curve, _ = synthetic_curve(toy_trace, "kelvin-voigt", DoubleSigmoid(1.0, 60.0, 300.0, 20.0, 40.0), 2.23,
                               seed=0, dt=0.25, every=5.0)
    fwd = Forward(toy_trace, "kelvin-voigt", curve.time_s)
    starts._CACHE.clear()
    alone = fit_photoactivation(curve, fwd, "double-sigmoid", quiet=True)
    assert len(starts._CACHE) == 1
    fit_photoactivation(curve, Forward(toy_trace, "elastic", curve.time_s), "exponential", quiet=True)
    again = fit_photoactivation(curve, fwd, DoubleSigmoid, quiet=True)  # a class works as well as its name
    assert again.values == alone.values and again.start == alone.start
    assert alone.values["sigma0_kPa"] == pytest.approx(1.0, rel=0.1)


def test_the_profile_lookup_is_one_function_for_every_spelling():
    assert profile_class("Sigmoid") is DoubleSigmoid and profile_class("rect") is Rectangular
    assert check_profile(Exponential) is Exponential
    with pytest.raises(InputError, match=r"^profile: unknown PA profile 'none'; choose one of rectangular, "
                                         r"exponential, double-sigmoid$"):
        check_profile("none")
    with pytest.raises(InputError, match=r"^profile: unknown PA profile 'pulse-train'; choose one of .*, none$"):
        profile_class("pulse-train")


def _drift_problem(trace):
    from test_fit_drift_projection import _drifting_curve

    from optocell.fit.baseline import fit_baseline
    from optocell.fit.parameters import layout

    curve, _ = _drifting_curve(0, -0.15)
    fwd = Forward(trace, "kelvin-voigt", curve.time_s)
    base = fit_baseline(curve, fwd, lp_um=2.65, drift="linear")
    spec = ProfileParameters(DoubleSigmoid, float(fwd.time_s[-1]), fwd.dt_s, base.sigma_back_kPa)
    prob = layout(curve, fwd, spec, base, True, True)
    y = np.concatenate([[base.sigma_back_kPa * 1.01], spec.from_reported(
        {"sigma0_kPa": 1.4, "t_act_s": 90.0, "t_rel_s": 380.0, "tau_act_s": 25.0, "tau_rel_s": 70.0})])

    def model_resid(y):
        return (fwd.energy_data(y[0], spec.profile(y[1:], curve.pa_time_s)) - prob.U) / prob.s

    n = y.size
    return prob, y, model_resid, prob.lower[:n], prob.upper[:n], prob.xscale[:n]


def test_sigma_back_and_sigma0_columns_come_exactly_from_the_quadratic_form():
    from optocell.fit.solver import forward_jacobian, model_jacobian

    prob, y, mr, lo, hi, xs = _drift_problem(toy_trace)
    assert prob.forward.stress_quadratic()
    J = model_jacobian(mr, y, lo, hi, xs, prob)
    Jc = np.column_stack([(mr(y + 1e-4 * xs[i] * e) - mr(y - 1e-4 * xs[i] * e)) / (2e-4 * xs[i])
                          for i, e in enumerate(np.eye(y.size))])  # central differences: exact for quadratics
    rel = np.max(np.abs(J - Jc), axis=0) / np.max(np.abs(Jc), axis=0)
    assert np.all(rel[:2] < 1e-8) and np.all(rel[2:] < 1e-4)
    assert np.array_equal(J[:, 2:], forward_jacobian(lambda z: mr(np.concatenate([y[:1], z])), y[1:], lo[1:], hi[1:],
                                                     xs[1:])[:, 1:])


def test_a_trace_that_is_not_quadratic_in_the_stresses_keeps_finite_differences():
    def cubic(law, t, sb, sa):
        return toy_trace(law, t, sb, sa) * (1.0 + 0.01 * (sb + np.asarray(sa)))

    prob, y, mr, lo, hi, xs = _drift_problem(cubic)
    assert not prob.forward.stress_quadratic()
