"""Every protocol `simulate` runs can be fitted (issue 12): local (half-cell) PA, pulse trains,
a linear baseline drift, and the residual diagnostic that flags a systematic misfit.

Same set-up and tolerances as the global recovery test (tests/test_fit_photoactivation.py,
benchmarks/fit_recovery.py): truth on a finer mesh (1.5 µm) and step (0.25 s) than the fit
(2.0 µm, 1 s), 500 µm² disc, 10 s sampling, 2 % noise; ≥ 80 % of (parameter, seed) pairs inside
2σ, everything inside 4σ.
"""

from __future__ import annotations

import numpy as np
import pytest

from optocell.activation import DoubleSigmoid, PulseTrain
from optocell.fit.data import curve_from_arrays
from optocell.fit.diagnostics import residual_diagnostics
from optocell.fit.forward import build_trace
from optocell.fit.photoactivation import fit_curve
from optocell.mesh import HalfPlane

from test_fit_helpers import real_trace, synthetic_curve

TRUTH = DoubleSigmoid(1.8, 79.0, 416.0, 33.0, 60.0)  # Table 3, Disc 1000 µm²
SB, LP = 2.23, 2.65
LEFT_HALF = HalfPlane(0.0, 0.0)  # x ≤ 0


def _truth_dict(profile, sb, pulse=None):
    one = pulse or profile
    return {"sigma_back_kPa": sb, "sigma_max_kPa": profile.sigma_max_kPa,
            **{k: v for k, v in one.params().items() if k != "t0_s"}}


def _coverage(fits, true):
    hits = total = 0
    for fit in fits:
        c = fit.contract()
        for k in c["stderr"]:
            if c[k] is None:
                continue
            err = abs(c[k] - true[k])
            assert err <= 4.0 * c["stderr"][k], (k, c[k], true[k], c["stderr"][k])
            hits += err <= 2.0 * c["stderr"][k]
            total += 1
        assert fit.statistics["chi2_red"] == pytest.approx(1.0, abs=0.45)
        assert not fit.warnings, fit.warnings
    return hits / total


@pytest.fixture(scope="module")
def half_traces():
    kw = dict(pattern="disc", area_um2=500.0, lp_um=LP, motor="y", pa_region=LEFT_HALF)
    return build_trace(mesh_size_um=1.5, **kw), build_trace(mesh_size_um=2.0, **kw)


@pytest.fixture(scope="module")
def traces():
    return real_trace(mesh_size_um=1.5), real_trace(mesh_size_um=2.0)


def test_local_half_cell_pa_recovered(half_traces, traces):
    fine, coarse = half_traces
    assert fine.local_pa and coarse.local_pa
    fits = []
    for seed in range(6):
        curve, _ = synthetic_curve(fine, "kelvin-voigt", TRUTH, SB, seed=seed, dt=0.25)
        fits.append(fit_curve(curve, coarse, "kelvin-voigt", "double-sigmoid", lp_um=LP))
    rate = _coverage(fits, _truth_dict(TRUTH, SB))
    assert rate >= 0.8, rate
    assert all(f.local_pa and f.to_dict()["local_pa"] for f in fits)
    # the same data fitted as if the whole cell were activated: σ0 far too low, much worse fit
    glob = fit_curve(synthetic_curve(fine, "kelvin-voigt", TRUTH, SB, seed=0, dt=0.25)[0], traces[1],
                     "kelvin-voigt", "double-sigmoid", lp_um=LP)
    assert glob.values["sigma0_kPa"] < 0.7 * TRUTH.sigma0_kPa
    assert glob.statistics["aic"] > fits[0].statistics["aic"]


def test_pulse_train_one_shared_profile_recovered(traces):
    fine, coarse = traces
    pulse = DoubleSigmoid(1.0, 20.0, 120.0, 8.0, 25.0)
    onsets = [0.0, 300.0, 600.0]
    train = PulseTrain(tuple(pulse.with_onset(o) for o in onsets))
    fits = []
    for seed in range(4):
        curve, _ = synthetic_curve(fine, "kelvin-voigt", train, SB, seed=seed, dt=0.25)
        fits.append(fit_curve(curve, coarse, "kelvin-voigt", "double-sigmoid", lp_um=LP, pulse_onsets_s=onsets))
    assert _coverage(fits, _truth_dict(train, SB, pulse)) >= 0.8
    f = fits[0]
    assert f.pulse_onsets_s == tuple(onsets) and isinstance(f.profile, PulseTrain) and len(f.profile.pulses) == 3
    assert f.statistics["n_params"] == 6  # one shared set of 5 profile parameters + sigma_back
    # a rectangular train also fits (duration scan inside the first inter-pulse window)
    rect = fit_curve(synthetic_curve(fine, "kelvin-voigt", train, SB, seed=0, dt=0.25)[0], coarse,
                     "kelvin-voigt", "rectangular", lp_um=LP, pulse_onsets_s=onsets)
    assert rect.values["t_act_s"] < 300.0


