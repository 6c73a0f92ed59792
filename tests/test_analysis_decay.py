"""Displacement decay (Fig. S1a-b): known decay lengths are recovered."""

import math

import numpy as np
import pytest

from optocell.analysis import decay as D
from optocell.analysis.samples import displacement_field
from optocell.errors import InputError


def _grid(**kw):
    return D.grid_from_points(*displacement_field(**kw))


@pytest.mark.parametrize("lam", [5.6, 8.7, 12.0])
def test_exponential_decay_length_recovered(lam):
    res = D.analyze_decay(_grid(decay_length_um=lam, noise_um=0.002), D.disc_outline(1000.0))
    assert res.decay_length_um == pytest.approx(lam, rel=0.02)
    # half max from the profile peak: λ ln 2 (bins of 1 µm: within 3 %)
    assert res.half_max_um == pytest.approx(lam * math.log(2), rel=0.03)
    assert res.decay_length_out_um == pytest.approx(5.0, rel=0.02)


@pytest.mark.parametrize("lp", [3.0, 5.6, 8.7, 12.0])
def test_disc_model_lp_recovered(lp):
    res = D.analyze_decay(_grid(decay_length_um=lp, profile="disc_model", spacing_um=0.5), D.disc_outline(1000.0))
    assert res.model_lp_um == pytest.approx(lp, rel=0.02)


def test_custom_model_profile_and_table():
    g = _grid(decay_length_um=7.0)
    prof = D.decay_profile(g, D.disc_outline(1000.0))
    fit = D.fit_model_lp(prof, lambda d, lp: np.exp(-d / lp))
    assert fit["lp_um"] == pytest.approx(7.0, rel=0.02)
    r = D.analyze_decay(g, D.disc_outline(1000.0))
    tab = D.measures_table([r], ["cell"])
    assert set(tab) == {"label", "area_um2", "half_max_um", "decay_length_um", "model_lp_um"}


def test_off_centre_polygon_and_mask_outlines_agree():
    from optocell.pixelgrid import PixelGrid

    c = (4.0, -3.0)
    g = _grid(decay_length_um=8.7, center_um=c)
    R = math.sqrt(1000 / math.pi)
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    poly = D.polygon_outline(np.c_[c[0] + R * np.cos(t), c[1] + R * np.sin(t)])
    pg = PixelGrid((241, 241), 0.25, origin=c)
    X, Y = pg.pixel_centres()
    mask = D.mask_outline((X - c[0]) ** 2 + (Y - c[1]) ** 2 <= R**2, 0.25, origin=c)
    disc = D.disc_outline(1000.0, c)
    vals = [D.analyze_decay(g, o).decay_length_um for o in (disc, poly, mask)]
    assert vals == pytest.approx([8.7] * 3, rel=0.02)
    # signed distance: > 0 inside
    assert poly.signed_distance(np.array([c[0]]), np.array([c[1]]))[0] == pytest.approx(R, rel=1e-3)
    assert mask.signed_distance(np.array([c[0] + R + 10]), np.array([c[1]]))[0] == pytest.approx(-10, abs=0.3)


def test_readers_and_irregular_grids(tmp_path):
    x, y, ux, uy = displacement_field(half_width_um=10.0)
    from optocell.io.jsoncsv import write_csv

    write_csv(tmp_path / "d.csv", {"x_um": x, "y_um": y, "ux_um": ux, "uy_um": uy})
    np.save(tmp_path / "d.npy", np.c_[x, y, ux, uy])
    n = int(round(math.sqrt(len(x))))
    np.savez(tmp_path / "d.npz", x_um=x[:n], y_um=y[::n], ux_um=ux.reshape(n, n), uy_um=uy.reshape(n, n))
    gs = [D.read_displacement(tmp_path / f"d.{e}") for e in ("csv", "npy", "npz")]
    for g in gs[1:]:
        np.testing.assert_allclose(g.ux_um, gs[0].ux_um)
    # irregular: jittered x
    write_csv(tmp_path / "bad.csv", {"x_um": x + 0.01 * (np.arange(len(x)) % 3), "y_um": y, "ux_um": ux, "uy_um": uy})
    with pytest.raises(InputError, match="not regular"):
        D.read_displacement(tmp_path / "bad.csv")
    write_csv(tmp_path / "miss.csv", {"x_um": x[:-1], "y_um": y[:-1], "ux_um": ux[:-1], "uy_um": uy[:-1]})
    with pytest.raises(InputError, match="not regular"):
        D.read_displacement(tmp_path / "miss.csv")
    write_csv(tmp_path / "cols.csv", {"x_um": x, "y_um": y, "ux": ux})
    with pytest.raises(InputError, match="missing column"):
        D.read_displacement(tmp_path / "cols.csv")
    with pytest.raises(InputError, match="does not exist"):
        D.read_displacement(tmp_path / "nope.csv")
    with pytest.raises(InputError, match="pattern"):
        D.pattern_outline("hexagon", 1000)
    with pytest.raises(InputError, match="inside"):
        D.analyze_decay(gs[0], D.disc_outline(50.0, (500.0, 500.0)))


def test_plot_decay_returns_axes():
    from optocell.plot.analysis import plot_decay

    res = D.analyze_decay(_grid(), D.disc_outline(1000.0))
    ax = plot_decay(res)
    assert ax.get_xlabel().startswith("distance")


def test_disc_model_on_mask_outline():
    from optocell.pixelgrid import PixelGrid

    g = _grid(decay_length_um=6.0, profile="disc_model", spacing_um=0.5)
    pg = PixelGrid((201, 201), 0.4)
    X, Y = pg.pixel_centres()
    mask = D.mask_outline(X**2 + Y**2 <= 1000 / math.pi, 0.4)
    assert D.analyze_decay(g, mask).model_lp_um is None  # auto: no model for a mask
    res = D.analyze_decay(g, mask, model_profile="disc")
    assert res.model_lp_um == pytest.approx(6.0, rel=0.03)
    with pytest.raises(InputError, match="model"):
        D.analyze_decay(g, mask, model_profile="bessel")
