"""Orientation fields: actin images → local fibre direction n(x) and order S(x) → motor tensors.

The structure tensor (scikit-image) gives the fibre angle and its coherence;
:class:`OrientationField` interpolates ``S n⊗n`` at mesh points for
:class:`optocell.motor.MotorField` (Eq. 29). Coordinates: :mod:`optocell.pixelgrid`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .errors import InputError
from .imagefiles import check_mask, skimage_module
from .pixelgrid import Origin, PixelGrid

__all__ = ["structure_tensor_xy", "local_orientation", "OrientationField", "orientation_field"]


def structure_tensor_xy(image: np.ndarray, sigma_px: float = 2.0):
    """Structure tensor ``(Jxx, Jxy, Jyy)`` in the (x right, y up) frame.

    Derivatives are central differences (``skimage.feature.structure_tensor``), their
    products are smoothed by a Gaussian window of standard deviation ``sigma_px`` pixels
    (the integration scale).
    """
    feature = skimage_module("feature")
    sigma = float(sigma_px)
    if not (sigma > 0 and math.isfinite(sigma)):
        raise InputError(f"sigma_px: must be a finite number > 0 pixels, got {sigma_px!r}")
    img = np.asarray(image, dtype=np.float64)
    if img.ndim != 2:
        raise InputError(f"image: must be 2-D, got shape {img.shape}")
    scale = float(np.max(np.abs(img))) or 1.0
    Arr, Arc, Acc = feature.structure_tensor(img / scale, sigma=sigma, mode="reflect", order="rc")
    # d/dx = d/dcol, d/dy = -d/drow
    return Acc, -Arc, Arr


def local_orientation(image: np.ndarray, sigma_px: float = 2.0):
    """Local fibre angle [rad, in (-π/2, π/2]] along the fibres and coherence in [0, 1].

    The fibre direction is the eigenvector of the structure tensor with the *smaller*
    eigenvalue (perpendicular to the intensity gradient). Coherence
    ``c = (λ1 - λ2) / (λ1 + λ2)``; pixels without any gradient get ``c = 0`` and angle 0.
    Returns ``(theta, coherence, energy)`` with ``energy = λ1 + λ2`` (trace of J).
    """
    Jxx, Jxy, Jyy = structure_tensor_xy(image, sigma_px)
    tr = Jxx + Jyy
    diff = np.sqrt((Jxx - Jyy) ** 2 + 4.0 * Jxy**2)
    eps = 1e-12 * max(float(np.max(tr)), 1e-300)
    good = tr > eps
    coh = np.zeros_like(tr)
    coh[good] = np.clip(diff[good] / tr[good], 0.0, 1.0)
    theta_grad = 0.5 * np.arctan2(2.0 * Jxy, Jxx - Jyy)
    theta = theta_grad + 0.5 * np.pi
    theta = np.where(theta > 0.5 * np.pi, theta - np.pi, theta)
    theta = np.where(good, theta, 0.0)
    return theta, coh, tr


@dataclass
class OrientationField:
    """Local fibre direction n(x) and order S(x) on a pixel grid.

    ``theta_rad`` (H, W): fibre angle counter-clockwise from +x (y up) along the fibres;
    ``order`` (H, W): local order S = structure-tensor coherence in [0, 1] at the
    integration window ``sigma_px``; pixels outside ``mask`` carry the value of the nearest
    pixel inside it.
    """

    theta_rad: np.ndarray
    order: np.ndarray
    grid: PixelGrid
    sigma_px: float
    mask: np.ndarray | None = None
    interpolation: str = "bilinear"
    isotropic_fill: bool = False
    _T: np.ndarray | None = field(default=None, init=False, repr=False, compare=False)

    @property
    def pixel_size_um(self) -> float:
        return self.grid.pixel_size_um

    @property
    def mean_angle_deg(self) -> float:
        """Order-weighted mean fibre angle, degrees in [0, 180) (ccw from +x, y up)."""
        z = np.sum(self.order * np.exp(2j * self.theta_rad))
        return float(np.degrees(0.5 * np.angle(z)) % 180.0)

    def content_key(self) -> str:
        """Hash of everything that determines :meth:`tensor_at` (cache key of a motor field)."""
        import hashlib

        h = hashlib.sha256()
        for a in (self.theta_rad, self.order, self.mask):
            a = None if a is None else np.ascontiguousarray(a)
            h.update(b"none" if a is None else f"{a.dtype.str}{a.shape}".encode() + a.tobytes())
        h.update(repr((self.grid.shape, float(self.grid.pixel_size_um), self.grid.origin, float(self.sigma_px),
                       self.interpolation, bool(self.isotropic_fill))).encode())
        return h.hexdigest()[:24]

    def tensor_grid(self) -> np.ndarray:
        """The tensor field on the pixel grid, shape (2, 2, H, W) (computed once, cached)."""
        if self._T is None:
            self._T = self._tensor_grid()
        return self._T

    def _tensor_grid(self) -> np.ndarray:
        c, s = np.cos(self.theta_rad), np.sin(self.theta_rad)
        S = self.order
        T = np.empty((2, 2) + self.theta_rad.shape)
        T[0, 0] = S * c * c
        T[0, 1] = T[1, 0] = S * c * s
        T[1, 1] = S * s * s
        if self.isotropic_fill:
            T[0, 0] += 0.5 * (1.0 - S)
            T[1, 1] += 0.5 * (1.0 - S)
        return T

    def tensor_at(self, xy: np.ndarray) -> np.ndarray:
        """``S(x) n(x)⊗n(x)`` at points ``xy`` of shape (2, n) in µm → array (2, 2, n).

        With ``isotropic_fill=True`` the isotropic remainder ``(1 - S) I / 2`` is added so the
        trace is 1 everywhere. Interpolation (``self.interpolation``): ``"bilinear"`` of the
        tensor components or ``"nearest"`` pixel; points outside the image take the nearest
        edge pixel. A perfectly aligned field gives exactly n⊗n.
        """
        xy = np.asarray(xy, dtype=np.float64)
        if xy.ndim == 1 and xy.shape[0] == 2:
            xy = xy[:, None]
        if xy.ndim != 2 or xy.shape[0] != 2:
            raise InputError(f"xy: expected an array of shape (2, n) in µm, got {xy.shape}")
        T = self.tensor_grid()
        H, W = self.theta_rad.shape
        r, c = self.grid.to_rc(xy[0], xy[1])
        r = np.clip(r, 0.0, H - 1.0)
        c = np.clip(c, 0.0, W - 1.0)
        if self.interpolation == "nearest":
            ri = np.rint(r).astype(int)
            ci = np.rint(c).astype(int)
            return T[:, :, ri, ci]
        if self.interpolation != "bilinear":
            raise InputError(f"interpolation: expected 'bilinear' or 'nearest', got {self.interpolation!r}")
        r0 = np.clip(np.floor(r).astype(int), 0, max(H - 2, 0))
        c0 = np.clip(np.floor(c).astype(int), 0, max(W - 2, 0))
        fr = r - r0
        fc = c - c0
        r1 = np.minimum(r0 + 1, H - 1)
        c1 = np.minimum(c0 + 1, W - 1)
        return (
            T[:, :, r0, c0] * (1 - fr) * (1 - fc)
            + T[:, :, r0, c1] * (1 - fr) * fc
            + T[:, :, r1, c0] * fr * (1 - fc)
            + T[:, :, r1, c1] * fr * fc
        )

    __call__ = tensor_at


def orientation_field(
    actin_image: np.ndarray,
    pixel_size_um: float,
    sigma_px: float = 2.0,
    mask: np.ndarray | None = None,
    *,
    origin: Origin = "center",
    interpolation: str = "bilinear",
    isotropic_fill: bool = False,
) -> OrientationField:
    """Fibre orientation field of an actin image for an image-driven motor stress.

    The structure tensor is computed on the whole image at integration scale ``sigma_px``
    pixels (Gaussian window; default 2 px). n is the fibre direction (perpendicular to the
    intensity gradient) and S the local coherence. With a ``mask``, pixels outside it take
    the values of the nearest pixel inside (so the field is defined up to and beyond the
    cell edge). ``OrientationField.tensor_at(xy)`` then gives ``S n⊗n`` (Eq. 29 uniaxial
    motor-stress direction, S = 1 for a perfectly aligned image).
    """
    img = np.asarray(actin_image, dtype=np.float64)
    if img.ndim != 2:
        raise InputError(f"actin_image: must be a 2-D grey image, got shape {img.shape}")
    grid = PixelGrid(img.shape, pixel_size_um, origin)
    if interpolation not in ("bilinear", "nearest"):
        raise InputError(f"interpolation: expected 'bilinear' or 'nearest', got {interpolation!r}")
    if mask is not None:
        mask = check_mask(mask, field="mask", shape=img.shape)
    if float(np.ptp(img)) == 0.0:  # as analyze actin: no fibres, the motor stress would be zero everywhere
        raise InputError("actin_image: is constant (no fibre structure to orient the motor stress)")
    theta, coh, _ = local_orientation(img, sigma_px)
    if mask is not None:
        mask = check_mask(mask, field="mask", shape=img.shape)
        if not mask.all():
            from scipy import ndimage

            _, (ri, ci) = ndimage.distance_transform_edt(~mask, return_indices=True)
            theta = theta[ri, ci]
            coh = coh[ri, ci]
    return OrientationField(theta, coh, grid, float(sigma_px), mask, interpolation, bool(isotropic_fill))
