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

Grids: arrays are indexed [row, column] = [y, x] with spacing ``pixel_um`` on both axes. The
convolution is the continuous one discretised on the grid (u = ifft2(G̃ · fft2(T)); the pixel
area cancels). ``pad=True`` zero-pads to at least twice the size (scipy.fft.next_fast_len) so
the periodic FFT does not wrap the field of one edge onto the other; ``pad=False`` is the exact
periodic convolution. NaN entries are taken as zero.
"""

from __future__ import annotations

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


def fourier_kernel(kx, ky, E_kPa: float, nu: float, h_um=None):
    """The Green's tensor (Gxx, Gxy, Gyy) in Fourier space: displacement µm per traction kPa.

    ``kx, ky`` in rad/µm (broadcastable arrays); ``h_um`` None/inf = Boussinesq half-space,
    a number = a layer of that thickness on a rigid base (module docstring for the formulas
    and the k = 0 term).
    """
    kx, ky = np.broadcast_arrays(np.asarray(kx, float), np.asarray(ky, float))
    k = np.hypot(kx, ky)
    gL, gT = compliances(k, E_kPa, nu, h_um)
    kk = np.where(k > 0, k, 1.0)
    cx, cy = np.where(k > 0, kx / kk, 0.0), np.where(k > 0, ky / kk, 0.0)
    Gxx = gL * cx * cx + gT * (1.0 - cx * cx)
    Gyy = gL * cy * cy + gT * (1.0 - cy * cy)
    Gxy = (gL - gT) * cx * cy
    at0 = k == 0  # isotropic at k = 0 (both compliances equal there)
    Gxx, Gyy = np.where(at0, gT, Gxx), np.where(at0, gT, Gyy)
    return Gxx, Gxy, Gyy


def wavevectors(shape, pixel_um: float):
    """(kx, ky) [rad/µm] of an FFT grid of ``shape`` = (ny, nx) with spacing ``pixel_um``."""
    ny, nx = shape
    kx = 2.0 * np.pi * scipy.fft.fftfreq(nx, d=float(pixel_um))
    ky = 2.0 * np.pi * scipy.fft.fftfreq(ny, d=float(pixel_um))
    return np.meshgrid(kx, ky)


def _padded_shape(shape, pad: bool):
    if not pad:
        return tuple(shape)
    return tuple(scipy.fft.next_fast_len(2 * n, real=True) for n in shape)


def _check_pair(a, b, names):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.ndim != 2 or a.shape != b.shape:
        raise InputError(f"{names}: expected two 2-D arrays of one shape, got {a.shape} and {b.shape}")
    return np.nan_to_num(a, nan=0.0), np.nan_to_num(b, nan=0.0)


def forward_displacement(tx, ty, pixel_um: float, E_kPa: float, nu: float, h_um=None, pad: bool = True):
    """Surface displacement (ux, uy) [µm] of the traction (tx, ty) [kPa] on a regular grid.

    Rows are y, columns x, spacing ``pixel_um``; the traction is zero outside the array
    (``pad=True``: zero-padded FFT, no periodic wrap) or periodic (``pad=False``).
    """
    tx, ty = _check_pair(tx, ty, "tx, ty")
    shape = tx.shape
    full = _padded_shape(shape, pad)
    Gxx, Gxy, Gyy = fourier_kernel(*wavevectors(full, pixel_um), E_kPa, nu, h_um)
    Tx, Ty = scipy.fft.fft2(tx, s=full), scipy.fft.fft2(ty, s=full)
    ux = scipy.fft.ifft2(Gxx * Tx + Gxy * Ty).real[: shape[0], : shape[1]]
    uy = scipy.fft.ifft2(Gxy * Tx + Gyy * Ty).real[: shape[0], : shape[1]]
    return ux, uy


def fttc_traction(ux, uy, pixel_um: float, E_kPa: float, nu: float, h_um=None, tikhonov: float = 0.0,
                  pad: bool = True):
    """FTTC inverse: traction (tx, ty) [kPa] from the displacement (ux, uy) [µm].

    The mean displacement (drift) is removed and T̃(0) = 0; ``tikhonov`` = λ ≥ 0 is the
    dimensionless zero-order Tikhonov parameter (module docstring: α = λ·2(1+ν)Δ/E).
    ``pad=True`` zero-pads (the measured field is taken as zero outside the window, as pyTFM
    does); ``pad=False`` inverts the periodic forward exactly.
    """
    ux, uy = _check_pair(ux, uy, "ux, uy")
    lam = float(tikhonov)
    if not (lam >= 0 and np.isfinite(lam)):
        raise InputError(f"tikhonov: must be a finite number >= 0, got {tikhonov!r}")
    shape = ux.shape
    full = _padded_shape(shape, pad)
    kx, ky = wavevectors(full, pixel_um)
    k = np.hypot(kx, ky)
    gL, gT = compliances(k, E_kPa, nu, h_um)
    alpha2 = (lam * 2.0 * (1.0 + float(nu)) * float(pixel_um) / float(E_kPa)) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        sL = np.where(k > 0, gL / (gL**2 + alpha2), 0.0)  # regularised inverse compliances
        sT = np.where(k > 0, gT / (gT**2 + alpha2), 0.0)
    kk = np.where(k > 0, k, 1.0)
    cx, cy = kx / kk, ky / kk
    Ux = scipy.fft.fft2(ux - ux.mean(), s=full)
    Uy = scipy.fft.fft2(uy - uy.mean(), s=full)
    along = cx * Ux + cy * Uy  # longitudinal amplitude
    across = -cy * Ux + cx * Uy  # transverse amplitude
    Tx = sL * along * cx - sT * across * cy
    Ty = sL * along * cy + sT * across * cx
    tx = scipy.fft.ifft2(Tx).real[: shape[0], : shape[1]]
    ty = scipy.fft.ifft2(Ty).real[: shape[0], : shape[1]]
    return tx, ty
