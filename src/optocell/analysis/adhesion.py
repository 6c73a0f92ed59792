"""Adhesion (vinculin) area inside a cell mask (Fig. S1d).

``integrated_signal``
    sum of the raw pixel intensities inside the cell mask (arbitrary units, no
    background subtraction unless ``background`` is given);
``threshold``
    computed from the intensities inside the mask with ``otsu``, ``li`` or ``triangle``
    (``skimage.filters.threshold_*``) or given as a number; adhesion pixels are those
    inside the mask with intensity strictly above it;
``area_um2``
    number of adhesion pixels × pixel_size_um²;
``adhesion_signal``
    sum of the (background-subtracted) intensities over the adhesion pixels only.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["THRESHOLD_METHODS", "AdhesionResult", "parse_threshold", "compute_threshold", "analyze_adhesion"]

log = logging.getLogger(__name__)

THRESHOLD_METHODS = ("otsu", "li", "triangle")


@dataclass
class AdhesionResult:
    integrated_signal: float
    adhesion_signal: float
    area_um2: float
    mask_area_um2: float
    area_fraction: float
    threshold: float
    threshold_method: str
    n_adhesions: int
    pixel_size_um: float
    adhesions: np.ndarray  #: bool (H, W) thresholded pixels inside the mask

    def to_dict(self) -> dict:
        return {
            "integrated_signal": self.integrated_signal,
            "adhesion_signal": self.adhesion_signal,
            "area_um2": self.area_um2,
            "mask_area_um2": self.mask_area_um2,
            "area_fraction": self.area_fraction,
            "threshold": self.threshold,
            "threshold_method": self.threshold_method,
            "n_adhesions": self.n_adhesions,
            "pixel_size_um": self.pixel_size_um,
        }


def parse_threshold(value) -> str | float:
    """``"otsu"``/``"li"``/``"triangle"`` or a finite number (given as str or number)."""
    if isinstance(value, str) and value.strip().lower() in THRESHOLD_METHODS:
        return value.strip().lower()
    try:
        x = float(value.strip() if isinstance(value, str) else value)
    except (TypeError, ValueError):
        raise InputError(f"threshold: {value!r} is not allowed; use otsu, li, triangle or a number") from None
    if not np.isfinite(x):
        raise InputError(f"threshold: must be finite, got {value!r}")
    return x


def compute_threshold(values: np.ndarray, method) -> float:
    method = parse_threshold(method)
    if not isinstance(method, str):
        return float(method)
    from ..imagefiles import skimage_module

    filters = skimage_module("filters")
    v = np.asarray(values, float).ravel()
    if np.ptp(v) == 0:
        raise InputError("image: is constant inside the mask; an automatic threshold is undefined (give a number)")
    return float(getattr(filters, f"threshold_{method}")(v))


def analyze_adhesion(image: np.ndarray, mask: np.ndarray, pixel_size_um: float, threshold="otsu", background: float = 0.0) -> AdhesionResult:
    """Integrated signal and thresholded adhesion area inside ``mask`` (see module docstring)."""
    from scipy import ndimage

    from ..errors import require_finite, require_positive
    from ..imagefiles import check_mask

    img = np.asarray(image, float)
    if img.ndim != 2:
        raise InputError(f"image: must be a 2-D grey image, got shape {img.shape}")
    mask = check_mask(mask, field="mask", shape=img.shape)
    p = require_positive(pixel_size_um, "pixel_size_um", "µm")
    bg = require_finite(background, "background")
    vals = img[mask] - bg
    method = parse_threshold(threshold)
    thr = compute_threshold(vals, method)
    adh = np.zeros(img.shape, bool)
    adh[mask] = vals > thr
    _, n = ndimage.label(adh)
    a_px = p * p
    res = AdhesionResult(
        integrated_signal=float(np.sum(vals)),
        adhesion_signal=float(np.sum(vals[vals > thr])),
        area_um2=float(np.count_nonzero(adh)) * a_px,
        mask_area_um2=float(np.count_nonzero(mask)) * a_px,
        area_fraction=float(np.count_nonzero(adh)) / float(np.count_nonzero(mask)),
        threshold=thr,
        threshold_method=method if isinstance(method, str) else "value",
        n_adhesions=int(n),
        pixel_size_um=p,
        adhesions=adh,
    )
    log.info("adhesion: area %.4g µm² (%d adhesions), threshold %s=%.4g", res.area_um2, n, res.threshold_method, thr)
    return res
