"""Closed forms for the isotropic contractile disc (Section 4, Eqs. 10-26).

An isotropically contracting disc of radius r0 (motor stress σ0 δ_ij, 2D tension σ0 h_c) on a
uniform foundation Y = (λ + 2μ)/l_p² (Eq. 6). All functions take lab units (µm, kPa) and
return µm, pJ, nN. With x = r0/l_p:

* u_r(r) = -l_p σ0 h_c/(λ+2μ) · I1(r/l_p) / D(x),  D(x) = I0(x) - (1-ν_c) I1(x)/x      (Eq. 10)
* U_s = π (σ0 h_c)² ζ(x) / (2 Y_s)                                                     (Eq. 11)
* ζ(x) = x² (I1² + (2/x) I0 I1 - I0²) / D²                                              (Eq. 12)
* F_tot = 2π σ0 h_c l_p β(x),  β(x) = (π/2) x (L0 I1 - L1 I0) / D                       (Eqs. 13-14)

**Correction to Eq. 13.** The supplement writes F_tot = 2π σ0 h_c β(x) / l_p. That is not
dimensionally a force, and it contradicts its own limits Eq. 19 and Eq. 26 (F_tot → 2π σ0 h_c r0
= 2π σ0 h_c l_p x). The defining integral F_tot = Y ∫ |u_r| dA evaluates to 2π σ0 h_c l_p β(x);
that is what is implemented (checked against quadrature of the integral in the tests).

Eqs. 11-12 and 14 agree with their defining integrals as written (ζ uses
∫_0^x s I1(s)² ds = x²/2 (I1² + 2 I0 I1/x - I0²), β uses ∫_0^x s I1(s) ds = π x (L0 I1 - L1 I0)/2).

Numerics: everything is evaluated with exponentially scaled Bessel functions ``ive`` (so
I_n(x) = e^x ive(n, x)); common e^x factors cancel analytically, which keeps the formulas finite
for r0/l_p from 1e-3 to 1e3 and beyond. The Struve form L0 I1 - L1 I0 of β cancels
catastrophically for large x (both terms ~ e^{2x}/x, result ~ e^x), so β is evaluated from the
equivalent ∫_0^x s I1 ds = x I0(x) - ∫_0^x I0 (see ``_int_sI1``); ζ's numerator uses its power
series for x < 0.5, where I1² + 2 I0 I1/x - I0² cancels.
"""

from __future__ import annotations

import math
from typing import Union

import numpy as np

from .scipy_import import prime_scipy

__all__ = ["ArrayLike", "zeta", "beta", "decay_shape", "displacement", "strain_energy_pJ", "total_force_nN",
           "zeta_small", "beta_small", "zeta_large", "beta_large", "zeta_large_rational", "strain_energy_small_pJ",
           "strain_energy_large_pJ", "total_force_small_nN", "total_force_large_nN", "radius_from_area", "disc_summary"]

prime_scipy()  # scipy without numpy's tool modules (start-up time)
from scipy import special  # noqa: E402

from .errors import require, require_positive
from .params import FJ_PER_PJ, Cell, Substrate

ArrayLike = Union[float, np.ndarray]


def _ratio_D(x: np.ndarray, nu: float) -> np.ndarray:
    """D(x) e^{-x} = ive(0,x) - (1-ν) ive(1,x)/x."""
    return special.ive(0, x) - (1.0 - nu) * special.ive(1, x) / x


def _zeta_num_series(x: np.ndarray) -> np.ndarray:
    """(2/x²) ∫_0^x s I1(s)² ds = I1² + 2 I0 I1/x - I0² as a power series (x < 0.5)."""
    # I1(s) = Σ_k a_k s^{2k+1}, a_k = 1/(2^{2k+1} k! (k+1)!); square by Cauchy product
    n = 10
    a = [1.0 / (2.0 ** (2 * k + 1) * math.factorial(k) * math.factorial(k + 1)) for k in range(n)]
    total = np.zeros_like(x)
    for m in range(n):  # coefficient of s^{2m+2} in I1²
        cm = sum(a[k] * a[m - k] for k in range(m + 1))
        # ∫ s · s^{2m+2} ds = x^{2m+4}/(2m+4); times 2/x²
        total += 2.0 * cm * x ** (2 * m + 2) / (2 * m + 4)
    return total


def zeta(x: ArrayLike, nu: float = 0.5) -> np.ndarray:
    """ζ(x) of Eq. 12 (dimensionless strain energy), stable for 1e-4 ≤ x ≤ 1e4."""
    x_in = x
    x = np.atleast_1d(np.asarray(x, dtype=float))
    i0, i1 = special.ive(0, x), special.ive(1, x)
    # I1² + 2 I0 I1/x - I0² loses digits for small x (→ x²/8): use the series there.
    num = i1**2 + 2.0 * i0 * i1 / x - i0**2
    small = x < 0.5
    if np.any(small):
        xs = x[small]
        num = np.where(small, 0.0, num)
        num[small] = _zeta_num_series(xs) * np.exp(-2.0 * xs)
    out = x**2 * num / _ratio_D(x, nu) ** 2
    return out.reshape(np.shape(x_in)) if np.ndim(x_in) else out[0]


