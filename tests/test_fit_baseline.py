"""Baseline fit: σ_back in closed form, l_p from a displacement decay profile (Fig. S1a-b)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optocell import analytic
from optocell.errors import InputError
from optocell.fit.baseline import fit_baseline, fit_lp_from_decay, fit_sigma_back, read_decay_profile
from optocell.fit.data import curve_from_arrays
from optocell.fit.forward import Forward

from test_fit_helpers import TOY_C, real_trace, toy_trace


def test_sigma_back_closed_form_exact():
    unit = np.full(12, 0.0161)
    U = 3.91**2 * unit
    sb, se, rss, chi2 = fit_sigma_back(U, unit)
    assert sb == pytest.approx(3.91, rel=1e-12)
    assert se == pytest.approx(0.0, abs=1e-12)


def test_sigma_back_noise_and_error():
    rng = np.random.default_rng(1)
    unit = np.full(40, 0.1)
    est, errs = [], []
    for _ in range(300):
        U = 2.23**2 * unit * (1 + 0.02 * rng.standard_normal(unit.size))
        sb, se, *_ = fit_sigma_back(U, unit, sigma_pJ=0.02 * 2.23**2 * unit)
        est.append(sb)
        errs.append(se)
    # σ_back = sqrt(mean U/U_unit): relative error ≈ 2 %/(2 sqrt(40)) = 0.16 %
    assert np.mean(est) == pytest.approx(2.23, rel=1e-3)
    assert np.std(est) == pytest.approx(np.mean(errs), rel=0.15)


def test_fit_baseline_with_toy_forward():
    t = np.arange(-100, 500, 10.0)
    U = TOY_C * 2.23**2 * np.ones_like(t)
    c = curve_from_arrays(t, U)
    fwd = Forward(toy_trace, "kelvin-voigt", t)
    b = fit_baseline(c, fwd, lp_um=2.65)
    assert b.sigma_back_kPa == pytest.approx(2.23, rel=1e-12)
    assert b.unit_energy_pJ == pytest.approx(TOY_C)
    assert b.n_pre == 10 and b.lp_um == 2.65
    assert b.to_dict()["sigma_back_kPa"] == b.sigma_back_kPa


def test_fit_baseline_real_model_recovers_table2():
    """Real forward model (coarse mesh): the Table 2 Disc 500 σ_back comes back from its own energy."""
    tr = real_trace(mesh_size_um=2.0, area_um2=500.0, lp_um=2.65)
    t = np.arange(-100, 300, 10.0)
    U_model = tr("kelvin-voigt", np.linspace(-100, 290, 391), 2.23, np.zeros(391))
    c = curve_from_arrays(t, np.full(t.size, U_model[0]))
    b = fit_baseline(c, Forward(tr, "kelvin-voigt", t))
    assert b.sigma_back_kPa == pytest.approx(2.23, rel=1e-9)
    # U_s = σ_back² U_unit: the unit energy is the energy per kPa²
    assert b.unit_energy_pJ * 2.23**2 == pytest.approx(U_model[0], rel=1e-9)


def test_lp_from_bessel_decay_profile():
    """Synthetic decay from the analytic disc solution (Eq. 10) → l_p back, amplitude irrelevant."""
    r0 = analytic.radius_from_area(1000.0)
    d = np.linspace(0.0, 15.0, 31)
    for lp in (2.65, 3.75, 8.7):
        u = np.abs(analytic.displacement(r0 - d, r0, lp, 3.91))
        rng = np.random.default_rng(0)
        un = u * (1 + 0.01 * rng.standard_normal(d.size))
        fit = fit_lp_from_decay(d, un, pattern="disc", radius_um=r0)
        assert fit.method == "bessel"
        assert fit.lp_um == pytest.approx(lp, rel=0.03)
        assert abs(fit.lp_um - lp) < 4 * fit.lp_stderr_um + 1e-3 * lp
        exact = fit_lp_from_decay(d, 7.0 * u, pattern="disc", radius_um=r0)
        assert exact.lp_um == pytest.approx(lp, rel=1e-5)


def test_lp_from_exponential_decay_profile():
    d = np.linspace(0, 20, 21)
    fit = fit_lp_from_decay(d, 0.3 * np.exp(-d / 5.6), pattern="hazard")
    assert fit.method == "exponential"
    assert fit.lp_um == pytest.approx(5.6, rel=1e-6)
    assert fit.amplitude_um == pytest.approx(0.3, rel=1e-6)


def test_decay_profile_file_and_errors(tmp_path):
    p = tmp_path / "decay.csv"
    d = np.linspace(0, 10, 11)
    p.write_text("distance_um,displacement_um\n" + "\n".join(f"{a},{-0.2 * math.exp(-a / 3)}" for a in d))
    dd, uu = read_decay_profile(p)
    assert dd.size == 11
    assert fit_lp_from_decay(dd, uu, pattern="donut").lp_um == pytest.approx(3.0, rel=1e-6)
    bad = tmp_path / "bad.csv"
    bad.write_text("distance,displacement_um\n0,1\n")
    with pytest.raises(InputError, match="^distance_um:"):
        read_decay_profile(bad)
    with pytest.raises(InputError, match="^decay: need ≥ 3"):
        fit_lp_from_decay([0, 1], [1, 0.5], pattern="hazard")
    with pytest.raises(InputError, match="^radius_um:"):
        fit_lp_from_decay(d, np.exp(-d), pattern="disc")


def test_resolve_lp():
    """The one l_p resolver (optocell.specs.lp): given, unknown (refused by the problem), decay."""
    from optocell.specs.assemble import FitProblem
    from optocell.specs.fitting import FitOptions
    from optocell.specs.lp import resolve_lp

    g = resolve_lp({"lp": 3.75}, "given")
    assert (g.lp_um, g.stderr_um, g.source) == (3.75, None, "given")
    none = resolve_lp({"lp": None}, "default")
    assert none.lp_um is None
    with pytest.raises(InputError) as exc:
        FitProblem(FitOptions(), none).require_lp()
    msg = str(exc.value)
    assert msg.startswith("lp:") and "cannot fix both" in msg and "\n" not in msg
    decay = (np.arange(10.0), np.exp(-np.arange(10.0) / 2))
    v = {"lp": 3.0, "pattern": "hazard", "area": 1000.0}
    from optocell.fit.baseline import lp_decay_fit

    with pytest.raises(InputError, match="^lp: give either"):
        resolve_lp(v, "given", decay, fit_decay=lp_decay_fit)
    got = resolve_lp(v, "preset", decay, "hazard", lp_decay_fit)  # a preset's l_p yields to a measured decay profile
    assert got.lp_um == pytest.approx(2.0) and got.source.startswith("decay") and got.decay is not None
