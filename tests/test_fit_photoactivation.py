"""Photoactivation fit: recovery of known parameters, uncertainties, identifiability, set-up."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from optocell.activation import DoubleSigmoid, Exponential, Rectangular
from optocell.errors import InputError
from optocell import presets
from optocell.fit import stats
from optocell.fit.baseline import fit_baseline
from optocell.fit.data import curve_from_arrays
from optocell.fit.photoactivation import Forward, check_law, fit_curve, fit_photoactivation, sample_profile

from test_fit_helpers import real_trace, synthetic_curve, toy_trace

KEYS = ("sigma_back_kPa", "sigma0_kPa", "sigma_max_kPa", "t_act_s", "t_rel_s", "tau_act_s", "tau_rel_s")
TRUTH = DoubleSigmoid(1.8, 79.0, 416.0, 33.0, 60.0)  # Table 3, Disc 1000 µm²
SB, LP = 2.23, 2.65


def _inside(fit, truth, sb, k=2.0):
    c = fit.contract()
    true = {"sigma_back_kPa": sb, "sigma_max_kPa": truth.sigma_max_kPa, **truth.params()}
    return {key: abs(c[key] - true[key]) <= k * c["stderr"][key] for key in c["stderr"] if c[key] is not None}


@pytest.fixture(scope="module")
def traces():
    """Truth on a finer mesh (1.5 µm) than the fit (2.0 µm): 500 µm² disc, Table 2 l_p."""
    return real_trace(mesh_size_um=1.5, area_um2=500.0, lp_um=LP), real_trace(mesh_size_um=2.0, area_um2=500.0, lp_um=LP)


def test_recovery_real_model_two_sigma(traces):
    """Finer mesh and dt (0.25 s) for the truth than for the fit (1 s), 10 s sampling, 2 % noise.

    Measured over 20 seeds (benchmarks/fit_recovery.py): 85-100 % per parameter inside 2σ.
    Here 6 seeds; ≥ 80 % of all (parameter, seed) pairs must be inside 2σ, and everything inside 4σ.
    """
    fine, coarse = traces
    hits, total = 0, 0
    for seed in range(6):
        curve, _ = synthetic_curve(fine, "kelvin-voigt", TRUTH, SB, seed=seed, dt=0.25)
        fit = fit_curve(curve, coarse, "kelvin-voigt", "double-sigmoid", lp_um=LP)
        ins = _inside(fit, TRUTH, SB)
        hits += sum(ins.values())
        total += len(ins)
        assert all(_inside(fit, TRUTH, SB, k=4.0).values()), fit.contract()
        assert fit.statistics["chi2_red"] == pytest.approx(1.0, abs=0.45)
        assert not fit.warnings
    assert hits / total >= 0.8, f"{hits}/{total} inside 2σ"


def test_recovery_toy_many_seeds():
    """One-mode stand-in model: coverage of the 2σ intervals over 20 seeds (fast)."""
    hits, total = 0, 0
    for seed in range(20):
        curve, _ = synthetic_curve(toy_trace, "kelvin-voigt", TRUTH, SB, seed=seed, dt=1.0)
        fit = fit_curve(curve, toy_trace, "kelvin-voigt", "double-sigmoid", lp_um=LP)
        ins = _inside(fit, TRUTH, SB)
        hits += sum(ins.values())
        total += len(ins)
    assert hits / total >= 0.85, f"{hits}/{total}"


@pytest.mark.parametrize("truth", [Rectangular(1.0, 150.0), Exponential(1.5, 200.0, 40.0, 60.0)])
def test_other_profiles_recover_themselves(truth):
    curve, _ = synthetic_curve(toy_trace, "kelvin-voigt", truth, SB, seed=3, dt=1.0, noise=0.01)
    fit = fit_curve(curve, toy_trace, "kelvin-voigt", truth.name, lp_um=LP)
    for k, v in truth.params().items():
        if k == "t0_s":
            continue
        assert fit.values[k] == pytest.approx(v, rel=0.03), (k, fit.values)
    assert fit.sigma_max_kPa == pytest.approx(truth.sigma_max_kPa, rel=0.03)
    assert set(fit.contract()) == set(KEYS) | {"stderr"}
    if truth.name == "rectangular":
        assert fit.contract()["tau_act_s"] is None and fit.contract()["stderr"]["t_rel_s"] is None


def test_robust_to_a_bad_start(traces):
    """A start far away (the hazard 10 ms preset for disc data) still reaches the optimum."""
    fine, coarse = traces
    curve, _ = synthetic_curve(fine, "kelvin-voigt", TRUTH, SB, seed=1, dt=0.25)
    good = fit_curve(curve, coarse, "kelvin-voigt", "double-sigmoid", lp_um=LP)
    bad = presets.get("hazard-pulse-10ms")
    start = {k: bad[k] for k in ("sigma0_kPa", "t_act_s", "t_rel_s", "tau_act_s", "tau_rel_s")}
    other = fit_curve(curve, coarse, "kelvin-voigt", "double-sigmoid", lp_um=LP, start=start)
    assert "given" in other.start["candidates"]
    assert other.statistics["rss"] == pytest.approx(good.statistics["rss"], rel=1e-6)
    # the data-driven starts alone (no stage 1) would not matter if the optimum is reached from the bad start too
    fwd = Forward(coarse, "kelvin-voigt", curve.time_s)
    only_bad = fit_photoactivation(curve, fwd, "double-sigmoid", start=start, n_polish=0)
    assert only_bad.statistics["rss"] <= good.statistics["rss"] * (1 + 1e-6)


def test_free_background(traces):
    fine, coarse = traces
    curve, _ = synthetic_curve(fine, "kelvin-voigt", TRUTH, SB, seed=2, dt=0.25)
    fit = fit_curve(curve, coarse, "kelvin-voigt", "double-sigmoid", lp_um=LP, free_background=True)
    assert fit.background_free and fit.correlation_names[0] == "sigma_back_kPa"
    assert abs(fit.sigma_back_kPa - SB) < 4 * fit.sigma_back_stderr_kPa
    assert fit.statistics["n_params"] == 6


def test_not_identifiable_is_reported(caplog):
    """No response to PA: the fit can only chase noise; σ0 and the times are flagged."""
    t = np.arange(-100.0, 600.0, 10.0)
    rng = np.random.default_rng(0)
    U = 0.1 * SB**2 * (1 + 0.02 * rng.standard_normal(t.size))
    curve = curve_from_arrays(t, U, sem_pJ=0.02 * 0.1 * SB**2 * np.ones_like(t))
    with caplog.at_level(logging.WARNING):
        fit = fit_curve(curve, toy_trace, "kelvin-voigt", "double-sigmoid", lp_um=LP)
    flagged = [w for w in fit.warnings if ("not identifiable" in w) or ("poorly identified" in w)]
    assert any(w.startswith("sigma0_kPa") for w in flagged), fit.warnings
    assert any(w.startswith(("t_", "tau_")) for w in flagged), fit.warnings
    assert caplog.records, "warnings must be logged"


def test_correlated_parameters_are_reported():
    """τ_act and t_act trade off when the rise is a step sampled every 60 s."""
    truth = DoubleSigmoid(1.0, 40.0, 300.0, 2.0, 40.0)
    curve, _ = synthetic_curve(toy_trace, "elastic", truth, SB, seed=0, every=60.0, t_first=-300.0, dt=1.0)
    fit = fit_curve(curve, toy_trace, "elastic", "double-sigmoid", lp_um=LP)
    assert any(("tau_act_s" in w) for w in fit.warnings), fit.warnings


def test_statistics_definitions():
    curve, _ = synthetic_curve(toy_trace, "kelvin-voigt", TRUTH, SB, seed=5, dt=1.0)
    fit = fit_curve(curve, toy_trace, "kelvin-voigt", "double-sigmoid", lp_um=LP)
    st = fit.statistics
    r = (fit.model_pJ - curve.strain_energy_pJ) / curve.sigma_pJ
    n, k = curve.time_s.size, 6
    assert st["rss"] == pytest.approx(np.sum(r**2), rel=1e-9)
    assert st["chi2_red"] == pytest.approx(st["rss"] / (n - k))
    assert st["aic"] == pytest.approx(n * np.log(st["rss"] / n) + 2 * k)
    assert st["bic"] == pytest.approx(n * np.log(st["rss"] / n) + k * np.log(n))
    C = fit.correlation
    assert C.shape == (5, 5) and np.allclose(np.diag(C), 1.0) and np.allclose(C, C.T)
    d = fit.to_dict()
    assert d["parameters"]["t_rel_s"]["lower"] < d["parameters"]["t_rel_s"]["value"] < d["parameters"]["t_rel_s"]["upper"]
    assert d["sigma_max_kPa"] == pytest.approx(fit.profile.sigma_max_kPa)


def test_t_rel_error_from_transform():
    """stderr(t_rel) includes the covariance of t_act and Δ (t_rel = t_act + Δ)."""
    curve, _ = synthetic_curve(toy_trace, "kelvin-voigt", TRUTH, SB, seed=6, dt=1.0)
    fit = fit_curve(curve, toy_trace, "kelvin-voigt", "double-sigmoid", lp_um=LP, absolute_sigma=True)
    # brute force: jacobian with respect to the reported parameters directly
    fwd = Forward(toy_trace, "kelvin-voigt", curve.time_s)
    p0 = np.array([fit.values[k] for k in fit.names])

    def res(p):
        prof = DoubleSigmoid(*p)
        return (fwd.energy_data(fit.sigma_back_kPa, prof) - curve.strain_energy_pJ) / curve.sigma_pJ

    J = np.empty((curve.time_s.size, 5))
    for i in range(5):
        h = 1e-5 * max(abs(p0[i]), 1.0)
        e = np.zeros(5)
        e[i] = h
        J[:, i] = (res(p0 + e) - res(p0 - e)) / (2 * h)
    cov = np.linalg.inv(J.T @ J)
    se = np.sqrt(np.diag(cov))
    for i, k in enumerate(fit.names):
        assert fit.stderr[k] == pytest.approx(se[i], rel=0.02), k


def test_sample_profile_rectangular_is_area_preserving():
    tg = np.linspace(-50, 500, 551)
    p = Rectangular(1.3, 37.4, t0_s=10.2)
    s = sample_profile(p, tg, 1.0)
    assert s.sum() * 1.0 == pytest.approx(1.3 * 37.4, rel=1e-12)
    assert s.max() == pytest.approx(1.3)
    # continuous in the duration
    s2 = sample_profile(Rectangular(1.3, 37.5, t0_s=10.2), tg, 1.0)
    assert np.abs(s2 - s).max() == pytest.approx(1.3 * 0.1, rel=1e-9)


def test_forward_grid():
    t = np.arange(-95.0, 905.0, 10.0)
    fwd = Forward(toy_trace, "elastic", t, dt_max_s=0.7)
    assert fwd.t_grid[0] == t[0] and fwd.t_grid[-1] == t[-1]
    assert fwd.dt_s <= 0.7 and np.allclose(np.diff(fwd.t_grid), fwd.dt_s)
    # interpolation reproduces a linear function exactly
    np.testing.assert_allclose(fwd.at_data(2 * fwd.t_grid + 1), 2 * t + 1)
    with pytest.raises(InputError, match="^dt:"):
        Forward(toy_trace, "elastic", t, dt_max_s=0.0)


def test_laws():
    assert check_law("kv") == "kelvin-voigt"
    with pytest.raises(InputError) as exc:
        check_law("viscous")
    assert str(exc.value).startswith("model:") and "steady state" in str(exc.value)
    with pytest.raises(InputError, match="^model: unknown"):
        check_law("plastic")
    curve, _ = synthetic_curve(toy_trace, "kelvin-voigt", TRUTH, SB, seed=0, dt=1.0)
    with pytest.raises(InputError, match="^profile:"):
        fit_curve(curve, toy_trace, "kelvin-voigt", "gaussian", lp_um=LP)


def test_system_built_once_and_not_in_the_loop(monkeypatch):
    """The optimizer only calls the trace; the system is built exactly once per fit."""
    import optocell.system as S
    from optocell.fit.photoactivation import build_trace

    calls = {"build": 0}
    orig = S.build_system

    def counting(*a, **k):
        calls["build"] += 1
        return orig(*a, **k)

    monkeypatch.setattr(S, "build_system", counting)
    trace = build_trace("disc", 500.0, LP, "y", mesh_size_um=2.0)
    curve, _ = synthetic_curve(trace, "kelvin-voigt", TRUTH, SB, seed=0, dt=1.0)
    fit = fit_curve(curve, trace, "kelvin-voigt", "double-sigmoid", lp_um=LP)
    assert calls["build"] == 1
    assert fit.n_model_evaluations > 10


def test_covariance_rank_deficient():
    J = np.array([[1.0, 2.0, 0.0], [2.0, 4.0, 0.0], [0.0, 0.0, 1.0], [1.0, 2.0, 1.0]])
    cov, rank = stats.covariance(J)
    assert rank == 2
    assert np.isinf(cov[0, 0]) and np.isinf(cov[1, 1]) and np.isfinite(cov[2, 2])