def _int_sI1(x: np.ndarray) -> np.ndarray:
    """e^{-x} ∫_0^x s I1(s) ds, evaluated stably for all x > 0.

    x < 1: Taylor series; 1 ≤ x ≤ 600: ∫ s I1 = x I0(x) - ∫_0^x I0 (``scipy.special.iti0k0``,
    no cancellation there); x > 600: Gauss-Legendre quadrature of the scaled integrand
    s·ive(1, s)·e^{s-x} over [x-60, x] (the rest contributes < e^{-60}).
    """
    x = np.atleast_1d(np.asarray(x, dtype=float))
    out = np.empty_like(x)
    small = x < 1.0
    large = x > 600.0
    mid = ~(small | large)
    if np.any(small):
        xs = x[small]
        # ∫_0^x s I1 = Σ_k x^{2k+3} / (2^{2k+1} k! (k+1)! (2k+3))
        acc = np.zeros_like(xs)
        for k in range(12):
            acc += xs ** (2 * k + 3) / (2.0 ** (2 * k + 1) * math.factorial(k) * math.factorial(k + 1) * (2 * k + 3))
        out[small] = acc * np.exp(-xs)
    if np.any(mid):
        xm = x[mid]
        out[mid] = xm * special.ive(0, xm) - special.iti0k0(xm)[0] * np.exp(-xm)
    if np.any(large):
        nodes, weights = np.polynomial.legendre.leggauss(160)
        for i in np.flatnonzero(large):
            a, b = x[i] - 60.0, x[i]
            s = 0.5 * (b - a) * nodes + 0.5 * (a + b)
            out[i] = 0.5 * (b - a) * np.sum(weights * s * special.ive(1, s) * np.exp(s - b))
    return out


def beta(x: ArrayLike, nu: float = 0.5) -> np.ndarray:
    """β(x) of Eq. 14 (dimensionless total force), stable for 1e-4 ≤ x ≤ 1e4."""
    x_in = x
    x = np.atleast_1d(np.asarray(x, dtype=float))
    out = _int_sI1(x) / _ratio_D(x, nu)
    return out.reshape(np.shape(x_in)) if np.ndim(x_in) else out[0]


def decay_shape(d_um: ArrayLike, r0: float, lp: float) -> np.ndarray:
    """The shape of Eq. 10 against the distance d from the disc edge: I1((r0 - d)/l_p) / I1(r0/l_p).

    1 at the edge (d = 0), falling towards the centre (d = r0); clipped to the disc for
    d > r0 and 1 for d < 0 (callers decide what lies outside). Scaled Bessel functions
    (``ive``) keep it finite for any r0/l_p. The one implementation of the decay shape
    (displacement decay fits, synthetic displacements, the disc model of ``analyze decay``).

    >>> float(decay_shape(0.0, 10.0, 2.0)), round(float(decay_shape(10.0, 10.0, 2.0)), 12)
    (1.0, 0.0)
    """
    r = np.clip(r0 - np.asarray(d_um, dtype=float), 0.0, r0)
    return special.ive(1, r / lp) / special.ive(1, r0 / lp) * np.exp((r - r0) / lp)


def displacement(r: ArrayLike, r0: float, lp: float, sigma_kPa: float, cell: Cell = Cell()) -> np.ndarray:
    """Radial displacement u_r(r) [µm] of Eq. 10 (negative: inward); zero outside r0."""
    r = np.asarray(r, dtype=float)
    require_positive(r0, "r0", "µm")
    require_positive(lp, "lp", "µm")
    lam, mu = cell.lame
    x0 = r0 / lp
    amp = -lp * sigma_kPa * cell.h_c / (lam + 2.0 * mu)
    # I1(r/lp)/D(x0) = e^{r/lp - x0} ive(1, r/lp) / (e^{-x0} D)
    s = np.clip(r, 0.0, r0) / lp
    val = amp * np.exp(s - x0) * special.ive(1, s) / _ratio_D(np.asarray(x0), cell.nu_c)
    return np.where(r <= r0, val, 0.0)


def strain_energy_pJ(r0: float, lp: float, sigma_kPa: float, cell: Cell = Cell(), substrate: Substrate = Substrate()) -> float:
    """Substrate strain energy U_s [pJ] of the isotropic disc, Eq. 11."""
    require_positive(r0, "r0", "µm")
    require_positive(lp, "lp", "µm")
    T = sigma_kPa * cell.h_c
    return float(math.pi * T**2 * zeta(r0 / lp, cell.nu_c) / (2.0 * substrate.Y_s) / FJ_PER_PJ)


def total_force_nN(r0: float, lp: float, sigma_kPa: float, cell: Cell = Cell()) -> float:
    """Total traction force F_tot [nN] = 2π σ0 h_c l_p β(r0/l_p) (Eq. 13, corrected, see module doc)."""
    require_positive(r0, "r0", "µm")
    require_positive(lp, "lp", "µm")
    T = abs(sigma_kPa) * cell.h_c
    return float(2.0 * math.pi * T * lp * beta(r0 / lp, cell.nu_c))


