"""Time courses of the four constitutive laws (Section 2, Eqs. 2 and 4; Fig. 4): elastic
consistency with the static solve, Kelvin-Voigt baseline and return, backward-Euler order,
fluid drift, summary numbers and protocol validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optocell import InputError, patterns
from optocell import activation as act
from optocell.params import Model
from optocell.static import solve_static
from optocell.system import build_system
from optocell.timecourse import Protocol, energy_trace, simulate

SB = 4.0  # σ_back [kPa]
MODEL = Model(lp=4.0)
TAU = MODEL.cell.tau_c  # 10 s
DS_TABLE3 = act.DoubleSigmoid(1.8, 79.0, 416.0, 33.0, 60.0)  # Table 3, disc 1000 µm²
RECT = act.Rectangular(1.5, 100.0)


@pytest.fixture(scope="module")
def disc():
    return build_system(patterns.disc(1000.0), MODEL, "y", 2.0)


def _rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)) / np.abs(np.asarray(b))))


# --------------------------------------------------------------------------- elastic solid


@pytest.mark.parametrize("profile", [DS_TABLE3, RECT, act.Exponential(1.5, 100.0, 30.0, 40.0)], ids=lambda p: p.name)
@pytest.mark.parametrize("backend", ["full", "reduced"])
def test_elastic_equals_static_at_every_step(disc, profile, backend):
    pr = Protocol(SB, profile, "elastic", -50.0, 600.0, 2.0)
    tc = simulate(disc, pr, backend=backend)
    sa = profile(tc.time_s)
    U_static = np.array([solve_static(disc, SB + s).strain_energy_pJ for s in sa])
    F_static = np.array([solve_static(disc, SB + s).total_force_nN for s in sa])
    assert _rel(tc.strain_energy_pJ, U_static) < 1e-10
    assert _rel(tc.total_force_nN, F_static) < 1e-10
    np.testing.assert_array_equal(tc.sigma_act_kPa, sa)


# --------------------------------------------------------------------------- Kelvin-Voigt


@pytest.mark.parametrize("backend", ["full", "reduced"])
def test_kv_baseline_never_drifts(disc, backend):
    tc = simulate(disc, Protocol(SB, act.NoActivation(), "kelvin-voigt", 0.0, 1000.0, 1.0), backend=backend, with_force=False)
    U = tc.strain_energy_pJ
    U0 = solve_static(disc, SB).strain_energy_pJ
    assert np.max(np.abs(U - U[0])) / U[0] < 1e-12
    assert abs(U[0] / U0 - 1) < 1e-12
    s = tc.summary()
    assert abs(s["baseline_drift_relative"] or 0.0) < 1e-12
    assert s["baseline_treatment"].startswith("exact static equilibrium")


@pytest.mark.parametrize("profile, t_end", [(RECT, 500.0), (DS_TABLE3, 2200.0)], ids=["rectangular", "double-sigmoid"])
def test_kv_returns_to_baseline(disc, profile, t_end):
    tc = simulate(disc, Protocol(SB, profile, "kelvin-voigt", -50.0, t_end, 1.0), with_force=False)
    s = tc.summary()
    base = solve_static(disc, SB).strain_energy_pJ
    assert s["baseline_strain_energy_pJ"] == pytest.approx(base, rel=1e-12)
    assert s["relative_increase"] > 0.5  # ΔU/U ≈ (1 + σ/σ_b)² - 1 for these pulses
    assert abs(tc.strain_energy_pJ[-1] / base - 1) < 1e-6
    assert abs(s["final_over_baseline"] - 1) < 1e-6


def test_kv_lags_and_smooths_the_elastic_response(disc):
    pr = dict(sigma_back_kPa=SB, profile=RECT, t_start_s=-20.0, t_end_s=300.0, dt_s=1.0)
    el = simulate(disc, Protocol(law="elastic", **pr), with_force=False).strain_energy_pJ
    kv = simulate(disc, Protocol(law="kelvin-voigt", **pr), with_force=False).strain_energy_pJ
    t = np.arange(-20.0, 301.0)
    on = (t >= 0) & (t <= 100)
    # during the pulse KV creeps up towards the elastic plateau from below
    assert np.all(kv[on] <= el[on] * (1 + 1e-12))
    assert np.all(np.diff(kv[on]) >= -1e-15)
    assert kv[t == 0][0] < el[t == 0][0]
    assert kv[t == 100][0] == pytest.approx(el[t == 100][0], rel=1e-6)  # 100 s ≫ τ_c: plateau reached
    # after the pulse the excess energy decays at least as fast as one backward-Euler mode with
    # the longest possible time constant τ_c (modal constants are τ_c κ, κ ≤ 1): factor (τ/(τ+dt))^n
    base = el[0]
    ex = kv - base
    i_end = int(np.flatnonzero(t == 100)[0])
    for n in (10, 30, 50):
        assert ex[i_end + n] <= ex[i_end] * (TAU / (TAU + 1.0)) ** n * (1 + 1e-9), n
    assert np.all(ex[t > 100] >= -1e-12 * base)


def test_kv_backward_euler_first_order_in_dt(disc, record_property):
    """Max-norm error of U_s(t) vs a Richardson reference (dt = 0.25, 0.125) for dt = 4, 2, 1.

    A smooth profile is used: with the Table 3 double sigmoid σ_act jumps at the onset from 0 to
    σ0 S(-t_act/τ_act) (≈ 0.084 σ0), and that discontinuity, not the scheme, dominates the error
    at these step sizes (observed order only ≈ 0.4-0.5 there).
    """
    prof = act.DoubleSigmoid(1.8, 300.0, 600.0, 20.0, 40.0)  # σ_act(0+) ≈ 5e-7 σ0
    t0, t1 = -48.0, 1000.0
    runs = {dt: simulate(disc, Protocol(SB, prof, "kelvin-voigt", t0, t1, dt), with_force=False).strain_energy_pJ
            for dt in (4.0, 2.0, 1.0, 0.25, 0.125)}
    ref = 2.0 * runs[0.125][::8] - runs[0.25][::4]  # on the dt = 1 grid
    err = {dt: float(np.max(np.abs(runs[dt] - ref[:: int(dt)]))) for dt in (4.0, 2.0, 1.0)}
    p42 = math.log2(err[4.0] / err[2.0])
    p21 = math.log2(err[2.0] / err[1.0])
    record_property("kv_dt_errors_pJ", err)
    record_property("kv_dt_orders", (p42, p21))
    assert 0.8 <= p42 <= 1.2 and 0.8 <= p21 <= 1.2, (err, p42, p21)
    base = runs[1.0][0]
    assert err[1.0] < 1e-3 * base  # dt = 1 s (the default) is accurate to ~1e-4 of the baseline
    # the elastic law has no time-discretisation error at all
    el = {dt: simulate(disc, Protocol(SB, prof, "elastic", t0, t1, dt), with_force=False).strain_energy_pJ for dt in (4.0, 1.0)}
    assert _rel(el[4.0], el[1.0][::4]) < 1e-12


# --------------------------------------------------------------------------- fluids


@pytest.mark.parametrize("law", ["viscous", "maxwell"])
def test_fluids_have_no_steady_state(disc, law):
    pr = Protocol(SB, act.NoActivation(), law, -300.0, 0.0, 1.0)
    tc = simulate(disc, pr, with_force=False)
    U = tc.strain_energy_pJ
    assert np.all(np.diff(U) > 0)  # keeps creeping over the whole pre-PA window
    s = tc.summary()
    assert s["baseline_drift_relative"] > 0.5  # measured ≈ 2.4 over 300 s
    assert s["baseline_drift_relative"] == pytest.approx((U[-2] - U[0]) / U[0], rel=1e-12)  # pre = t < 0
    assert "baseline_treatment" in s
    assert "no steady state" in s["baseline_treatment"] and "30 s" in s["baseline_treatment"]
    assert tc.info["run_in_steps"] == 30  # default run-in 3 τ_c
    # the solid's drift over the same window is zero
    kv = simulate(disc, Protocol(SB, act.NoActivation(), "kelvin-voigt", -300.0, 0.0, 1.0), with_force=False).summary()
    assert abs(kv["baseline_drift_relative"]) < 1e-12
    # the fluid creeps past the elastic equilibrium energy
    assert U[-1] > solve_static(disc, SB).strain_energy_pJ


def test_viscous_run_in_from_rest(disc):
    """run_in = 0: the viscous layer starts at u = 0 and the first output is one step later."""
    pr = Protocol(SB, act.NoActivation(), "viscous", 0.0, 5.0, 1.0, run_in_s=0.0)
    full = simulate(disc, pr, backend="full", with_force=False)
    assert full.strain_energy_pJ[0] == 0.0
    assert np.all(np.diff(full.strain_energy_pJ) > 0)
    red = simulate(disc, pr, backend="reduced", with_force=False)
    np.testing.assert_allclose(red.strain_energy_pJ[1:], full.strain_energy_pJ[1:], rtol=1e-8)


# --------------------------------------------------------------------------- summary


def test_summary_elastic_rectangular_by_hand(disc):
    s0, tact, dt = 1.5, 100.0, 1.0
    # full backend: every plateau frame is bitwise identical, so the first one is the peak
    # (the reduced backend's plateau differs by ~1 ulp between frames, see below)
    tc = simulate(disc, Protocol(SB, act.Rectangular(s0, tact), "elastic", -50.0, 400.0, dt), backend="full")
    s = tc.summary()
    U1 = solve_static(disc, 1.0).strain_energy_pJ  # U_s per kPa²
    F1 = solve_static(disc, 1.0).total_force_nN
    for key in ("baseline_strain_energy_pJ", "peak_strain_energy_pJ", "peak_time_s", "relative_increase", "half_return_time_s"):
        assert key in s
    assert s["baseline_strain_energy_pJ"] == pytest.approx(U1 * SB**2, rel=1e-12)
    assert s["peak_strain_energy_pJ"] == pytest.approx(U1 * (SB + s0) ** 2, rel=1e-12)
    assert s["peak_time_s"] == 0.0  # the plateau starts at the onset (first maximum)
    assert s["relative_increase"] == pytest.approx(((SB + s0) / SB) ** 2 - 1, rel=1e-10)  # = 0.890625
    assert s["relative_increase"] == pytest.approx(0.890625, rel=1e-10)
    # Eq. 32 is on for 0 ≤ t ≤ t_act: the first frame back below half-way is t_act + dt
    assert s["half_return_time_s"] == tact + dt
    assert s["half_return_after_peak_s"] == tact + dt
    assert s["final_over_baseline"] == pytest.approx(1.0, abs=1e-14)
    assert abs(s["baseline_drift_relative"]) < 1e-14
    assert s["sigma_max_kPa"] == s0
    assert s["baseline_total_force_nN"] == pytest.approx(F1 * SB, rel=1e-12)
    assert s["peak_total_force_nN"] == pytest.approx(F1 * (SB + s0), rel=1e-12)


def test_summary_elastic_double_sigmoid_by_hand(disc):
    dt = 1.0
    tc = simulate(disc, Protocol(SB, DS_TABLE3, "elastic", -100.0, 1000.0, dt), with_force=False)
    s = tc.summary()
    t = np.arange(-100.0, 1000.0 + dt / 2, dt)
    sa = DS_TABLE3(t)
    U1 = solve_static(disc, 1.0).strain_energy_pJ
    U = U1 * (SB + sa) ** 2  # elastic: U_s(t) = U_1 (σ_b + σ_act(t))²
    i = int(np.argmax(sa))
    base, peak = U1 * SB**2, U[i]
    assert s["peak_time_s"] == t[i]
    assert abs(s["peak_time_s"] - DS_TABLE3.peak_time_s()) <= dt / 2
    assert s["peak_strain_energy_pJ"] == pytest.approx(peak, rel=1e-12)
    assert s["baseline_strain_energy_pJ"] == pytest.approx(base, rel=1e-12)
    assert s["relative_increase"] == pytest.approx((peak - base) / base, rel=1e-10)
    half = base + 0.5 * (peak - base)
    j = i + int(np.flatnonzero(U[i:] <= half)[0])
    assert s["half_return_time_s"] == t[j]
    # peak of σ_act on the grid vs its true maximum (Table 3: 1.7115 kPa)
    assert s["sigma_max_kPa"] == pytest.approx(1.7115, abs=1e-4)
    assert s["sigma_act_peak_on_grid_kPa"] <= s["sigma_max_kPa"] + 1e-12


def test_energy_trace_fast_path_matches_simulate(disc):
    t = np.arange(-50.0, 600.0 + 0.5, 1.0)
    for law in ("kelvin-voigt", "elastic", "maxwell"):
        tc = simulate(disc, Protocol(SB, DS_TABLE3, law, -50.0, 600.0, 1.0), with_force=False)
        et = energy_trace(disc, law, t, SB, DS_TABLE3(t))
        assert _rel(et, tc.strain_energy_pJ) < 1e-10, law


# --------------------------------------------------------------------------- validation


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(dt_s=0.0), "dt"),
        (dict(dt_s=-1.0), "dt"),
        (dict(dt_s=float("nan")), "dt"),
        (dict(t_start_s=0.0, t_end_s=0.0), "t_end"),
        (dict(t_start_s=10.0, t_end_s=-10.0), "t_end"),
        (dict(t_end_s=float("inf")), "t_end"),
        (dict(law="plastic"), "model|law"),
        (dict(law=""), "model|law"),
        (dict(sigma_back_kPa=float("nan")), "sigma_back"),
        (dict(sigma_back_kPa="four"), "sigma_back"),
        (dict(run_in_s=-1.0), "run_in"),
        (dict(t_start_s=0.0, t_end_s=1e7, dt_s=1.0), "dt"),
    ],
)
def test_protocol_validation(kwargs, field):
    args = dict(sigma_back_kPa=SB)
    args.update(kwargs)
    with pytest.raises(InputError) as exc:
        Protocol(**args)
    msg = str(exc.value)
    assert msg.split(":")[0] in field.split("|"), msg


def test_law_aliases_and_bad_backend(disc):
    assert Protocol(SB, law="KV").law == "kelvin-voigt"
    assert Protocol(SB, law="viscoelastic-fluid").law == "maxwell"
    with pytest.raises(InputError, match=r"^backend:"):
        simulate(disc, Protocol(SB, t_start_s=0.0, t_end_s=2.0), backend="gpu")
    with pytest.raises(InputError, match=r"^t_grid:"):
        energy_trace(disc, "kelvin-voigt", [0.0, 1.0, 3.0], SB, [0.0, 0.0, 0.0])
    with pytest.raises(InputError, match=r"^model:"):
        energy_trace(disc, "plastic", [0.0, 1.0], SB, [0.0, 0.0])


def test_summary_onset_and_no_return(disc):
    """The baseline averages the frames before the profile's own onset t0; a pulse that is
    still on at the end of the run has no half-return time."""
    U1 = solve_static(disc, 1.0).strain_energy_pJ
    prof = act.Rectangular(1.0, 500.0, t0_s=100.0)
    tc = simulate(disc, Protocol(SB, prof, "elastic", -50.0, 300.0, 1.0), backend="full", with_force=False)
    s = tc.summary()
    assert s["baseline_strain_energy_pJ"] == pytest.approx(U1 * SB**2, rel=1e-12)
    assert s["peak_time_s"] == 100.0
    # reduced backend: same numbers to round-off, but on a flat top the argmax is decided by
    # 1-ulp differences (measured: peak_time_s = 300 s instead of 100 s); only the plateau is robust
    sr = simulate(disc, Protocol(SB, prof, "elastic", -50.0, 300.0, 1.0), backend="reduced", with_force=False).summary()
    assert 100.0 <= sr["peak_time_s"] <= 300.0
    assert sr["peak_strain_energy_pJ"] == pytest.approx(s["peak_strain_energy_pJ"], rel=1e-12)
    assert s["peak_strain_energy_pJ"] == pytest.approx(U1 * (SB + 1.0) ** 2, rel=1e-12)
    assert s["half_return_time_s"] is None and s["half_return_after_peak_s"] is None
    assert s["final_over_baseline"] == pytest.approx(((SB + 1.0) / SB) ** 2, rel=1e-12)
    # onset of a pulse train = its earliest pulse
    train = act.PulseTrain((act.Rectangular(1.0, 10.0, t0_s=150.0), act.Rectangular(1.0, 10.0, t0_s=60.0)))
    s2 = simulate(disc, Protocol(SB, train, "elastic", -50.0, 300.0, 1.0), backend="full", with_force=False).summary()
    assert s2["peak_time_s"] == 60.0 and s2["half_return_time_s"] == 71.0


@pytest.mark.parametrize("t_end, dt", [(10.0, 6.0), (1000.0, 0.7), (10.0, 3.0)])
def test_protocol_grid_ends_at_t_end(t_end, dt):
    try:
        pr = Protocol(SB, t_start_s=0.0, t_end_s=t_end, dt_s=dt)
    except InputError as exc:  # rejecting a non-dividing step is an acceptable fix
        assert str(exc).startswith("dt:")
        return
    t = pr.times_s
    assert t[-1] == pytest.approx(t_end, abs=1e-9 * t_end)
    assert t.max() <= t_end + 1e-9 * t_end


def test_limits_of_the_relaxation_time():
    """τ_c → 0 turns Kelvin-Voigt into the elastic solid (Section 2); τ_c → ∞ makes the Maxwell
    fluid respond elastically on the time scale of a PA pulse."""
    from optocell.params import Cell

    pat = patterns.disc(1000.0)
    pr = dict(sigma_back_kPa=SB, profile=DS_TABLE3, t_start_s=-50.0, t_end_s=400.0, dt_s=1.0)
    el = simulate(build_system(pat, MODEL, "y", 2.0), Protocol(law="elastic", **pr), with_force=False).strain_energy_pJ
    fast = Model(cell=Cell(eta_c=1e-6), lp=4.0)  # τ_c = 1e-7 s
    kv = simulate(build_system(pat, fast, "y", 2.0), Protocol(law="kelvin-voigt", **pr), with_force=False).strain_energy_pJ
    assert _rel(kv, el) < 1e-7  # measured 1.9e-9
    slow = Model(cell=Cell(eta_c=1e9), lp=4.0)  # τ_c = 1e8 s
    mx = simulate(build_system(pat, slow, "y", 2.0), Protocol(law="maxwell", run_in_s=1.0, **pr), with_force=False).strain_energy_pJ
    assert _rel(mx, el) < 2e-5  # measured 2.4e-6 (creep ~ t/τ_c)