def test_pulse_onsets_checked(traces):
    curve, _ = synthetic_curve(traces[1], "kelvin-voigt", TRUTH, SB, seed=0, dt=1.0)
    from optocell.errors import InputError

    with pytest.raises(InputError, match="^pulse_onsets: the first onset"):
        fit_curve(curve, traces[1], "kelvin-voigt", "double-sigmoid", lp_um=LP, pulse_onsets_s=[50.0, 300.0])
    with pytest.raises(InputError, match="^pulse_onsets: the last onset"):
        fit_curve(curve, traces[1], "kelvin-voigt", "double-sigmoid", lp_um=LP, pulse_onsets_s=[0.0, 5000.0])


def _drifting(fine, seed, beta_rel):
    curve, Us = synthetic_curve(fine, "kelvin-voigt", TRUTH, SB, seed=seed, dt=0.25)
    beta = beta_rel * Us[0] / 1000.0  # pJ/s: beta_rel of the baseline energy per 1000 s
    t = curve.time_s
    Ud = Us + beta * (t - curve.pa_time_s)
    rng = np.random.default_rng(100 + seed)
    return curve_from_arrays(t, Ud * (1 + 0.02 * rng.standard_normal(t.size)), sem_pJ=0.02 * Ud), beta


def test_linear_drift_recovered_and_zero_when_absent(traces):
    """Drift -15 % of the baseline per 1000 s: slope within 2 SE; drift-free: slope within 2 SE of 0."""
    fine, coarse = traces
    for seed in range(3):
        curve, beta = _drifting(fine, seed, -0.15)
        fit = fit_curve(curve, coarse, "kelvin-voigt", "double-sigmoid", lp_um=LP, drift="linear")
        d = fit.drift
        assert abs(d.slope_pJ_per_s - beta) <= 2.0 * d.stderr_pJ_per_s, (seed, d, beta)
        assert fit.background_free and fit.statistics["n_params"] == 7
        assert not fit.diagnostics.systematic
        assert abs(fit.sigma_max_kPa - TRUTH.sigma_max_kPa) <= 4 * fit.sigma_max_stderr_kPa
        j = fit.to_dict()["baseline_drift"]
        assert j["model"] == "linear" and j["slope_pJ_per_min"] == pytest.approx(60 * d.slope_pJ_per_s)
        # without the drift term the misfit is systematic and flagged
        plain = fit_curve(curve, coarse, "kelvin-voigt", "double-sigmoid", lp_um=LP)
        assert plain.diagnostics.systematic and any("systematic misfit" in w for w in plain.warnings)
        clean, _ = _drifting(fine, seed, 0.0)
        c = fit_curve(clean, coarse, "kelvin-voigt", "double-sigmoid", lp_um=LP, drift="linear").drift
        assert abs(c.slope_pJ_per_s) <= 2.0 * c.stderr_pJ_per_s, (seed, c)


def test_residual_warning_fires_on_undershoot_not_on_clean(traces):
    fine, coarse = traces
    for seed in range(3):
        curve, Us = synthetic_curve(fine, "kelvin-voigt", TRUTH, SB, seed=seed, dt=0.25)
        t = curve.time_s
        under = Us - 0.08 * Us[0] * np.exp(-(((t - 650.0) / 90.0) ** 2))  # post-PA dip below baseline
        rng = np.random.default_rng(seed)
        cu = curve_from_arrays(t, under * (1 + 0.02 * rng.standard_normal(t.size)), sem_pJ=0.02 * under)
        bad = fit_curve(cu, coarse, "kelvin-voigt", "double-sigmoid", lp_um=LP)
        good = fit_curve(curve, coarse, "kelvin-voigt", "double-sigmoid", lp_um=LP)
        assert bad.diagnostics.systematic and any("systematic misfit" in w for w in bad.warnings)
        assert not good.diagnostics.systematic and not good.warnings
        d = bad.to_dict()["residual_diagnostics"]
        assert d["systematic"] and d["runs"] < d["expected_runs"] and "systematic" in d["message"]


def test_runs_test_numbers():
    """Alternating signs: many runs (no warning); two blocks: 2 runs, flagged; white noise: not."""
    alt = np.array([1.0, -1.0] * 20)
    d = residual_diagnostics(alt)
    assert d.runs == 40 and d.expected_runs == pytest.approx(21.0) and not d.systematic
    blocks = np.r_[np.ones(20), -np.ones(20)]
    d = residual_diagnostics(blocks)
    assert d.runs == 2 and d.systematic and d.lag1_autocorrelation > 0.9
    rng = np.random.default_rng(0)
    flagged = sum(residual_diagnostics(rng.standard_normal(100)).systematic for _ in range(200))
    assert flagged <= 10  # nominal ≈ 2 % (two tests at alpha = 0.01)


def test_pa_motor_orientation_recovered():
    """PA stress with its own orientation (--pa-motor x on a y-motor disc, issue 11)."""
    kw = dict(pattern="disc", area_um2=500.0, lp_um=LP, motor="y", pa_motor="x")
    fine, coarse = build_trace(mesh_size_um=1.5, **kw), build_trace(mesh_size_um=2.0, **kw)
    assert coarse.separate_pa and not coarse.local_pa
    fits = [fit_curve(synthetic_curve(fine, "kelvin-voigt", TRUTH, SB, seed=s, dt=0.25)[0], coarse, "kelvin-voigt",
                      "double-sigmoid", lp_um=LP) for s in range(3)]
    assert _coverage(fits, _truth_dict(TRUTH, SB)) >= 0.8
