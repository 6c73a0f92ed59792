"""The substrate beyond the foundation: Fourier kernels of an elastic substrate (issue 18).

Traction-force microscopy (TFM) relates the in-plane traction **T** (kPa) that a cell exerts on
the top surface of an elastic substrate (Young's modulus ``E_kPa``, Poisson ratio ``nu``) to the
in-plane surface displacement **u** (µm). In Fourier space (wave vector **k** in rad/µm) the
relation is local: ``ũ_i(k) = G̃_ij(k) T̃_j(k)``. We write the 2×2 Green's tensor through its
longitudinal (along k̂) and transverse compliances,

    G̃_ij = g_L k̂_i k̂_j + g_T (δ_ij − k̂_i k̂_j)      [µm/kPa × µm² → µm per (kPa µm²)]

* half-space (``h_um`` None or inf), Boussinesq–Cerruti (Butler et al., Am J Physiol Cell
  Physiol 282:C595, 2002):  g_T = 2(1+ν)/(E k),  g_L = 2(1+ν)(1−ν)/(E k), i.e.
  G̃_ij = 2(1+ν)/(E k) (δ_ij − ν k_i k_j / k²);
* a layer of thickness h bonded to a rigid base, tangential traction on the top and no normal
  traction (del Álamo et al., PNAS 104:13343, 2007; Trepat et al., Nat Phys 5:426, 2009, in the
  form pyTFM implements in ``ffttc_traction_finite_thickness``, fabrylab/pyTFM
  ``pyTFM/TFM_functions.py``), with μ = E/(2(1+ν)) and r = k h:
  g_T = tanh(r)/(μ k),  g_L = 2(1−ν²)/(E k γ(r)),
  γ = [(3−4ν) + ((1−2ν)² + r²) sech² r] / [(3−4ν) tanh r + r sech² r].
  We evaluate sech through exp(−r) (pyTFM's cosh overflows to NaN for large k h and falls back
  to the half-space); h → ∞ gives γ → 1, the half-space; k h → 0 gives g_T = g_L = h/μ (a thin
  layer in pure shear, Trepat 2009's limit).

The k = 0 term (the net force of the field): the half-space compliance diverges (a net force on a
half-space has a logarithmically divergent displacement), so we set G̃(0) = 0 (displacements are
defined up to a constant: the mean is removed). The finite layer has the finite limit
G̃(0) = (h/μ) δ_ij, which the forward keeps. The inverse sets T̃(0) = 0 in both cases: the mean
measured displacement is drift, and a cell's net force is zero.

The FTTC inverse with Tikhonov regularisation (Sabass et al., Biophys J 94:207, 2008, zero-order
Tikhonov): per wave vector T̃ = argmin |G̃T̃ − ũ|² + α²|T̃|² = (G̃ᵀG̃ + α²)⁻¹ G̃ᵀ ũ, which on the
two eigen-directions is g/(g² + α²). ``tikhonov`` = λ is dimensionless: α = λ G_ref with
G_ref = 2(1+ν) Δ/E, the half-space's transverse compliance at k = 1/Δ (Δ the pixel size), so the
filter g²/(g² + α²) = 1/(1 + λ²(kΔ)²) for the half-space (transverse): it halves the traction at
k = 1/(λΔ). λ = 0 is the plain FTTC.

Grids: arrays are indexed [row, column] with spacing ``pixel_um`` on both axes; by default y
(and the y components) point along increasing row, as in the image arrays TFM software writes.
optocell's maps (:mod:`optocell.tractionmaps`) have y pointing up, towards row 0: pass
``y_up=True`` and the y components are negated on the way in and out (the kernel's shear
coupling G̃_xy changes sign under a flip of the y components alone, so this is not optional). The
convolution is the continuous one discretised on the grid (u = ifft2(G̃ · fft2(T)); the pixel
area cancels). ``pad=True`` zero-pads to at least twice the size (scipy.fft.next_fast_len) so
the periodic FFT does not wrap the field of one edge onto the other; ``pad=False`` is the exact
periodic convolution. NaN (and infinite) entries are taken as zero.
"""

from __future__ import annotations

import functools

import numpy as np
import scipy.fft

from .errors import InputError

