"""The baseline drift by variable projection (issue 22): the slope β is eliminated inside the
residual; the fit must be the joint least-squares fit over every parameter (σ_back, θ, β), with
the errors of the full Jacobian, and the selection ranking must not depend on how β is found.

The reference is an independent joint fit: scipy's least_squares over all parameters (β among
them, with its exact column), polished from the projected fit's answer with the module's own
finite-difference steps. The toy trace (tests/test_fit_helpers.py) keeps it to a second.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import least_squares

from optocell.activation import DoubleSigmoid
from optocell.fit import stats
from optocell.fit.data import curve_from_arrays
from optocell.activation import profile_class
from optocell.fit.forward import Forward
from optocell.fit.parameters import ProfileParameters
from optocell.fit.photoactivation import fit_curve
from optocell.fit.solver import forward_jacobian
from optocell.fit.selection import select_models

from test_fit_helpers import toy_trace

TRUTH = DoubleSigmoid(1.5, 80.0, 400.0, 30.0, 60.0)
SB = 2.0


def _drifting_curve(seed: int, beta_rel: float):
    tg = np.arange(-200.0, 1200.0 + 1e-9, 1.0)
    U = toy_trace("kelvin-voigt", tg, SB, TRUTH.sample(tg, 1.0))
    ts = tg[::10]
    Us = U[::10]
    beta = beta_rel * Us[0] / 1000.0
    Ud = Us + beta * ts
    rng = np.random.default_rng(seed)
    return curve_from_arrays(ts, Ud * (1 + 0.02 * rng.standard_normal(ts.size)), sem_pJ=0.02 * Ud), beta


def _joint_reference(fit, curve):
    """The joint fit over x = [σ_back, θ, β] from the projected fit's x; its covariance."""
    fwd = Forward(toy_trace, fit.law, curve.time_s, fit.dt_sim_s)
    pa = fit.pa_time_s
    spec = ProfileParameters(profile_class(fit.profile_name), float(fwd.time_s[-1] - pa), fwd.dt_s, fit.baseline.sigma_back_kPa, None)
    th = spec.from_reported(fit.values)
    x0 = np.concatenate([[fit.sigma_back_kPa], th, [fit.drift.slope_pJ_per_s]])
    tau, s = fwd.time_s - pa, curve.sigma_pJ

    def resid(x):
        return (fwd.energy_data(x[0], spec.profile(x[1:-1], pa)) + x[-1] * tau - curve.strain_energy_pJ) / s

    lo = np.concatenate([[0.0], spec.lower, [-np.inf]])
    hi = np.concatenate([[10 * fit.baseline.sigma_back_kPa + 1], spec.upper, [np.inf]])
    scale = np.concatenate([[max(fit.baseline.sigma_back_kPa, 0.1)], spec.scale, [1e-3]])

    def jac(x):
        J = forward_jacobian(lambda y: resid(np.concatenate([y, x[-1:]])), x[:-1], lo[:-1], hi[:-1], scale[:-1])
        return np.column_stack([J, tau / s])

    r = least_squares(resid, x0, jac=jac, bounds=(lo, hi), x_scale=scale, xtol=1e-12, ftol=1e-12, gtol=1e-12)
    chi2 = float(r.fun @ r.fun) / (r.fun.size - x0.size)
    cov, _ = stats.covariance(r.jac, chi2)
    return r.x, np.sqrt(np.diag(cov)), x0


@pytest.mark.parametrize("seed,beta_rel", [(0, -0.15), (1, 0.1), (2, 0.0)])
def test_projected_drift_fit_is_the_joint_fit(seed, beta_rel):
    curve, beta = _drifting_curve(seed, beta_rel)
    fit = fit_curve(curve, toy_trace, "kelvin-voigt", "double-sigmoid", dt_max_s=1.0, lp_um=2.65, drift="linear")
    x_ref, se_ref, x_vp = _joint_reference(fit, curve)
    # the joint search does not move the projected answer (a minimum of the same objective);
    # relative to the value, or to its standard error where the value is ~0 (no drift)
    scale = np.maximum(np.abs(x_ref), se_ref)
    assert np.max(np.abs(x_vp - x_ref) / scale) <= 1e-6, (x_vp, x_ref)
    # the reported errors are those of the full Jacobian (σ_back, slope; profile parameters
    # compared through σ_back and β, whose parameterizations are the same in both)
    assert fit.sigma_back_stderr_kPa == pytest.approx(se_ref[0], rel=1e-3)
    assert fit.drift.stderr_pJ_per_s == pytest.approx(se_ref[-1], rel=1e-3)
    assert fit.statistics["n_params"] == 7 and fit.background_free
    # and the slope is recovered
    assert abs(fit.drift.slope_pJ_per_s - beta) <= 3.0 * fit.drift.stderr_pJ_per_s


def test_selection_with_drift_ranks_like_the_joint_fits():
    """Each combination's AIC equals that of its joint fit (the ranking then cannot differ)."""
    curve, _ = _drifting_curve(3, -0.15)
    sel = select_models(curve, toy_trace, laws=("elastic", "kelvin-voigt"), profiles=("double-sigmoid", "rectangular"),
                        lp_um=2.65, drift="linear")
    assert [(f.law, f.profile_name) for f in sel.fits][0] == ("kelvin-voigt", "double-sigmoid")
    for f in sel.fits:
        x_ref, _, _ = _joint_reference(f, curve)
        fwd = Forward(toy_trace, f.law, curve.time_s, f.dt_sim_s)
        tau = fwd.time_s - f.pa_time_s
        r_ref = (fwd.energy_data(x_ref[0], _profile(f, x_ref)) + x_ref[-1] * tau - curve.strain_energy_pJ) / curve.sigma_pJ
        rss_ref = float(r_ref @ r_ref)
        rss = float(np.sum(((curve.strain_energy_pJ - f.model_pJ) / curve.sigma_pJ) ** 2))
        assert rss == pytest.approx(rss_ref, rel=1e-9, abs=1e-9), (f.law, f.profile_name)


def _profile(fit, x):
    spec = ProfileParameters(profile_class(fit.profile_name), float(fit.time_s[-1] - fit.pa_time_s), fit.dt_sim_s, fit.baseline.sigma_back_kPa,
                  None)
    return spec.profile(x[1:-1], fit.pa_time_s)
