"""Recovery (issue 18, checks): synthetic maps made from the model on a finer mesh, through the
finite-thickness forward, a 20-µm PIV window, 2 % noise and FTTC on a 2-µm grid, fitted back
with the layer model on a coarser mesh.

The window is a box average of the displacement (a PIV interrogation window), so the fits use
the box resolution kernel (its width fitted); docs/maps.md gives the bias of the Gaussian
kernel on such data."""

from __future__ import annotations

import numpy as np
import pytest

from optocell import Model, build_system, disc, solve_static
from optocell import gridmaps as gm
from optocell.maps.fit import MapData, MapFitSettings, fit_maps, summary
from optocell.maps.modelmaps import model_maps, tfm_like
from optocell.maps.stack import default_region

E_S, NU_S, H_S = 10.0, 0.49, 50.0
SIGMA = 4.0
AREA = 2000.0


def _truth(lp: float, mesh: float, offset=(0.0, 0.0)):
    fine = build_system(disc(AREA), Model(lp=lp), "isotropic", mesh_size_um=mesh)
    return model_maps(fine, solve_static(fine, SIGMA).u, 0.5, margin_um=30.0, E_s_kPa=E_S, nu_s=NU_S, h_s_um=H_S,
                      registration=gm.Registration(offset, 0.0))


def _data(truth, seed: int) -> MapData:
    meas = tfm_like(truth, 4, 20.0, 0.02, np.random.default_rng(seed), E_s_kPa=E_S, nu_s=NU_S, h_s_um=H_S)
    p = meas["pixel_um"]
    ny, nx = meas["tx"].shape
    grid = gm.Grid(meas["origin_um"][0], p, nx, meas["origin_um"][1], -p, ny)
    return MapData(np.stack([meas["tx"], meas["ty"]]), grid, default_region(meas["mask"], p, 10.0), meas["mask"])


def _fit_system():
    return build_system(disc(AREA), Model(lp=4.0), "isotropic", mesh_size_um=1.0)


SETTINGS = MapFitSettings(kernel="box", E_s_kPa=E_S, nu_s=NU_S, h_s_um=H_S)


@pytest.fixture(scope="module")
def resolved():
    truth = _truth(8.0, 0.7)
    return [summary(fit_maps(_data(truth, seed), _fit_system(), SETTINGS)) for seed in range(5)]


def test_sigma_back_within_two_sigma_in_most_seeds_and_lp_recovered(resolved):
    inside = [abs(r["sigma_back_kPa"] - SIGMA) <= 2 * r["sigma_back_kPa_err"] for r in resolved]
    assert np.mean(inside) >= 0.8, [(r["sigma_back_kPa"], r["sigma_back_kPa_err"]) for r in resolved]
    for r in resolved:
        assert not r["lp_unresolved"]
        assert abs(r["lp_um"] - 8.0) <= max(2 * r["lp_um_err"], 0.08 * 8.0), (r["lp_um"], r["lp_um_err"])
        assert r["lp_ci95_um"][0] < 8.0 < r["lp_ci95_um"][1] * 1.05
        assert abs(r["resolution_um"] - 20.0) < 2.0  # the PIV window, found by the box kernel
        assert r["r_squared"] > 0.7 and r["sigma_back_kPa_err"] > 0
        assert r["correlation"]["names"][:2] == ["sigma_back_kPa", "lp_um"]


@pytest.mark.slow
def test_lp_below_the_resolution_is_flagged_not_returned_as_a_silent_bound(caplog):
    truth = _truth(0.6, 0.5)
    flagged = []
    for seed in range(2):
        r = summary(fit_maps(_data(truth, seed), _fit_system(), SETTINGS))
        flagged.append(r["lp_unresolved"])
        assert r["lp_ci95_um"][0] == pytest.approx(SETTINGS.lp_range_um[0])  # the interval reaches the bound
        assert any("does not resolve l_p" in w for w in r["warnings"])
    assert all(flagged)
    assert "does not resolve l_p" in caplog.text


def test_registration_offset_is_found():
    offset = (3.2, -2.1)
    truth = _truth(6.0, 0.7, offset)
    data = _data(truth, 11)
    settings = MapFitSettings(kernel="box", E_s_kPa=E_S, nu_s=NU_S, h_s_um=H_S, fit_offset=True)
    r = fit_maps(data, _fit_system(), settings, gm.Registration((0.0, 0.0), 0.0))
    found = np.asarray(r.registration.offset_um)
    assert np.hypot(*(found - offset)) < 0.5, found
    s = summary(r)
    assert "offset_x_um" in s["parameters"] and 0 < s["parameters"]["offset_x_um"]["error"] < 1.0
    assert abs(s["sigma_back_kPa"] - SIGMA) < 0.1 * SIGMA
