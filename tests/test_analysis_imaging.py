"""Image → model converters (optocell.imagefiles, pixelgrid, maskgeometry, orientation)."""

import numpy as np
import pytest

pytest.importorskip("skimage")

from optocell import imagefiles
from optocell import pixelgrid
from optocell import maskgeometry
from optocell import orientation
from optocell.errors import InputError


def _disc_mask(shape=(201, 201), p=0.5, area=1000.0, centre=(3.0, -2.0)):
    g = pixelgrid.PixelGrid(shape, p)
    X, Y = g.pixel_centres()
    R = np.sqrt(area / np.pi)
    return (X - centre[0]) ** 2 + (Y - centre[1]) ** 2 <= R**2, g


def _stripes(shape, angle_deg, period_px, p=1.0):
    g = pixelgrid.PixelGrid(shape, p)
    X, Y = g.pixel_centres()
    t = np.deg2rad(angle_deg)
    return 0.5 + 0.5 * np.cos(2 * np.pi * (-np.sin(t) * X + np.cos(t) * Y) / (period_px * p))


def test_pixel_grid_convention():
    g = pixelgrid.PixelGrid((5, 7), 2.0)
    x, y = g.to_xy(0, 0)  # top-left pixel
    assert (x, y) == (-6.0, 4.0)
    r, c = g.to_rc(-6.0, 4.0)
    assert (r, c) == (0.0, 0.0)
    g2 = pixelgrid.PixelGrid((5, 7), 2.0, "lower_left")
    assert g2.to_xy(4, 0) == (1.0, 1.0)
    g3 = pixelgrid.PixelGrid((5, 7), 2.0, (10.0, 20.0))
    assert g3.to_xy(2, 3) == (10.0, 20.0)
    with pytest.raises(InputError, match="origin"):
        pixelgrid.PixelGrid((5, 7), 2.0, "middle")


def test_disc_mask_polygon_area_and_centre():
    mask, _ = _disc_mask()
    polys = maskgeometry.mask_to_polygons(mask, 0.5)
    assert len(polys) == 1
    P = polys[0]
    assert P.shape[1] == 2
    assert maskgeometry.polygon_area(P) > 0  # counter-clockwise
    assert abs(maskgeometry.polygon_area(P) - 1000.0) / 1000.0 < 0.01
    np.testing.assert_allclose(P.mean(axis=0), [3.0, -2.0], atol=0.3)
    # lower-left origin shifts everything by half the image size
    P2 = maskgeometry.mask_to_polygons(mask, 0.5, origin="lower_left")[0]
    np.testing.assert_allclose(P2.mean(axis=0), P.mean(axis=0) + 201 / 2 * 0.5, atol=1e-9)


def test_holes_and_specks():
    mask, g = _disc_mask()
    X, Y = g.pixel_centres()
    mask[(X - 3) ** 2 + (Y + 2) ** 2 <= 25] = False  # hole of area 25π
    mask[2:4, 2:4] = True  # speck of 1 µm² (< 10 px = 2.5 µm²): dropped
    mask[10:20, 10:20] = True  # 25 µm² island: kept
    out = maskgeometry.mask_to_polygons(mask, 0.5, with_holes=True)
    assert len(out) == 2
    outer, holes = out[0]
    assert abs(maskgeometry.polygon_area(outer) - 1000) / 1000 < 0.01
    assert len(holes) == 1 and maskgeometry.polygon_area(holes[0]) < 0
    assert abs(-maskgeometry.polygon_area(holes[0]) - 25 * np.pi) / (25 * np.pi) < 0.03
    assert out[1][1] == []
    # 10x10 px island: the pixel-edge contour cuts 4 corners by 1/8 px² each; Douglas-Peucker
    # at 0.5 px removes a little more on such a small shape
    assert abs(maskgeometry.polygon_area(out[1][0]) - 25.0) / 25.0 < 0.1
    exact = maskgeometry.mask_to_polygons(mask, 0.5, with_holes=True, tolerance_px=0)
    assert abs(maskgeometry.polygon_area(exact[1][0]) - (100 - 0.5) * 0.25) < 1e-9
    # default: outer polygons only
    assert len(maskgeometry.mask_to_polygons(mask, 0.5)) == 2


def test_empty_mask_is_input_error():
    with pytest.raises(InputError, match="empty"):
        maskgeometry.mask_to_polygons(np.zeros((10, 10), bool), 1.0)


def test_stripes_along_y_give_yy_tensor():
    mask, g = _disc_mask((128, 128), 0.5, area=500.0, centre=(0, 0))
    img = _stripes((128, 128), 90.0, 8.0, 0.5)
    f = orientation.orientation_field(img, 0.5, sigma_px=2, mask=mask)
    X, Y = g.pixel_centres()
    xy = np.vstack([X[mask], Y[mask]])
    T = f.tensor_at(xy)
    assert T.shape == (2, 2, xy.shape[1])
    np.testing.assert_allclose(T, np.array([[0.0, 0.0], [0.0, 1.0]])[:, :, None] * np.ones(xy.shape[1]), atol=1e-6)
    # outside the image: nearest pixel
    Tout = f.tensor_at(np.array([[1e3], [-1e3]]))
    np.testing.assert_allclose(Tout[:, :, 0], [[0, 0], [0, 1]], atol=1e-6)
    fn = orientation.orientation_field(img, 0.5, interpolation="nearest")
    np.testing.assert_allclose(fn.tensor_at(xy[:, :50]), T[:, :, :50], atol=1e-6)