# --- asymptotes (Eqs. 16-19, 23-26) ------------------------------------------------------

def zeta_small(x: ArrayLike, nu: float = 0.5) -> np.ndarray:
    """Eq. 16: ζ(x) → x⁴ / (2 (1+ν)²) for x ≪ 1."""
    x = np.asarray(x, dtype=float)
    return x**4 / (2.0 * (1.0 + nu) ** 2)


def beta_small(x: ArrayLike, nu: float = 0.5) -> np.ndarray:
    """Eq. 17: β(x) → x³ / (3 (1+ν)) for x ≪ 1."""
    x = np.asarray(x, dtype=float)
    return x**3 / (3.0 * (1.0 + nu))


def zeta_large(x: ArrayLike, nu: float = 0.5) -> np.ndarray:
    """Eq. 23 leading term: ζ(x) → x for x ≫ 1."""
    return np.asarray(x, dtype=float)


def beta_large(x: ArrayLike, nu: float = 0.5) -> np.ndarray:
    """Eq. 24 leading term: β(x) → x for x ≫ 1."""
    return np.asarray(x, dtype=float)


def zeta_large_rational(x: ArrayLike) -> np.ndarray:
    """The rational approximation of Eq. 23 (from the two-term Hankel forms Eqs. 21-22, ν_c = 0.5)."""
    x = np.asarray(x, dtype=float)
    return x * (64 - 24 / x - 6 / x**2) / (64 - 48 / x + 3 / x**2 - 9 / x**3 + 9 / (4 * x**4))


def strain_energy_small_pJ(r0, lp, sigma_kPa, cell: Cell = Cell(), substrate: Substrate = Substrate()):
    """Eq. 18: U_s → π (σ0 h_c)² (r0/l_p)⁴ / (4 Y_s (1+ν_c)²)."""
    T = sigma_kPa * cell.h_c
    return math.pi * T**2 * (r0 / lp) ** 4 / (4 * substrate.Y_s * (1 + cell.nu_c) ** 2) / FJ_PER_PJ


def strain_energy_large_pJ(r0, lp, sigma_kPa, cell: Cell = Cell(), substrate: Substrate = Substrate()):
    """Eq. 25 (and Eq. 37): U_s → π (σ0 h_c)² r0 / (2 Y_s l_p)."""
    T = sigma_kPa * cell.h_c
    return math.pi * T**2 * (r0 / lp) / (2 * substrate.Y_s) / FJ_PER_PJ


def total_force_small_nN(r0, lp, sigma_kPa, cell: Cell = Cell()):
    """Eq. 19: F_tot → 2π l_p σ0 h_c (r0/l_p)³ / (3 (1+ν_c))."""
    return 2 * math.pi * lp * abs(sigma_kPa) * cell.h_c * (r0 / lp) ** 3 / (3 * (1 + cell.nu_c))


def total_force_large_nN(r0, lp, sigma_kPa, cell: Cell = Cell()):
    """Eq. 26: F_tot → 2π σ0 h_c r0."""
    return 2 * math.pi * abs(sigma_kPa) * cell.h_c * r0


def radius_from_area(area_um2: float) -> float:
    """Disc radius [µm] of a given area [µm²]."""
    require_positive(area_um2, "area", "µm²")
    return math.sqrt(area_um2 / math.pi)


def disc_summary(area_um2: float, lp: float, sigma_kPa: float, cell: Cell = Cell(), substrate: Substrate = Substrate()) -> dict:
    """Everything the analytic disc predicts, with units in the keys (used by ``optocell analytic``)."""
    require(sigma_kPa == sigma_kPa, "sigma_back", "must be a number")
    r0 = radius_from_area(area_um2)
    x = r0 / lp
    return {
        "area_um2": float(area_um2),
        "radius_um": r0,
        "lp_um": float(lp),
        "r0_over_lp": x,
        "sigma_back_kPa": float(sigma_kPa),
        "tension_nN_per_um": float(sigma_kPa * cell.h_c),
        "zeta": float(zeta(x, cell.nu_c)),
        "beta": float(beta(x, cell.nu_c)),
        "strain_energy_pJ": strain_energy_pJ(r0, lp, sigma_kPa, cell, substrate),
        "total_force_nN": total_force_nN(r0, lp, sigma_kPa, cell),
        "strain_energy_small_limit_pJ": strain_energy_small_pJ(r0, lp, sigma_kPa, cell, substrate),
        "strain_energy_large_limit_pJ": strain_energy_large_pJ(r0, lp, sigma_kPa, cell, substrate),
        "total_force_small_limit_nN": total_force_small_nN(r0, lp, sigma_kPa, cell),
        "total_force_large_limit_nN": total_force_large_nN(r0, lp, sigma_kPa, cell),
        "edge_displacement_um": float(displacement(r0, r0, lp, sigma_kPa, cell)),
        "Y_s_nN_per_um3": substrate.Y_s,
    }
