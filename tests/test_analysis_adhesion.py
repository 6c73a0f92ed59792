"""Adhesion area (Fig. S1d) of known thresholded blobs."""

import numpy as np
import pytest

pytest.importorskip("skimage")

from optocell.analysis.adhesion import analyze_adhesion, parse_threshold
from optocell.analysis.samples import disc_mask, vinculin_image
from optocell.errors import InputError


def test_known_blob_area_all_methods():
    img = np.full((100, 100), 10.0)
    img[20:30, 40:60] = 110.0  # 200 px blob
    mask = np.zeros_like(img, bool)
    mask[10:90, 10:90] = True
    for th in ("otsu", "li", "triangle", 50.0, "50"):
        res = analyze_adhesion(img, mask, pixel_size_um=0.5, threshold=th)
        assert res.area_um2 == pytest.approx(200 * 0.25)
        assert res.n_adhesions == 1
    assert res.integrated_signal == pytest.approx(10.0 * 6400 + 100.0 * 200)
    assert res.adhesion_signal == pytest.approx(110.0 * 200)
    assert res.mask_area_um2 == pytest.approx(6400 * 0.25)
    # the blob outside the mask does not count
    img[0:5, 0:5] = 500.0
    assert analyze_adhesion(img, mask, 0.5, 50.0).area_um2 == pytest.approx(50.0)


def test_sample_vinculin_image():
    img, cell, blobs = vinculin_image()
    res = analyze_adhesion(img, cell, 0.2, "otsu")
    true_area = blobs.sum() * 0.04
    assert res.area_um2 == pytest.approx(true_area, rel=0.03)


def test_adhesion_errors():
    img = np.ones((10, 10))
    m = disc_mask((10, 10), 3)
    with pytest.raises(InputError, match="threshold"):
        parse_threshold("median")
    with pytest.raises(InputError, match="sizes must match"):
        analyze_adhesion(img, m[:, :-1], 1.0)
    with pytest.raises(InputError, match="constant"):
        analyze_adhesion(img, m, 1.0, "otsu")
    with pytest.raises(InputError, match="pixel_size_um"):
        analyze_adhesion(img, m, 0.0, 0.5)
