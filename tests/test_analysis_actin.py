"""Actin order (Fig. S1e): known angles and orders are recovered."""

import numpy as np
import pytest

pytest.importorskip("skimage")

from optocell.analysis.actin import analyze_actin, nematic_order
from optocell.analysis.samples import disc_mask, fibre_image, stripes_image
from optocell.errors import InputError


@pytest.mark.parametrize("angle", [30.0, 90.0, 0.0, 135.0])
def test_aligned_fibres_angle_and_order(angle):
    res = analyze_actin(fibre_image((192, 192), angle, kappa=None, n_fibres=300))
    d = (res.mean_angle_deg - angle + 90) % 180 - 90
    assert abs(d) < 2.0
    assert res.order_parameter > 0.9
    assert 0.0 <= res.mean_angle_deg < 180.0


@pytest.mark.parametrize("angle", [30.0, 90.0])
def test_stripes_exact(angle):
    res = analyze_actin(stripes_image((128, 128), angle, 12.0))
    assert abs((res.mean_angle_deg - angle + 90) % 180 - 90) < 1.0
    assert res.order_parameter > 0.99


def test_isotropic_images_have_low_order():
    rng = np.random.default_rng(0)
    assert analyze_actin(rng.random((192, 192))).order_parameter < 0.2
    iso = analyze_actin(fibre_image((192, 192), 0.0, kappa=0, n_fibres=300), weighting="none")
    assert iso.order_parameter < 0.2


def test_partial_order_and_mask():
    img = fibre_image((192, 192), 60.0, kappa=4.0, n_fibres=300)
    m = disc_mask((192, 192), 80.0)
    res = analyze_actin(img, m)
    assert 0.6 < res.order_parameter < 0.97
    assert abs((res.mean_angle_deg - 60 + 90) % 180 - 90) < 5
    assert res.n_pixels == m.sum()
    with pytest.raises(InputError, match="sizes must match"):
        analyze_actin(img, m[:-1])
    with pytest.raises(InputError, match="empty"):
        analyze_actin(img, np.zeros_like(m))
    with pytest.raises(InputError, match="constant"):
        analyze_actin(np.ones((20, 20)))


def test_nematic_order_definition():
    S, a = nematic_order(np.deg2rad([10.0, 10.0, 190.0]))
    assert S == pytest.approx(1.0) and a == pytest.approx(10.0)
    S, _ = nematic_order(np.deg2rad([0.0, 90.0]))
    assert S == pytest.approx(0.0, abs=1e-12)


def test_overlay_plot():
    from optocell.plot.analysis import plot_actin_overlay

    img = stripes_image((64, 64), 30.0)
    ax = plot_actin_overlay(img, analyze_actin(img))
    assert "order" in ax.get_title()
