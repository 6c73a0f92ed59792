"""Actin fibre order of a cell image (Fig. S1e).

The local fibre orientation comes from the structure tensor (:mod:`optocell.orientation`,
``skimage.feature.structure_tensor`` with integration window ``sigma_px``, default 2 px):
the fibre direction is perpendicular to the dominant intensity gradient; the local
coherence ``c = (λ1 - λ2)/(λ1 + λ2)`` in [0, 1] measures how well defined it is.

Global nematic order parameter (pixels inside the mask, or the whole image)::

    z = Σ w_k exp(2 i θ_k) / Σ w_k,   order_parameter = |z|,   mean angle = arg(z) / 2

with ``w_k = c_k`` (``weighting="coherence"``, default: featureless or isotropic pixels
count less) or ``w_k = 1`` (``weighting="none"``). A perfectly aligned image gives 1,
isotropic noise ≈ 0 (≈ 1/sqrt(number of independent windows)).

Angle convention: ``mean_angle_deg`` in [0, 180) is the direction ALONG the fibres,
measured counter-clockwise from the image +x axis (increasing column) with y pointing UP
(i.e. towards decreasing row index), as in :mod:`optocell.pixelgrid`.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["WEIGHTINGS", "ActinResult", "nematic_order", "SIGMA_FRACTION", "MAX_FILTER_TAPS", "check_sigma",
           "analyze_actin"]

log = logging.getLogger(__name__)

WEIGHTINGS = ("coherence", "none")


@dataclass
class ActinResult:
    order_parameter: float
    mean_angle_deg: float
    mean_coherence: float
    n_pixels: int
    sigma_px: float
    weighting: str
    theta_rad: np.ndarray  #: local fibre angle per pixel (H, W), (-π/2, π/2]
    coherence: np.ndarray  #: local coherence per pixel (H, W)
    mask: np.ndarray | None

    def to_dict(self) -> dict:
        return {
            "order_parameter": self.order_parameter,
            "mean_angle_deg": self.mean_angle_deg,
            "mean_coherence": self.mean_coherence,
            "n_pixels": self.n_pixels,
            "sigma_px": self.sigma_px,
            "weighting": self.weighting,
            "angle_convention": "counter-clockwise from image +x, y up, along the fibres, [0, 180)",
        }


def nematic_order(theta_rad: np.ndarray, weights: np.ndarray | None = None) -> tuple:
    """``(order in [0, 1], mean angle in degrees [0, 180))`` of axial angles ``theta_rad``."""
    th = np.asarray(theta_rad, float).ravel()
    w = np.ones_like(th) if weights is None else np.asarray(weights, float).ravel()
    W = float(np.sum(w))
    if not W > 0:
        return 0.0, float("nan")
    z = np.sum(w * np.exp(2j * th)) / W
    ang = math.degrees(0.5 * math.atan2(z.imag, z.real)) % 180.0
    return float(min(abs(z), 1.0)), float(ang)


#: the structure-tensor window must fit well inside the image: σ ≤ min(shape) / SIGMA_FRACTION
SIGMA_FRACTION = 4.0
#: and the Gaussian filtering (≈ 6 components × pixels × (8σ + 1) taps) stays below this many taps
MAX_FILTER_TAPS = 2e10


def check_sigma(sigma_px: float, shape) -> float:
    """Bound the integration window σ [px]: finite, > 0, at most a quarter of the image's smaller
    side (a larger window has no local meaning and the filter would run for minutes)."""
    try:
        s = float(sigma_px)
    except (TypeError, ValueError):
        raise InputError(f"sigma: expected a number of pixels > 0, got {sigma_px!r}") from None
    if not (s > 0 and math.isfinite(s)):
        raise InputError(f"sigma: must be a finite number of pixels > 0, got {sigma_px!r}")
    hi = min(shape) / SIGMA_FRACTION
    if s > hi:
        raise InputError(f"sigma: must be at most {hi:g} px (a quarter of the image's smaller side, "
                         f"{min(shape)} px), got {sigma_px!r}")
    taps = 6.0 * float(np.prod(shape)) * (8.0 * s + 1.0)
    if taps > MAX_FILTER_TAPS:
        raise InputError(f"sigma: {s:g} px on a {shape[0]} × {shape[1]} image needs ~{taps:.2g} filter taps, "
                         f"more than the {MAX_FILTER_TAPS:.0e} bound (minutes); use a smaller `sigma` or a "
                         "downsampled image")
    return s


def analyze_actin(image: np.ndarray, mask: np.ndarray | None = None, sigma_px: float = 2.0, weighting: str = "coherence") -> ActinResult:
    """Orientation field, global order parameter and mean fibre angle of an actin image."""
    from ..imagefiles import check_mask
    from ..orientation import local_orientation

    img = np.asarray(image, float)
    if img.ndim != 2:
        raise InputError(f"image: must be a 2-D grey image, got shape {img.shape}")
    if weighting not in WEIGHTINGS:
        raise InputError(f"weighting: {weighting!r} is not allowed; choose one of {', '.join(WEIGHTINGS)}")
    if mask is not None:
        mask = check_mask(mask, field="mask", shape=img.shape)
    if float(np.ptp(img if mask is None else img[mask])) == 0.0:
        raise InputError("image: is constant (no structure to analyse)")
    check_sigma(sigma_px, img.shape)
    theta, coh, _ = local_orientation(img, sigma_px)
    sel = np.ones(img.shape, bool) if mask is None else mask
    w = coh[sel] if weighting == "coherence" else None
    S, ang = nematic_order(theta[sel], w)
    res = ActinResult(S, ang, float(np.mean(coh[sel])), int(np.count_nonzero(sel)), float(sigma_px), weighting, theta, coh, mask)
    log.info("actin: order %.3f, mean angle %.2f deg over %d px", S, ang, res.n_pixels)
    return res