__all__ = ["fourier_kernel", "compliances", "forward_displacement", "fttc_traction", "wavevectors"]


def _finite_h(h_um) -> bool:
    return h_um is not None and np.isfinite(float(h_um))


def compliances(k, E_kPa: float, nu: float, h_um=None):
    """Longitudinal and transverse compliances (g_L, g_T) [µm/kPa per µm² … see module] at |k|.

    ``k`` in rad/µm (array, ≥ 0). At k = 0: 0 for the half-space, h/μ for a finite layer.
    """
    k = np.asarray(k, dtype=float)
    E, nu = float(E_kPa), float(nu)
    mu = E / (2.0 * (1.0 + nu))
    kz = np.where(k > 0, k, 1.0)
    if not _finite_h(h_um):
        gT = 2.0 * (1.0 + nu) / (E * kz)
        gL = (1.0 - nu) * gT
        return np.where(k > 0, gL, 0.0), np.where(k > 0, gT, 0.0)
    h = float(h_um)
    r = kz * h
    e = np.exp(-2.0 * r)
    tanh = (1.0 - e) / (1.0 + e)
    sech2 = 4.0 * e / (1.0 + e) ** 2
    gamma = ((3 - 4 * nu) + ((1 - 2 * nu) ** 2 + r**2) * sech2) / ((3 - 4 * nu) * tanh + r * sech2)
    gT = tanh / (mu * kz)
    gL = 2.0 * (1.0 - nu**2) / (E * kz * gamma)
    return np.where(k > 0, gL, h / mu), np.where(k > 0, gT, h / mu)


def _tensor(kx, ky, aL, aT):
    """(xx, xy, yy) of the tensor aL k̂k̂ + aT (I − k̂k̂); at k = 0 the isotropic aT."""
    k = np.hypot(kx, ky)
    kk = np.where(k > 0, k, 1.0)
    cx, cy = np.where(k > 0, kx / kk, 0.0), np.where(k > 0, ky / kk, 0.0)
    xx = np.where(k > 0, aL * cx * cx + aT * (1.0 - cx * cx), aT)
    yy = np.where(k > 0, aL * cy * cy + aT * (1.0 - cy * cy), aT)
    return xx, (aL - aT) * cx * cy, yy


def fourier_kernel(kx, ky, E_kPa: float, nu: float, h_um=None):
    """The Green's tensor (Gxx, Gxy, Gyy) in Fourier space: displacement µm per traction kPa.

    ``kx, ky`` in rad/µm (broadcastable arrays); ``h_um`` None/inf = Boussinesq half-space,
    a number = a layer of that thickness on a rigid base (module docstring for the formulas
    and the k = 0 term).
    """
    kx, ky = np.broadcast_arrays(np.asarray(kx, float), np.asarray(ky, float))
    gL, gT = compliances(np.hypot(kx, ky), E_kPa, nu, h_um)
    return _tensor(kx, ky, gL, gT)


def wavevectors(shape, pixel_um: float, real: bool = False):
    """(kx, ky) [rad/µm] of an FFT grid of ``shape`` = (ny, nx) with spacing ``pixel_um``
    (``real``: the half grid of ``scipy.fft.rfft2`` along x)."""
    ny, nx = shape
    fx = scipy.fft.rfftfreq if real else scipy.fft.fftfreq
    kx = 2.0 * np.pi * fx(nx, d=float(pixel_um))
    ky = 2.0 * np.pi * scipy.fft.fftfreq(ny, d=float(pixel_um))
    return np.meshgrid(kx, ky)


def _padded_shape(shape, pad: bool):
    if not pad:
        return tuple(shape)
    return tuple(scipy.fft.next_fast_len(2 * n, real=True) for n in shape)


def _h_key(h_um):
    return None if not _finite_h(h_um) else float(h_um)


@functools.lru_cache(maxsize=4)  # a few grids x substrates (each ~1.8 MB for a padded 190x190 map)
def _forward_kernel(full: tuple, pixel_um: float, E_kPa: float, nu: float, h_um):
    """The kernel on the rfft grid of ``full``, cached by its values (a stack reuses it)."""
    kx, ky = wavevectors(full, pixel_um, real=True)
    out = fourier_kernel(kx, ky, E_kPa, nu, h_um)
    for a in out:
        a.setflags(write=False)
    return out


