"""Closed forms of the isotropic contractile disc (Section 4, Eqs. 10-26) against first principles.

Every closed form is checked against direct numerical quadrature of its *defining* integral,
with the displacement written out from Eq. 10 here (not taken from the library):

    U_s   = Y²/(2 Y_s) · 2π ∫_0^{r0} r u_r(r)² dr        (Eq. 9/11)
    F_tot = Y · 2π ∫_0^{r0} r |u_r(r)| dr                (Eq. 13)

The Bessel functions are evaluated exponentially scaled (``ive``), so the integrands stay
finite for r0/l_p up to 1e3. Eq. 10 is also checked to solve the radial force balance
(λ+2μ)(u'' + u'/r - u/r²) = Y u with the free-edge condition σ_rr(r0) = 0 (finite differences).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy import integrate, special

from optocell import analytic
from optocell.params import Cell, Model, Substrate

LP = 4.0  # µm
SIGMA = 4.0  # kPa
XS = [1e-3, 1e-2, 0.1, 0.5, 1.0, 2.0, 4.46, 10.0, 30.0, 100.0, 300.0, 1e3]
CELLS = {"default": Cell(), "nu0.3": Cell(E_c=7.0, nu_c=0.3, h_c=0.8)}


def u_eq10(r, r0, lp, sigma, cell):
    """Eq. 10 written out literally, with I_n(s) = e^s ive(n, s) (µm, kPa)."""
    lam, mu = cell.lame
    x0 = r0 / lp
    s = np.asarray(r, dtype=float) / lp
    D_scaled = special.ive(0, x0) - (2 * mu / (lam + 2 * mu)) * (lp / r0) * special.ive(1, x0)  # D(x0) e^{-x0}
    return -lp * sigma * cell.h_c / (lam + 2 * mu) * np.exp(s - x0) * special.ive(1, s) / D_scaled


def _quad(f, r0, lp):
    """∫_0^{r0} f(r) dr, split near the edge where the integrand lives for r0 ≫ l_p."""
    edges = sorted({0.0, r0} | {r0 - k * lp for k in (60, 30, 15, 8, 4, 2, 1, 0.5) if r0 - k * lp > 0})
    total = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        val, err = integrate.quad(f, a, b, epsabs=0.0, epsrel=1e-12, limit=200)
        total += val
    return total


def quad_energy_pJ(r0, lp, sigma, cell, substrate=Substrate()):
    Y = Model(cell=cell, lp=lp).Y
    val = _quad(lambda r: r * u_eq10(r, r0, lp, sigma, cell) ** 2, r0, lp)
    return Y**2 / (2 * substrate.Y_s) * 2 * math.pi * val / 1000.0  # fJ → pJ


def quad_force_nN(r0, lp, sigma, cell):
    Y = Model(cell=cell, lp=lp).Y
    val = _quad(lambda r: r * abs(u_eq10(r, r0, lp, sigma, cell)), r0, lp)
    return Y * 2 * math.pi * val


# --------------------------------------------------------------------------- Eq. 10


@pytest.mark.parametrize("cell", CELLS.values(), ids=CELLS.keys())
@pytest.mark.parametrize("x", [1e-3, 0.5, 4.46, 30.0, 1e3])
def test_displacement_matches_eq10(x, cell):
    r0 = x * LP
    r = np.linspace(0.0, r0, 41)
    u = analytic.displacement(r, r0, LP, SIGMA, cell)
    ref = u_eq10(r, r0, LP, SIGMA, cell)
    assert np.all(np.isfinite(u))
    assert u[0] == 0.0 and np.all(u <= 0) and u[-1] < 0  # inward, zero at the centre
    assert np.all(np.diff(u) <= 0)  # |u_r| grows towards the edge (underflows to 0 deep inside for x = 1e3)
    np.testing.assert_allclose(u, ref, rtol=1e-12, atol=1e-300)
    # zero outside the disc
    assert float(analytic.displacement(1.01 * r0, r0, LP, SIGMA, cell)) == 0.0


@pytest.mark.parametrize("cell", CELLS.values(), ids=CELLS.keys())
@pytest.mark.parametrize("x", [0.5, 4.46, 20.0])
def test_eq10_solves_force_balance_ode(x, cell):
    r0 = x * LP
    lam, mu = cell.lame
    Y = Model(cell=cell, lp=LP).Y

    def u(r):
        return np.asarray(analytic.displacement(r, r0, LP, SIGMA, cell), dtype=float)

    for r in (0.2 * r0, 0.5 * r0, 0.8 * r0, 0.95 * r0):
        h = min(1e-3 * LP, 2e-4 * r)  # u ≈ c r near the centre: the three terms nearly cancel
        um, u0, up = u(r - h), u(r), u(r + h)
        d1 = (up - um) / (2 * h)
        d2 = (up - 2 * u0 + um) / h**2
        lhs = (lam + 2 * mu) * (d2 + d1 / r - u0 / r**2)
        rhs = Y * u0
        assert lhs == pytest.approx(rhs, rel=1e-5), (x, r)


@pytest.mark.parametrize("cell", CELLS.values(), ids=CELLS.keys())
@pytest.mark.parametrize("x", [0.1, 1.0, 4.46, 30.0, 300.0])
def test_eq10_free_edge(x, cell):
    r0 = x * LP
    lam, mu = cell.lame
    h = 1e-3 * LP
    uk = [float(analytic.displacement(r0 - k * h, r0, LP, SIGMA, cell)) for k in range(5)]
    # 4th-order one-sided derivative at r0
    du = (25 * uk[0] - 48 * uk[1] + 36 * uk[2] - 16 * uk[3] + 3 * uk[4]) / (12 * h)
    sigma_rr = (lam + 2 * mu) * du + lam * uk[0] / r0 + SIGMA * cell.h_c
    assert abs(sigma_rr) <= 1e-7 * SIGMA * cell.h_c, sigma_rr


# --------------------------------------------------------------------------- Eqs. 11-14


@pytest.mark.parametrize("cell", CELLS.values(), ids=CELLS.keys())
@pytest.mark.parametrize("x", XS)
def test_strain_energy_eq11_vs_quadrature(x, cell):
    r0 = x * LP
    U = analytic.strain_energy_pJ(r0, LP, SIGMA, cell)
    Uq = quad_energy_pJ(r0, LP, SIGMA, cell)
    assert np.isfinite(U) and U > 0
    assert U == pytest.approx(Uq, rel=1e-8)
    # and ζ itself: U_s = π (σ h)² ζ / (2 Y_s)
    z = analytic.zeta(x, cell.nu_c)
    assert U == pytest.approx(math.pi * (SIGMA * cell.h_c) ** 2 * z / (2 * Substrate().Y_s) / 1000.0, rel=1e-13)


@pytest.mark.parametrize("cell", CELLS.values(), ids=CELLS.keys())
@pytest.mark.parametrize("x", XS)
def test_total_force_corrected_eq13_vs_quadrature(x, cell):
    r0 = x * LP
    F = analytic.total_force_nN(r0, LP, SIGMA, cell)
    Fq = quad_force_nN(r0, LP, SIGMA, cell)
    assert np.isfinite(F) and F > 0
    assert F == pytest.approx(Fq, rel=1e-8)
    b = analytic.beta(x, cell.nu_c)
    T = SIGMA * cell.h_c
    # the corrected Eq. 13: F_tot = 2π σ0 h_c l_p β(x) ...
    assert F == pytest.approx(2 * math.pi * T * LP * b, rel=1e-13)
    # ... and not the printed 2π σ0 h_c β / l_p (off by l_p² = 16 here)
    assert Fq / (2 * math.pi * T * b / LP) == pytest.approx(LP**2, rel=1e-8)


@pytest.mark.parametrize("x", [1e-3, 0.3, 3.0, 10.0])
def test_beta_struve_form_eq14(x):
    """Eq. 14 with modified Struve functions, where it does not cancel catastrophically
    (L0 I1 - L1 I0 ~ e^x from two terms ~ e^{2x}: useless in double precision beyond x ≈ 20)."""
    nu = 0.5
    num = math.pi / 2 * x * (special.modstruve(0, x) * special.iv(1, x) - special.modstruve(1, x) * special.iv(0, x))
    den = special.iv(0, x) - (1 - nu) * special.iv(1, x) / x
    assert analytic.beta(x, nu) == pytest.approx(num / den, rel=1e-7)


@pytest.mark.parametrize("x", [1e-3, 0.3, 3.0, 40.0])
def test_zeta_eq12_direct(x):
    nu = 0.5
    i0, i1 = special.iv(0, x), special.iv(1, x)
    z = x**2 * (i1**2 + 2 / x * i0 * i1 - i0**2) / (i0 - (1 - nu) / x * i1) ** 2
    # the direct form cancels for small x; compare loosely there
    assert analytic.zeta(x, nu) == pytest.approx(z, rel=1e-9 if x > 0.1 else 1e-3)


def test_no_overflow_up_to_1e3_and_beyond():
    x = np.logspace(-3, 4, 141)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        z = analytic.zeta(x)
        b = analytic.beta(x)
        U = [analytic.strain_energy_pJ(xi * LP, LP, SIGMA) for xi in x]
        F = [analytic.total_force_nN(xi * LP, LP, SIGMA) for xi in x]
        u = analytic.displacement(np.linspace(0, 1e3 * LP, 1001), 1e3 * LP, LP, SIGMA)
    for arr in (z, b, U, F, u):
        assert np.all(np.isfinite(arr))
    assert np.all(z > 0) and np.all(b > 0)
    assert np.all(np.diff(z) > 0) and np.all(np.diff(b) > 0)  # monotone in the disc size


# --------------------------------------------------------------------------- asymptotes


def test_small_disc_asymptotes_eqs16_19():
    xs = np.array([1e-1, 3e-2, 1e-2, 3e-3, 1e-3])
    rz = np.array([analytic.zeta(x) / analytic.zeta_small(x) for x in xs])
    rb = np.array([analytic.beta(x) / analytic.beta_small(x) for x in xs])
    dz, db = np.abs(rz - 1), np.abs(rb - 1)
    assert np.all(np.diff(dz) < 0) and np.all(np.diff(db) < 0)  # ratio → 1 as x → 0
    assert dz[-1] < 1e-6 and db[-1] < 1e-6
    # the next correction is O(x²) relative
    assert np.all(dz <= 0.5 * xs**2) and np.all(db <= 0.25 * xs**2)
    # dimensional forms Eqs. 18-19
    for x in xs:
        r0 = x * LP
        assert analytic.strain_energy_small_pJ(r0, LP, SIGMA) / analytic.strain_energy_pJ(r0, LP, SIGMA) == pytest.approx(1, abs=0.5 * x**2)
        assert analytic.total_force_small_nN(r0, LP, SIGMA) / analytic.total_force_nN(r0, LP, SIGMA) == pytest.approx(1, abs=0.25 * x**2)
    # Eq. 16 by hand for ν = 0.5: x⁴/(2·2.25)
    assert analytic.zeta_small(1e-3) == pytest.approx(1e-12 / 4.5, rel=1e-14)


def test_large_disc_asymptotes_eqs23_26():
    xs = np.array([10.0, 30.0, 100.0, 300.0, 1000.0])
    rz = np.array([analytic.zeta(x) / x for x in xs])
    rb = np.array([analytic.beta(x) / x for x in xs])
    dz, db = np.abs(rz - 1), np.abs(rb - 1)
    assert np.all(np.diff(dz) < 0) and np.all(np.diff(db) < 0)
    assert dz[-1] < 1e-5 and db[-1] < 1e-3
    # β = x - 1/2 + O(1/x) (ν = 0.5), the O(1) term of Eq. 24's expansion
    assert np.all(np.abs(db[2:] * xs[2:] - 0.5) < 0.02) and np.all(db > 0.5 / xs)
    # Eq. 23's rational form (two-term Hankel forms, ν = 0.5): ratio → 1 like 1/x
    r23 = np.array([analytic.zeta_large_rational(x) / analytic.zeta(x) for x in xs])
    assert np.all(np.diff(np.abs(r23 - 1)) < 0) and abs(r23[-1] - 1) < 5e-4
    # Eq. 24's rational form for β, written out here
    nu = 0.5
    r24 = np.array([x * (1 - 7 / (8 * x)) / (1 + 1 / (8 * x) - (1 - nu) / x - 3 / (8 * x**2)) / analytic.beta(x) for x in xs])
    assert np.all(np.diff(np.abs(r24 - 1)) < 0) and abs(r24[-1] - 1) < 1e-5
    # dimensional forms Eqs. 25-26
    for x in xs:
        r0 = x * LP
        assert analytic.strain_energy_large_pJ(r0, LP, SIGMA) / analytic.strain_energy_pJ(r0, LP, SIGMA) == pytest.approx(1, abs=1.5 / x)
        assert analytic.total_force_large_nN(r0, LP, SIGMA) / analytic.total_force_nN(r0, LP, SIGMA) == pytest.approx(1, abs=0.7 / x)
    T = SIGMA * 1.0
    assert analytic.total_force_large_nN(100.0, LP, SIGMA) == pytest.approx(2 * math.pi * T * 100.0)
    assert analytic.strain_energy_large_pJ(100.0, LP, SIGMA) == pytest.approx(math.pi * T**2 * 25.0 / (2 * Substrate().Y_s) / 1000)


def test_disc_1000_reference_numbers():
    """The disc used throughout the paper's examples (area 1000 µm², l_p 4 µm, σ 4 kPa)."""
    d = analytic.disc_summary(1000.0, LP, SIGMA)
    r0 = math.sqrt(1000.0 / math.pi)
    assert d["radius_um"] == pytest.approx(r0, rel=1e-15)
    assert d["r0_over_lp"] == pytest.approx(r0 / LP)
    assert d["strain_energy_pJ"] == pytest.approx(quad_energy_pJ(r0, LP, SIGMA, Cell()), rel=1e-9)
    assert d["total_force_nN"] == pytest.approx(quad_force_nN(r0, LP, SIGMA, Cell()), rel=1e-9)
    assert d["strain_energy_pJ"] == pytest.approx(0.33101, abs=1e-5)  # Eq. 37 order: ~1 pJ scale
    assert d["total_force_nN"] == pytest.approx(364.159, abs=1e-3)
    assert d["edge_displacement_um"] == pytest.approx(float(u_eq10(r0, r0, LP, SIGMA, Cell())), rel=1e-12)


@pytest.mark.parametrize("x0", [0.5, 1.0, 600.0])
def test_no_jump_at_evaluation_branch_switches(x0):
    """ζ switches to its power series below 0.5, β's ∫ s I1 uses series < 1 and quadrature > 600."""
    e = 1e-12 * x0
    for f in (analytic.zeta, analytic.beta):
        lo, hi = f(x0 - e), f(x0 + e)
        assert abs(hi - lo) / abs(hi) < 1e-11, (f.__name__, x0, hi / lo - 1)
    # and the quadrature of the defining integrals on both sides of the x = 600 switch
    for x in (599.0, 601.0):
        assert analytic.strain_energy_pJ(x * LP, LP, SIGMA) == pytest.approx(quad_energy_pJ(x * LP, LP, SIGMA, Cell()), rel=1e-8)
        assert analytic.total_force_nN(x * LP, LP, SIGMA) == pytest.approx(quad_force_nN(x * LP, LP, SIGMA, Cell()), rel=1e-8)
