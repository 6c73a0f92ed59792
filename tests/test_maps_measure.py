"""Measurements on traction maps (issue 18): hand computations on small arrays."""

from __future__ import annotations

import numpy as np
import pytest

from optocell import InputError, tfm
from optocell.tractionmaps import TractionMaps
from optocell.maps.measure import contractility_pytfm, measure_frame, measure_maps


def _pair(pixel=2.0):
    """Two pixels pulling towards each other along x (1 kPa each), 3 x 4 grid."""
    tx, ty = np.zeros((3, 4)), np.zeros((3, 4))
    tx[1, 0], tx[1, 3] = 1.0, -1.0
    ux, uy = np.zeros((3, 4)), np.zeros((3, 4))
    ux[1, 0], ux[1, 3] = 0.1, -0.1
    ux[0, 0] = 5.0  # where the traction is 0: no energy
    return tx, ty, ux, uy


def test_energy_and_forces_of_a_small_array_by_hand():
    tx, ty, ux, uy = _pair()
    m = measure_frame(tx, ty, np.ones((3, 4), bool), 2.0, (0.0, 0.0), ux, uy)
    dA = 4.0  # µm²
    assert m.strain_energy_pJ == pytest.approx(0.5 * (1.0 * 0.1 + (-1.0) * (-0.1)) * dA * 1e-3)  # fJ → pJ: 4e-4
    assert m.contractility_nN == pytest.approx(2 * 1.0 * dA)  # both forces point to the centre
    assert m.total_abs_force_nN == pytest.approx(8.0) and m.net_force_nN == pytest.approx(0.0, abs=1e-12)
    assert m.net_force_ratio == pytest.approx(0.0, abs=1e-12) and m.torque_nN_um == pytest.approx(0.0, abs=1e-12)
    assert m.area_um2 == 12 * dA and m.max_traction_kPa == 1.0 and m.n_pixels == 12
    # the epicentre: halfway between the two pixels (columns 0 and 3, row 1): x = 3 µm, y = -2 µm (y up)
    assert (m.force_center_x_um, m.force_center_y_um) == pytest.approx((3.0, -2.0))


def test_expansion_is_negative_and_net_force_and_torque_by_hand():
    tx, ty, _, _ = _pair()
    m = measure_frame(-tx, ty, np.ones((3, 4), bool), 2.0)
    assert m.contractility_nN == pytest.approx(-8.0)
    # one pixel at (x, y) = (2, 0) µm pushing +y with 0.5 kPa, another at (0, -4) µm with +x 1 kPa
    tx, ty = np.zeros((3, 2)), np.zeros((3, 2))
    ty[0, 1], tx[2, 0] = 0.5, 1.0
    m = measure_frame(tx, ty, np.ones((3, 2), bool), 2.0)
    f1, f2 = np.array([0.0, 2.0]), np.array([4.0, 0.0])  # nN
    assert m.net_force_nN == pytest.approx(np.hypot(*(f1 + f2)))
    assert m.net_force_ratio == pytest.approx(np.hypot(4, 2) / 6.0)
    x0, y0 = 1.0, -2.0  # centroid of the 3 x 2 region
    tz = (2 - x0) * 2.0 - (0 - y0) * 0.0 + (0 - x0) * 0.0 - (-4 - y0) * 4.0
    assert m.torque_nN_um == pytest.approx(tz)


def test_contractility_is_pytfms_formula():
    """A direct transcription of pyTFM's contractillity (SI units, pixel indices, image axes)."""
    rng = np.random.default_rng(3)
    tx, ty = rng.standard_normal((6, 7)), rng.standard_normal((6, 7))  # kPa, image axes
    mask = np.zeros((6, 7), bool)
    mask[1:5, 1:6] = True
    c, centre = contractility_pytfm(tx, ty, mask, 0.7)
    txp, typ = np.where(mask, tx * 1e3, 0), np.where(mask, ty * 1e3, 0)
    area = (0.7e-6) ** 2
    fx, fy = txp * area, typ * area
    ta = np.sqrt(txp**2 + typ**2)
    y, x = np.indices(tx.shape)
    bx = np.sum(x * ta**2 + fx * (txp * fx + typ * fy))
    by = np.sum(y * ta**2 + fy * (txp * fx + typ * fy))
    A = np.array([[np.sum(ta**2 + fx**2), np.sum(fx * fy)], [np.sum(fx * fy), np.sum(ta**2 + fy**2)]])
    cx, cy = np.linalg.inv(A) @ np.array([bx, by])
    d = np.sqrt((cx - x) ** 2 + (cy - y) ** 2)
    expected = np.nansum((fx * (cx - x) + fy * (cy - y)) / d) * 1e9
    assert c == pytest.approx(expected, rel=1e-12) and centre == pytest.approx((cx, cy))
    # and the epicentre is the |T|²-weighted centroid (the f terms are ~1e-24 smaller)
    assert cx == pytest.approx(np.sum(x * ta**2) / np.sum(ta**2), rel=1e-9)


def test_mask_nan_holes_and_the_forward_energy():
    tx, ty, ux, uy = _pair()
    tx[2, 2] = np.nan  # a hole: left out, not fatal
    mask = np.zeros((3, 4), bool)
    mask[1, :] = True
    maps = TractionMaps(tx_kPa=tx, ty_kPa=ty, ux_um=ux, uy_um=uy, pixel_um=2.0, mask=mask)
    rows, info = measure_maps(maps)
    assert rows[0].area_um2 == 16.0 and info["energy_from"] == "measured displacement"
    assert rows[0].strain_energy_pJ == pytest.approx(4e-4)
    # no displacement: missing without a substrate, the forward displacement with one
    bare = TractionMaps(tx_kPa=tx, ty_kPa=ty, pixel_um=2.0)
    rows, info = measure_maps(bare)
    assert rows[0].strain_energy_pJ is None and info["energy_from"].startswith("missing")
    rows, info = measure_maps(bare, E_kPa=10.0, nu=0.5, h_um=None)
    fx, fy = tfm.forward_displacement(np.nan_to_num(tx), ty, 2.0, 10.0, 0.5, y_up=True)
    ok = np.isfinite(tx)
    assert rows[0].strain_energy_pJ == pytest.approx(0.5 * np.sum((np.nan_to_num(tx) * fx)[ok]) * 4.0 * 1e-3)
    assert rows[0].strain_energy_pJ > 0 and "E_s = 10 kPa" in info["energy_from"]


def test_an_empty_region_is_one_line():
    tx = np.full((1, 2, 2), np.nan)
    tx[0, 0, 0] = 1.0
    mask = np.zeros((2, 2), bool)
    mask[1, 1] = True
    maps = TractionMaps(tx_kPa=tx, ty_kPa=np.zeros((1, 2, 2)), pixel_um=1.0, mask=mask)
    with pytest.raises(InputError, match=r"^mask: the region holds no pixel with a finite traction$"):
        measure_maps(maps)