@functools.lru_cache(maxsize=4)  # a few grids x substrates (each ~1.8 MB for a padded 190x190 map)
def _inverse_kernel(full: tuple, pixel_um: float, E_kPa: float, nu: float, h_um, tikhonov: float):
    """The regularised inverse (Hxx, Hxy, Hyy): g/(g² + α²) on both eigen-directions, 0 at k = 0."""
    kx, ky = wavevectors(full, pixel_um, real=True)
    k = np.hypot(kx, ky)
    gL, gT = compliances(k, E_kPa, nu, h_um)
    alpha2 = (tikhonov * 2.0 * (1.0 + nu) * pixel_um / E_kPa) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        sL = np.where(k > 0, gL / (gL**2 + alpha2), 0.0)
        sT = np.where(k > 0, gT / (gT**2 + alpha2), 0.0)
    out = _tensor(kx, ky, sL, sT)
    for a in out:
        a.setflags(write=False)
    return out


def _check_pair(a, b, names):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.ndim != 2 or a.shape != b.shape:
        raise InputError(f"{names}: expected two 2-D arrays of one shape, got {a.shape} and {b.shape}")
    return np.where(np.isfinite(a), a, 0.0), np.where(np.isfinite(b), b, 0.0)


def _apply(K, a, b, shape, full):
    """ifft(K · fft([a, b])) cut to ``shape`` (real FFTs)."""
    A, B = scipy.fft.rfft2(a, s=full), scipy.fft.rfft2(b, s=full)
    xx, xy, yy = K
    x = scipy.fft.irfft2(xx * A + xy * B, s=full)[: shape[0], : shape[1]]
    y = scipy.fft.irfft2(xy * A + yy * B, s=full)[: shape[0], : shape[1]]
    return x, y


def forward_displacement(tx, ty, pixel_um: float, E_kPa: float, nu: float, h_um=None, pad: bool = True,
                         y_up: bool = False):
    """Surface displacement (ux, uy) [µm] of the traction (tx, ty) [kPa] on a regular grid.

    Columns are x, rows y (``y_up=False``: y along increasing row; ``True``: towards row 0, as
    optocell's maps), spacing ``pixel_um``; the traction is zero outside the array
    (``pad=True``: zero-padded FFT, no periodic wrap) or periodic (``pad=False``).
    """
    tx, ty = _check_pair(tx, ty, "tx, ty")
    if y_up:
        ux, uy = forward_displacement(tx, -ty, pixel_um, E_kPa, nu, h_um, pad)
        return ux, -uy
    full = _padded_shape(tx.shape, pad)
    K = _forward_kernel(full, float(pixel_um), float(E_kPa), float(nu), _h_key(h_um))
    return _apply(K, tx, ty, tx.shape, full)


def fttc_traction(ux, uy, pixel_um: float, E_kPa: float, nu: float, h_um=None, tikhonov: float = 0.0,
                  pad: bool = True, y_up: bool = False):
    """FTTC inverse: traction (tx, ty) [kPa] from the displacement (ux, uy) [µm].

    The mean displacement (drift) is removed and T̃(0) = 0; ``tikhonov`` = λ ≥ 0 is the
    dimensionless zero-order Tikhonov parameter (module docstring: α = λ·2(1+ν)Δ/E).
    ``pad=True`` zero-pads (the measured field is taken as zero outside the window, as pyTFM
    does); ``pad=False`` inverts the periodic forward exactly; ``y_up`` as for the forward.
    """
    ux, uy = _check_pair(ux, uy, "ux, uy")
    if y_up:
        tx, ty = fttc_traction(ux, -uy, pixel_um, E_kPa, nu, h_um, tikhonov, pad)
        return tx, -ty
    lam = float(tikhonov)
    if not (lam >= 0 and np.isfinite(lam)):
        raise InputError(f"tikhonov: must be a finite number >= 0, got {tikhonov!r}")
    full = _padded_shape(ux.shape, pad)
    K = _inverse_kernel(full, float(pixel_um), float(E_kPa), float(nu), _h_key(h_um), lam)
    return _apply(K, ux - ux.mean(), uy - uy.mean(), ux.shape, full)