@pytest.mark.parametrize("angle", [30.0, -45.0, 0.0, 120.0])
def test_tensor_direction_at_angle(angle):
    img = _stripes((96, 96), angle, 12.0)
    f = orientation.orientation_field(img, 1.0, sigma_px=2)
    T = f.tensor_at(np.array([[0.0, 5.0], [0.0, -7.0]]))
    t = np.deg2rad(angle)
    n = np.array([np.cos(t), np.sin(t)])
    np.testing.assert_allclose(T[:, :, 0], np.outer(n, n), atol=0.02)
    assert abs(np.trace(T[:, :, 0]) - 1.0) < 1e-3  # S = 1


def test_isotropic_fill_trace_one():
    rng = np.random.default_rng(0)
    f = orientation.orientation_field(rng.random((64, 64)), 1.0, isotropic_fill=True)
    T = f.tensor_at(np.array([[0.0, 3.0, -10.0], [1.0, 2.0, 5.0]]))
    np.testing.assert_allclose(np.trace(T), 1.0, atol=1e-12)


def test_read_write_roundtrip_and_errors(tmp_path):
    a8 = (np.arange(12 * 10).reshape(12, 10) % 256).astype(np.uint8)
    a16 = (np.arange(12 * 10).reshape(12, 10) * 500).astype(np.uint16)
    imagefiles.write_image(tmp_path / "a.png", a8)
    imagefiles.write_image(tmp_path / "b.tif", a16)
    imagefiles.write_image(tmp_path / "c.png", a16)
    np.testing.assert_array_equal(imagefiles.read_image(tmp_path / "a.png"), a8.astype(float))
    np.testing.assert_array_equal(imagefiles.read_image(tmp_path / "b.tif"), a16.astype(float))
    np.testing.assert_array_equal(imagefiles.read_image(tmp_path / "c.png"), a16.astype(float))
    m = np.zeros((12, 10), bool)
    m[3:6, 2:5] = True
    imagefiles.write_image(tmp_path / "m.png", m)
    np.testing.assert_array_equal(imagefiles.read_mask(tmp_path / "m.png"), m)
    imagefiles.write_image(tmp_path / "empty.png", np.zeros((12, 10), np.uint8))
    with pytest.raises(InputError, match="empty"):
        imagefiles.read_mask(tmp_path / "empty.png")
    (tmp_path / "junk.tif").write_bytes(b"not an image at all")
    with pytest.raises(InputError, match="cannot read"):
        imagefiles.read_image(tmp_path / "junk.tif")
    with pytest.raises(InputError, match="does not exist"):
        imagefiles.read_image(tmp_path / "nope.png")
    with pytest.raises(InputError, match="sizes must match"):
        imagefiles.check_mask(m, shape=(13, 10))
    with pytest.raises(InputError, match="sizes must match"):
        orientation.orientation_field(np.ones((13, 10)), 1.0, mask=m)


def test_rgb_and_stack_inputs(tmp_path):
    import tifffile

    rgb = np.zeros((8, 9, 3), np.uint8)
    rgb[2:5, 3:6, 0] = 255
    imagefiles.write_image(tmp_path / "rgb.png", rgb)
    img = imagefiles.read_image(tmp_path / "rgb.png")
    assert img.shape == (8, 9) and img.max() == pytest.approx(85.0)
    assert imagefiles.read_mask(tmp_path / "rgb.png").sum() == 9
    tifffile.imwrite(tmp_path / "stack.tif", np.zeros((3, 8, 9), np.uint16), photometric="minisblack")
    with pytest.raises(InputError, match="single 2-D"):
        imagefiles.read_image(tmp_path / "stack.tif")
    (tmp_path / "x.jpg2").write_bytes(b"")
    with pytest.raises(InputError, match="extension"):
        imagefiles.read_image(tmp_path / "x.jpg2")


def test_pillow_fallback_reads_png(tmp_path, monkeypatch):
    import sys

    a16 = (np.arange(60).reshape(6, 10) * 1000).astype(np.uint16)
    imagefiles.write_image(tmp_path / "a.png", a16)
    for name in ("skimage", "skimage.io", "skimage.measure", "skimage.feature"):
        monkeypatch.setitem(sys.modules, name, None)  # import → ImportError
    np.testing.assert_array_equal(imagefiles.read_image(tmp_path / "a.png"), a16.astype(float))
    with pytest.raises(InputError, match="install optocell\\[image\\]"):
        maskgeometry.mask_to_polygons(np.ones((5, 5), bool), 1.0)
