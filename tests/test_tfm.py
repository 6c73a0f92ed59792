"""The substrate kernels of optocell.tfm (issue 18): closed forms, an independent ODE reference,
the FTTC inverse and its Tikhonov regularisation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from optocell import InputError
from optocell import tfm

E, NU = 10.0, 0.45  # kPa, -


def _grid(n, pixel):
    c = (np.arange(n) - (n - 1) / 2) * pixel
    return np.meshgrid(c, c)  # X varies along columns, Y along rows


def _boussinesq_point(F, X, Y, x0, y0, E, nu):
    """u = (1+ν)/(πE r) [(1−ν) F + ν (F·r̂) r̂] of a point force F [nN] at (x0, y0)."""
    rx, ry = X - x0, Y - y0
    r = np.hypot(rx, ry)
    ex, ey = rx / r, ry / r
    dot = F[0] * ex + F[1] * ey
    pre = (1 + nu) / (np.pi * E * r)
    return pre * ((1 - nu) * F[0] + nu * dot * ex), pre * ((1 - nu) * F[1] + nu * dot * ey)


@pytest.mark.parametrize("h", [None, 1e5])
def test_half_space_kernel_matches_the_boussinesq_point_load_in_real_space(h):
    """Two opposite Gaussian loads (net force 0, so the k = 0 choice does not matter): the
    displacement 8-20 µm away equals the superposed point-load solution to 1 %, for the
    half-space and for a 100-mm layer (h → ∞)."""
    n, pixel, s, d = 256, 0.5, 0.5, 4.0
    X, Y = _grid(n, pixel)
    F = np.array([3.0, 1.0])  # nN
    g = lambda x0: np.exp(-((X - x0) ** 2 + Y**2) / (2 * s * s)) / (2 * np.pi * s * s)  # 1/µm²
    tx = F[0] * (g(d / 2) - g(-d / 2))
    ty = F[1] * (g(d / 2) - g(-d / 2))
    ux, uy = tfm.forward_displacement(tx, ty, pixel, E, NU, h)
    ax, ay = _boussinesq_point(F, X, Y, d / 2, 0, E, NU)
    bx, by = _boussinesq_point(-F, X, Y, -d / 2, 0, E, NU)
    r = np.hypot(X, Y)
    ring = (r > 8) & (r < 20)
    ex, ey = ax + bx, ay + by
    err = np.hypot(ux - ex, uy - ey)[ring].max() / np.hypot(ex, ey)[ring].max()
    assert err < 0.01, err


def test_half_space_kernel_is_butlers_closed_form():
    kx, ky = np.array([0.3, 0.0, 1.2]), np.array([0.4, 2.0, -0.5])
    Gxx, Gxy, Gyy = tfm.fourier_kernel(kx, ky, E, NU)
    k = np.hypot(kx, ky)
    pre = 2 * (1 + NU) / (E * k)
    np.testing.assert_allclose(Gxx, pre * (1 - NU * kx**2 / k**2), rtol=1e-12)
    np.testing.assert_allclose(Gxy, pre * (-NU * kx * ky / k**2), rtol=1e-12)
    np.testing.assert_allclose(Gyy, pre * (1 - NU * ky**2 / k**2), rtol=1e-12)
    # k = 0: the half-space term is dropped (net force), the layer keeps h/μ
    assert tfm.fourier_kernel(0.0, 0.0, E, NU)[0] == 0.0
    mu = E / (2 * (1 + NU))
    np.testing.assert_allclose(tfm.fourier_kernel(0.0, 0.0, E, NU, 20.0), (20 / mu, 0.0, 20 / mu))


def test_finite_thickness_tends_to_the_half_space():
    k = np.geomspace(0.01, 50, 40)
    gL, gT = tfm.compliances(k, E, NU, None)
    for h, tol in ((1e4, 1e-9), (1e3, 1e-6)):
        hL, hT = tfm.compliances(k, E, NU, h)
        np.testing.assert_allclose(hL, gL, rtol=tol)
        np.testing.assert_allclose(hT, gT, rtol=tol)
    np.testing.assert_array_equal(tfm.compliances(k, E, NU, np.inf)[0], gL)  # inf = half-space
    hL, hT = tfm.compliances(np.array([1e4]), E, NU, 1e3)  # k h = 1e7: no overflow, no NaN
    assert np.isfinite(hL).all() and np.isfinite(hT).all()


def _layer_bvp(k, h, E, nu):
    """Independent reference: the Navier equations of the layer (3-D, plane strain in x-z for a
    wave e^{ikx}) integrated numerically from the bonded base z = -h (u = 0) to the free top z = 0
    loaded by a unit shear traction; returns the top displacements (g_L, g_T) per unit traction."""
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    mu = E / (2 * (1 + nu))

    def rhs(z, y):  # y = U, W, U', W' (longitudinal, normal)
        U, W, dU, dW = y
        ddU = ((lam + 2 * mu) * k * k * U - (lam + mu) * 1j * k * dW) / mu
        ddW = (mu * k * k * W - (lam + mu) * 1j * k * dU) / (lam + 2 * mu)
        return [dU, dW, ddU, ddW]

    tops = []
    for start in ([0, 0, 1, 0], [0, 0, 0, 1]):
        sol = solve_ivp(rhs, (-h, 0.0), np.array(start, complex), rtol=1e-11, atol=1e-13)
        tops.append(sol.y[:, -1])
    # top tractions: σ_xz = μ(U' + ikW) = 1, σ_zz = λ ikU + (λ+2μ)W' = 0
    A = np.array([[mu * (t[2] + 1j * k * t[1]), lam * 1j * k * t[0] + (lam + 2 * mu) * t[3]] for t in tops]).T
    a, b = np.linalg.solve(A, np.array([1.0, 0.0]))
    gL = a * tops[0][0] + b * tops[1][0]
    # transverse (antiplane) part: μ(V'' − k²V) = 0, V(−h) = 0, μV'(0) = 1
    sol = solve_ivp(lambda z, y: [y[1], k * k * y[0]], (-h, 0.0), [0.0, 1.0], rtol=1e-11, atol=1e-13)
    gT = sol.y[0, -1] / (mu * sol.y[1, -1])
    return gL, gT


@pytest.mark.parametrize("nu", [0.3, 0.45])
@pytest.mark.parametrize("kh", [0.2, 1.0, 3.0])
def test_finite_thickness_kernel_matches_the_layer_ode(kh, nu):
    k, h = 0.5, kh / 0.5
    gL, gT = _layer_bvp(k, h, E, nu)
    assert abs(gL.imag) < 1e-9 * abs(gL)
    cL, cT = tfm.compliances(np.array([k]), E, nu, h)
    np.testing.assert_allclose(cL[0], gL.real, rtol=1e-7)
    np.testing.assert_allclose(cT[0], gT, rtol=1e-7)


def test_thin_layer_limit_is_pure_shear():
    mu = E / (2 * (1 + NU))
    gL, gT = tfm.compliances(np.array([1e-3]), E, NU, 1.0)  # k h = 1e-3
    np.testing.assert_allclose([gL[0], gT[0]], [1 / mu, 1 / mu], rtol=1e-5)


def _ring_traction(n=128, pixel=0.5, R=10.0, w=2.0, t0=1.0):
    """A contractile Gaussian ring (inward, net force 0), band-limited (width 2 µm = 4 px)."""
    X, Y = _grid(n, pixel)
    r = np.hypot(X, Y)
    mag = -t0 * np.exp(-((r - R) ** 2) / (2 * w * w))
    with np.errstate(invalid="ignore", divide="ignore"):
        tx, ty = np.where(r > 0, mag * X / r, 0.0), np.where(r > 0, mag * Y / r, 0.0)
    return tx, ty


@pytest.mark.parametrize("h", [None, 30.0, 5.0])
def test_fttc_inverts_the_forward(h):
    tx, ty = _ring_traction()
    # periodic forward and inverse: exact
    ux, uy = tfm.forward_displacement(tx, ty, 0.5, E, NU, h, pad=False)
    bx, by = tfm.fttc_traction(ux, uy, 0.5, E, NU, h, pad=False)
    assert np.abs(np.hypot(bx - tx, by - ty)).max() < 1e-8  # round-off and the grid mean (T̃(0) = 0)
    # zero-padded forward, displacement cut to the 64-µm window, padded inverse: the field
    # outside the window is lost, which shows as an artefact in the outermost pixels (up to
    # 37 % of the peak for the half-space); more than 12 µm inside the window the error stays
    # below 0.5 % of the peak traction (measured: 0.24 %, 0.15 %, 0.01 % for h = inf, 30, 5 µm)
    ux, uy = tfm.forward_displacement(tx, ty, 0.5, E, NU, h)
    bx, by = tfm.fttc_traction(ux, uy, 0.5, E, NU, h)
    X, Y = _grid(128, 0.5)
    inner = (np.abs(X) < 20) & (np.abs(Y) < 20)
    err = np.hypot(bx - tx, by - ty)[inner].max() / np.hypot(tx, ty).max()
    assert err < 0.005, err


def test_tikhonov_reduces_noise_amplification():
    """2 % white noise on the displacement: the noise reaching the traction (FTTC of the noisy
    minus FTTC of the clean field) is cut > 3x by λ = 0.5 (measured 0.43 → 0.097 kPa RMS for a 1-kPa ring), and the
    error against the true traction inside the window falls too."""
    rng = np.random.default_rng(0)
    tx, ty = _ring_traction()
    ux, uy = tfm.forward_displacement(tx, ty, 0.5, E, NU)
    noise = 0.02 * np.abs(np.hypot(ux, uy)).max()
    nx, ny = ux + noise * rng.standard_normal(ux.shape), uy + noise * rng.standard_normal(ux.shape)
    X, Y = _grid(128, 0.5)
    inner = (np.abs(X) < 20) & (np.abs(Y) < 20)
    rms = lambda a, b, c, d: np.sqrt(np.mean(((a - c) ** 2 + (b - d) ** 2)[inner]))
    amp, err = {}, {}
    for lam in (0.0, 0.5):
        clean = tfm.fttc_traction(ux, uy, 0.5, E, NU, tikhonov=lam)
        noisy = tfm.fttc_traction(nx, ny, 0.5, E, NU, tikhonov=lam)
        amp[lam], err[lam] = rms(*noisy, *clean), rms(*noisy, tx, ty)
    assert amp[0.5] < amp[0.0] / 3, amp
    assert err[0.5] < 0.5 * err[0.0], err


def test_bad_inputs_name_the_field():
    with pytest.raises(InputError, match="tikhonov: must be a finite number >= 0"):
        tfm.fttc_traction(np.zeros((4, 4)), np.zeros((4, 4)), 1.0, E, NU, tikhonov=-1)
    with pytest.raises(InputError, match="ux, uy: expected two 2-D arrays of one shape"):
        tfm.fttc_traction(np.zeros((4, 4)), np.zeros((4, 5)), 1.0, E, NU)


def test_y_up_arrays_need_the_y_up_flag():
    """optocell's maps have y towards row 0: with ``y_up=True`` the dipole's displacement matches
    the closed form in those coordinates; without it the shear coupling has the wrong sign."""
    n, pixel, s, d = 128, 0.5, 0.5, 4.0
    X, Y = _grid(n, pixel)
    Y = Y[::-1]  # y decreases with the row (y up)
    F = np.array([1.0, 3.0])  # mostly along +y: up
    g = lambda y0: np.exp(-(X**2 + (Y - y0) ** 2) / (2 * s * s)) / (2 * np.pi * s * s)
    tx, ty = F[0] * (g(d / 2) - g(-d / 2)), F[1] * (g(d / 2) - g(-d / 2))
    ax, ay = _boussinesq_point(F, X, Y, 0, d / 2, E, NU)
    bx, by = _boussinesq_point(-F, X, Y, 0, -d / 2, E, NU)
    ex, ey = ax + bx, ay + by
    ring = (np.hypot(X, Y) > 8) & (np.hypot(X, Y) < 20)
    err = lambda u: np.hypot(u[0] - ex, u[1] - ey)[ring].max() / np.hypot(ex, ey)[ring].max()
    assert err(tfm.forward_displacement(tx, ty, pixel, E, NU, y_up=True)) < 0.01
    assert err(tfm.forward_displacement(tx, ty, pixel, E, NU)) > 0.1  # image axes assumed: wrong here
    u = tfm.forward_displacement(tx, ty, pixel, E, NU, 20.0, pad=False, y_up=True)
    back = tfm.fttc_traction(*u, pixel, E, NU, 20.0, pad=False, y_up=True)
    assert np.hypot(back[0] - tx, back[1] - ty).max() < 1e-8 * np.abs(ty).max()


def test_thin_layer_in_real_space_is_local_shear():
    """A broad load (σ = 6 µm) on a 0.25-µm layer: u = T h/μ pointwise to 1 % of the peak
    (measured 0.3 %; 1.2 % for h = 0.5 µm: the error is O((kh)²)); the layer's k = 0 term is
    kept: a net force is fine on a bonded layer."""
    X, Y = _grid(128, 0.5)
    tx = np.exp(-(X**2 + Y**2) / (2 * 36.0))
    h = 0.25
    ux, uy = tfm.forward_displacement(tx, 0 * tx, 0.5, E, NU, h)
    mu = E / (2 * (1 + NU))
    assert np.abs(ux - tx * h / mu).max() < 0.01 * h / mu and np.abs(uy).max() < 0.01 * h / mu
