"""The layer model fitted to traction maps (issue 18, item 3).

What is fitted
--------------
The model traction of a pattern (:class:`~optocell.maps.model.MapModel`) is linear in the motor
stress coefficients β (σ_back; for ``aic:free`` σ and σ r; for ``tensor:free`` σ N) and
nonlinear in θ = (l_p, the resolution width w, the registration). For a fixed θ the best β
is a linear least-squares solve (variable projection: σ never enters the nonlinear search),
so ``scipy.optimize.least_squares`` searches θ only, from the best point of a coarse grid.

The TFM's finite resolution is part of the forward model:

* ``compare="traction"`` (default): the model traction is blurred by a Gaussian of standard
  deviation w [µm] (fitted, or given as ``resolution_um``) and compared with the measured
  traction in the fit region;
* ``compare="displacement"``: the model traction is mapped to the substrate displacement
  with :func:`optocell.tfm.forward_displacement` (finite-thickness layer on a rigid base,
  h_s → ∞ the half-space) and compared with the measured displacement; no regularisation in
  the loop; a constant displacement (drift, two more linear coefficients) is fitted too.
  ``resolution_um`` (if given) blurs the model displacement (the PIV window).

Stacks: every frame has its own β; θ (l_p, w, registration) is shared. The frames' linear
solves are one least-squares solve with many right-hand sides.

Errors: the covariance is s² κ (JᵀJ)⁻¹ over (β of every frame, θ), J the Jacobian of the
model values (θ by central differences), s² = RSS/(n - P). κ ≥ 1 is the residual's
correlation area in pixels (the sum of its normalised autocorrelation over the lags inside
the radius where it first drops below 0.05): TFM maps are smooth, so neighbouring pixels are
not independent data, and without κ the errors would be too small by about √κ.

l_p resolved or not: the profile of RSS over l_p (θ's other components re-optimised) gives
Δχ² = ΔRSS / (s² κ); the 95 % interval is where Δχ² ≤ 3.84. When it reaches an end of the
allowed l_p range, or the standard error exceeds half the value, the map does not resolve l_p
(for instance l_p below the resolution): ``lp_unresolved`` is set and a warning logged; the
value is then a bound, not a measurement.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, replace
from typing import Optional

import numpy as np

from .. import gridmaps as gm
from ..errors import InputError
from .model import MapModel, motor_mode, unit_tensors

log = logging.getLogger(__name__)

__all__ = ["MapFitSettings", "MapData", "MapFitResult", "fit_maps", "contractility_nN", "map_strain_energy_pJ"]

CHI2_95 = 3.841458820694124  #: 95 % quantile of χ²(1)


@dataclass(frozen=True)
class MapFitSettings:
    """Options of a map fit (lab units; see the module docstring)."""

    compare: str = "traction"
    motor: str = "isotropic"
    lp_um: Optional[float] = None  #: fixed l_p [µm]; None: fitted in lp_range_um
    lp_range_um: tuple = (1.0, 30.0)
    resolution_um: Optional[float] = None  #: Gaussian σ [µm]; None: fitted (traction compare)
    resolution_range_um: Optional[tuple] = None  #: default (0.2, 15) µm Gaussian, (0.5, 40) µm box
    kernel: str = "gaussian"  #: resolution kernel: gaussian (σ = resolution_um) or box (width, a PIV window)
    fit_offset: bool = False
    fit_rotation: bool = False
    E_s_kPa: float = 4.47
    nu_s: float = 0.5
    h_s_um: Optional[float] = 50.0  #: None or inf: half-space
    margin_um: float = 12.0  #: crop margin around the fit region [µm]

    def __post_init__(self):
        if self.compare not in ("traction", "displacement"):
            raise InputError(f"compare: must be traction or displacement, got {self.compare!r}")
        if self.kernel not in ("gaussian", "box"):
            raise InputError(f"map_kernel: must be gaussian or box, got {self.kernel!r}")
        if self.resolution_range_um is None:
            object.__setattr__(self, "resolution_range_um", (0.2, 15.0) if self.kernel == "gaussian" else (0.5, 40.0))
        lo, hi = (float(v) for v in self.lp_range_um)
        if not (0 < lo < hi):
            raise InputError(f"lp_range: needs 0 < lower < upper µm, got {self.lp_range_um!r}")
        if self.lp_um is not None and not (lo <= float(self.lp_um) <= hi):
            object.__setattr__(self, "lp_range_um", (min(lo, float(self.lp_um)), max(hi, float(self.lp_um))))

    @property
    def free(self) -> tuple:
        """Names of the free nonlinear parameters (besides the registration)."""
        out = () if self.lp_um is not None else ("lp_um",)
        if self.compare == "traction" and self.resolution_um is None:
            out += ("resolution_um",)
        return out


@dataclass(frozen=True, eq=False)
class MapData:
    """The measured maps to fit: ``values`` (n_frames, 2, ny, nx) — traction [kPa] or
    displacement [µm] (``compare``) — on ``grid``, NaN where missing; ``region`` (ny, nx) the
    fit region; ``mask`` the cell mask (for the tension average and the figure)."""

    values: np.ndarray
    grid: gm.Grid
    region: np.ndarray
    mask: Optional[np.ndarray] = None
    times_s: Optional[np.ndarray] = None

    def __post_init__(self):
        v = np.asarray(self.values, float)
        if v.ndim == 3:
            v = v[None]
        if self.grid.dy > 0:
            raise InputError("maps: the grid runs y up (row 0 on top, dy < 0), got dy > 0")
        if v.ndim != 4 or v.shape[1] != 2 or v.shape[2:] != self.grid.shape:
            raise InputError(f"maps: expected (n_frames, 2, {self.grid.ny}, {self.grid.nx}) values, got {v.shape}")
        region = np.asarray(self.region, bool) & np.all(np.isfinite(v), axis=(0, 1))
        if region.sum() < 8:
            raise InputError("fit_region: fewer than 8 pixels with data inside the fit region")
        object.__setattr__(self, "values", v)
        object.__setattr__(self, "region", region)

    @property
    def n_frames(self) -> int:
        return self.values.shape[0]


@dataclass(frozen=True, eq=False)
class MapFitResult:
    settings: MapFitSettings
    params: dict  #: reported parameter → value (frame 0 / shared)
    errors: dict  #: reported parameter → standard error
    correlation: tuple  #: (names, matrix) of the reported parameters of frame 0 and θ
    statistics: dict
    lp_profile: dict
    registration: gm.Registration
    frames: dict  #: per-frame arrays: sigma_back_kPa, its error, β
    model_values: np.ndarray  #: (n_frames, 2, ny, nx) the compared model quantity (full grid)
    model_traction: np.ndarray  #: (n_frames, 2, ny, nx) the model traction, not blurred [kPa]
    residual: np.ndarray  #: data - model, NaN outside the fit region
    quantities: dict  #: model U_s, F_tot, contractility, mean tension (frame 0)
    warnings: tuple = ()


# -- the problem -------------------------------------------------------------------------------


class _Problem:
    """Crop, data vector and design matrices G(θ) of one fit."""

    def __init__(self, data: MapData, model_factory, registration: gm.Registration, settings: MapFitSettings):
        self.data, self.settings = data, settings
        self.rows, self.cols = _crop(data, settings.margin_um)
        g = data.grid
        r0, c0 = self.rows.start, self.cols.start
        self.grid = gm.Grid(g.x0 + c0 * g.dx, g.dx, self.cols.stop - c0, g.y0 + r0 * g.dy, g.dy, self.rows.stop - r0)
        self.model: MapModel = model_factory(self.grid, registration)
        self.region = data.region[self.rows, self.cols]
        vals = data.values[:, :, self.rows, self.cols][:, :, self.region]  # (n_f, 2, n_reg)
        self.D = vals.reshape(data.n_frames, -1).T  # (n_vals, n_f)
        self.n_drift = 2 if settings.compare == "displacement" else 0
        self.n_evals = 0

    @property
    def k(self) -> int:
        return self.model.k

    def set_registration(self, reg: gm.Registration) -> None:
        self.model.set_registration(reg)

    def maps(self, lp: float, w: float) -> np.ndarray:
        """(k, 2, ny, nx) compared model quantity per unit coefficient on the crop grid."""
        self.n_evals += 1
        m = self.model.unit_maps(lp)
        if self.settings.compare == "displacement":
            m = np.stack([np.stack(_forward(mk[0], mk[1], self.grid.dx, self.settings)) for mk in m])
        return blur(m, w, self.grid.dx, self.settings.kernel)

    def design(self, lp: float, w: float) -> np.ndarray:
        m = self.maps(lp, w)[:, :, self.region]  # (k, 2, n_reg)
        G = m.reshape(self.k, -1).T
        if self.n_drift:
            n = self.region.sum()
            drift = np.zeros((2 * n, 2))
            drift[:n, 0], drift[n:, 1] = 1.0, 1.0
            G = np.hstack([G, drift])
        return G

    def solve(self, G: np.ndarray):
        """(β, residual) of the linear least squares G β = D for every frame (one thin QR)."""
        Q, Rg = np.linalg.qr(G)
        QtD = Q.T @ self.D
        beta = np.linalg.lstsq(Rg, QtD, rcond=None)[0]  # k × k: rank-safe
        return beta, self.D - G @ beta

    def rss(self, G: np.ndarray) -> float:
        """Σ residual² of :meth:`solve` without forming the residual: ‖D‖² - ‖Qᵀ D‖²."""
        Q, _ = np.linalg.qr(G)
        QtD = Q.T @ self.D
        if not hasattr(self, "_DD"):
            self._DD = float(np.sum(self.D**2))
        return max(self._DD - float(np.sum(QtD**2)), 0.0)


def blur(maps: np.ndarray, width_um: float, pixel_um: float, kernel: str = "gaussian") -> np.ndarray:
    """``maps`` (..., ny, nx) convolved with the resolution kernel, zero outside (padded FFT):
    a Gaussian of standard deviation ``width_um`` (transfer exp(-2π² f² w²)) or a box of side
    ``width_um`` (a PIV interrogation window: transfer sinc(f_x w) sinc(f_y w))."""
    import scipy.fft

    if width_um <= 0.02 * pixel_um:
        return maps
    ny, nx = maps.shape[-2:]
    pad = int(math.ceil((4.0 if kernel == "gaussian" else 0.6) * width_um / pixel_um)) + 1
    shape = (scipy.fft.next_fast_len(ny + pad, real=True), scipy.fft.next_fast_len(nx + pad, real=True))
    fy = scipy.fft.fftfreq(shape[0], d=pixel_um)[:, None]
    fx = scipy.fft.rfftfreq(shape[1], d=pixel_um)[None, :]
    if kernel == "gaussian":
        H = np.exp(-2.0 * math.pi**2 * width_um**2 * (fx**2 + fy**2))
    else:
        H = np.sinc(fx * width_um) * np.sinc(fy * width_um)
    F = scipy.fft.rfft2(maps, s=shape, axes=(-2, -1))
    return scipy.fft.irfft2(F * H, s=shape, axes=(-2, -1))[..., :ny, :nx]


def _forward(tx, ty, pixel_um, s: MapFitSettings):
    """Substrate displacement of a traction map in the maps' axes (y up, row 0 on top)."""
    from .modelmaps import forward_y_up

    return forward_y_up(tx, ty, pixel_um, s.E_s_kPa, s.nu_s, s.h_s_um)


def _crop(data: MapData, margin_um: float):
    keep = data.region | (data.mask if data.mask is not None else False)
    rr, cc = np.nonzero(keep)
    m = int(math.ceil(margin_um / data.grid.dx))
    ny, nx = data.grid.shape
    return slice(max(rr.min() - m, 0), min(rr.max() + m + 1, ny)), slice(max(cc.min() - m, 0), min(cc.max() + m + 1, nx))


# -- θ search ------------------------------------------------------------------------------------


def _theta_values(prob: _Problem, x: np.ndarray) -> tuple:
    s = prob.settings
    it = iter(np.exp(x))
    lp = next(it) if "lp_um" in s.free else float(s.lp_um)
    w = (next(it) if "resolution_um" in s.free else float(s.resolution_um or 0.0))
    return lp, w


def _bounds(s: MapFitSettings) -> tuple:
    lo, hi = [], []
    if "lp_um" in s.free:
        lo.append(math.log(s.lp_range_um[0]))
        hi.append(math.log(s.lp_range_um[1]))
    if "resolution_um" in s.free:
        lo.append(math.log(s.resolution_range_um[0]))
        hi.append(math.log(s.resolution_range_um[1]))
    return np.array(lo), np.array(hi)


def _rss(prob: _Problem, lp: float, w: float) -> float:
    return prob.rss(prob.design(lp, w))


def _fit_theta(prob: _Problem) -> tuple:
    """(lp, w) minimising the RSS: a coarse grid, then least_squares in log space."""
    from scipy.optimize import least_squares

    s = prob.settings
    lo, hi = _bounds(s)
    if lo.size == 0:
        return _theta_values(prob, np.zeros(0))
    axes = [np.linspace(a, b, 10 if i == 0 and "lp_um" in s.free else 6) for i, (a, b) in enumerate(zip(lo, hi))]
    grid = np.array(np.meshgrid(*axes, indexing="ij")).reshape(len(axes), -1).T
    scores = [_rss(prob, *_theta_values(prob, x)) for x in grid]
    x0 = grid[int(np.argmin(scores))]

    def fun(x):
        _, R = prob.solve(prob.design(*_theta_values(prob, x)))
        return R.ravel()

    res = least_squares(fun, x0, bounds=(lo - 1e-12, hi + 1e-12), diff_step=1e-4, xtol=1e-8, ftol=1e-10, max_nfev=200)
    return _theta_values(prob, res.x)


def correlation_shift(reference: np.ndarray, moving: np.ndarray) -> np.ndarray:
    """(rows, cols) shift that moves ``moving`` onto ``reference``: the peak of their zero-padded
    cross-correlation (scipy.fft), refined by a parabola through the peak and its neighbours."""
    import scipy.fft

    shape = tuple(scipy.fft.next_fast_len(2 * n) for n in reference.shape)
    c = scipy.fft.irfft2(scipy.fft.rfft2(reference, s=shape) * np.conj(scipy.fft.rfft2(moving, s=shape)), s=shape)
    peak = np.unravel_index(int(np.argmax(c)), c.shape)
    out = []
    for ax, n in enumerate(shape):
        i = peak[ax]
        idx = [list(peak), list(peak), list(peak)]
        idx[0][ax], idx[2][ax] = (i - 1) % n, (i + 1) % n
        a, b, d = (c[tuple(j)] for j in idx)
        den = a - 2 * b + d
        frac = 0.5 * (a - d) / den if den < 0 else 0.0
        out.append(((i + n // 2) % n - n // 2) + frac)
    return np.array(out)


def _fit_offset(prob: _Problem, reg: gm.Registration, max_iter: int = 6) -> tuple:
    """Registration offset by cross-correlating measured and model magnitude maps (subpixel:
    :func:`correlation_shift`), re-fitting θ after every move."""
    lp, w = _fit_theta(prob)
    data = np.nanmean(prob.data.values[:, :, prob.rows, prob.cols], axis=0)
    data = np.nan_to_num(np.hypot(data[0], data[1]))
    for _ in range(max_iter):
        beta, _ = prob.solve(prob.design(lp, w))
        m = np.einsum("k,kaij->aij", beta[: prob.k].mean(axis=1), prob.maps(lp, w))
        shift = correlation_shift(data, np.hypot(m[0], m[1]))
        dx, dy = shift[1] * prob.grid.dx, shift[0] * prob.grid.dy
        reg = gm.Registration((reg.offset_um[0] + dx, reg.offset_um[1] + dy), reg.rotation_deg)
        prob.set_registration(reg)
        lp, w = _fit_theta(prob)
        if math.hypot(*shift) < 0.02:
            break
    return reg, lp, w


def _fit_rotation(prob: _Problem, reg: gm.Registration) -> tuple:
    """Rotation by a 15° scan over a full turn and a bounded refinement (θ re-fitted at each)."""
    from scipy.optimize import minimize_scalar

    def score(angle):
        prob.set_registration(gm.Registration(reg.offset_um, float(angle)))
        return _rss(prob, *_fit_theta(prob))

    scan = np.arange(-180.0, 180.0, 15.0)
    best = float(scan[int(np.argmin([score(a) for a in scan]))])
    res = minimize_scalar(score, bounds=(best - 15.0, best + 15.0), method="bounded", options={"xatol": 0.2})
    reg = gm.Registration(reg.offset_um, float(((res.x + 180.0) % 360.0) - 180.0))
    prob.set_registration(reg)
    return reg


# -- statistics -------------------------------------------------------------------------------


def correlation_factor(prob: _Problem, R: np.ndarray, max_px: int = 15) -> float:
    """κ: the residual's correlation area in pixels (module docstring), ≥ 1."""
    import scipy.fft

    n = int(prob.region.sum())
    ny, nx = prob.region.shape
    shape = tuple(scipy.fft.next_fast_len(2 * s) for s in (ny, nx))
    ind = np.fft.fft2(prob.region.astype(float), s=shape)
    count = np.fft.ifft2(ind * np.conj(ind)).real
    acf = np.zeros(shape)
    var = 0.0
    for f in range(R.shape[1]):
        for c in range(2):
            img = np.zeros((ny, nx))
            img[prob.region] = R[c * n:(c + 1) * n, f]
            F = np.fft.fft2(img, s=shape)
            acf += np.fft.ifft2(F * np.conj(F)).real
            var += float(np.sum(img**2))
    if var <= 0:
        return 1.0
    rho = np.where(count > 0.5, acf / np.maximum(count, 1.0), 0.0) / (var / max(n * 2 * R.shape[1], 1))
    ky = np.fft.fftfreq(shape[0]) * shape[0]
    kx = np.fft.fftfreq(shape[1]) * shape[1]
    rad = np.hypot(*np.meshgrid(ky, kx, indexing="ij"))
    radius = max_px
    for r in range(1, max_px + 1):
        ring = (rad >= r - 0.5) & (rad < r + 0.5) & (count > 0.5)
        if ring.any() and rho[ring].mean() < 0.05:
            radius = r
            break
    return float(max(1.0, np.sum(rho[(rad <= radius) & (count > 0.5)])))


def _dG(prob: _Problem, lp: float, w: float, reg: gm.Registration, names: tuple) -> list:
    """∂G/∂θ_j by central differences (θ in lab units), registration included."""
    out = []
    for name in names:
        if name in ("lp_um", "resolution_um"):
            v = lp if name == "lp_um" else w
            h = 1e-4 * v
            a = (lp + h, w) if name == "lp_um" else (lp, w + h)
            b = (lp - h, w) if name == "lp_um" else (lp, w - h)
            out.append((prob.design(*a) - prob.design(*b)) / (2 * h))
        else:
            h = 0.25 * prob.grid.dx
            i = 0 if name == "offset_x_um" else 1
            d = np.zeros(2)
            d[i] = h
            prob.set_registration(gm.Registration(tuple(np.add(reg.offset_um, d)), reg.rotation_deg))
            a = prob.design(lp, w)
            prob.set_registration(gm.Registration(tuple(np.subtract(reg.offset_um, d)), reg.rotation_deg))
            b = prob.design(lp, w)
            prob.set_registration(reg)
            out.append((a - b) / (2 * h))
    return out


def _covariance(prob: _Problem, G, beta, R, dGs, kappa: float) -> tuple:
    """Covariance of (β of every frame (frame-major), θ) = s² κ (JᵀJ)⁻¹, assembled blockwise."""
    nb, nf = beta.shape
    nt = len(dGs)
    P = nb * nf + nt
    N = np.zeros((P, P))
    GtG = G.T @ G
    for f in range(nf):
        N[f * nb:(f + 1) * nb, f * nb:(f + 1) * nb] = GtG
    Jt = [np.stack([dG @ beta[:, f] for dG in dGs], axis=1) for f in range(nf)] if nt else []
    for f in range(nf if nt else 0):
        cross = G.T @ Jt[f]
        N[f * nb:(f + 1) * nb, nb * nf:] = cross
        N[nb * nf:, f * nb:(f + 1) * nb] = cross.T
        N[nb * nf:, nb * nf:] += Jt[f].T @ Jt[f]
    n = R.size
    dof = max(n - P, 1)
    s2 = float(np.sum(R**2)) / dof
    cov = s2 * kappa * np.linalg.pinv(N, rcond=1e-13)
    return cov, s2


def _reported(mode: str, b: np.ndarray) -> tuple:
    """(names, values, Jacobian d values / d β) of one frame's motor coefficients."""
    if mode == "aic:free":
        s = b[0] + b[1]
        A = (b[0] - b[1]) / s if s != 0 else 0.0
        return ("sigma_back_kPa", "anisotropy_A"), np.array([b[0], A]), np.array([[1.0, 0.0], [2 * b[1] / s**2, -2 * b[0] / s**2]])
    if mode == "tensor:free":
        T = np.array([[b[0], b[2]], [b[2], b[1]]])
        ev, V = np.linalg.eigh(T)
        v = V[:, -1]
        names = ("sigma_back_kPa", "stress_xx_kPa", "stress_yy_kPa", "stress_xy_kPa")
        J = np.vstack([[v[0] ** 2, v[1] ** 2, 2 * v[0] * v[1]], np.eye(3)])
        return names, np.array([ev[-1], b[0], b[1], b[2]]), J
    return ("sigma_back_kPa",), np.array([b[0]]), np.eye(1)


def _parameter_table(prob, beta, cov, theta_names, theta_vals, mode) -> tuple:
    """Reported parameters of frame 0 (+ θ): names, values, covariance; and per-frame σ ± err."""
    nb, nf = beta.shape
    k = prob.k
    sig, sig_err = np.zeros(nf), np.zeros(nf)
    for f in range(nf):
        names, vals, J = _reported(mode, beta[:k, f])
        c = cov[f * nb:f * nb + k, f * nb:f * nb + k]
        sig[f], sig_err[f] = vals[0], math.sqrt(max(float(J[0] @ c @ J[0]), 0.0))
    names, vals, J = _reported(mode, beta[:k, 0])
    nt = len(theta_names)
    idx = list(range(k)) + [nb * nf + j for j in range(nt)]
    T = np.zeros((len(names) + nt, k + nt))
    T[: len(names), :k] = J
    T[len(names):, k:] = np.eye(nt)
    C = T @ cov[np.ix_(idx, idx)] @ T.T
    return names + tuple(theta_names), np.concatenate([vals, theta_vals]), C, sig, sig_err


def _crossings(x: np.ndarray, d: np.ndarray, i0: int) -> tuple:
    """The interval around x[i0] where the profile d stays ≤ χ²₉₅ (linear interpolation of the
    crossings; an end of x if it never crosses)."""
    ends = []
    for step in (-1, 1):
        i = i0
        while 0 <= i + step < len(x) and d[i + step] <= CHI2_95:
            i += step
        j = i + step
        if 0 <= j < len(x):
            t = (CHI2_95 - d[i]) / (d[j] - d[i])
            ends.append(x[i] + t * (x[j] - x[i]))
        else:
            ends.append(x[i])
    return ends[0], ends[1]


def _lp_profile(prob: _Problem, lp_best: float, w_best: float, rss_best: float, scale: float) -> dict:
    """Δχ²(l_p) with the resolution width re-optimised, on 10 log-spaced l_p of the range and 6
    around the best one."""
    from scipy.optimize import minimize_scalar

    s = prob.settings
    lo, hi = s.lp_range_um
    near = lp_best * np.array([0.7, 0.85, 0.93, 1.07, 1.15, 1.4])
    lps = np.unique(np.concatenate([np.geomspace(lo, hi, 10), near[(near > lo) & (near < hi)], [lp_best]]))
    out = []
    for lp in lps:
        if "resolution_um" in s.free:
            wlo, whi = (math.log(v) for v in s.resolution_range_um)
            r = minimize_scalar(lambda x: _rss(prob, lp, math.exp(x)), bounds=(wlo, whi), method="bounded",
                                options={"xatol": 1e-2})
            out.append(min(float(r.fun), _rss(prob, lp, w_best)))
        else:
            out.append(_rss(prob, lp, w_best))
    d = (np.array(out) - min(rss_best, min(out))) / scale
    inside = d <= CHI2_95
    ci = _crossings(np.log(lps), d, int(np.argmin(d)))
    return {"lp_um": lps.tolist(), "delta_chi2": d.tolist(), "lp_ci95_um": [float(np.exp(ci[0])), float(np.exp(ci[1]))],
            "at_lower_bound": bool(inside[0]), "at_upper_bound": bool(inside[-1])}


# -- model quantities ----------------------------------------------------------------------------


def contractility_nN(tx, ty, pixel_um: float, mask=None) -> float:
    """pyTFM's contractility [nN] of a map in the maps' axes (y up): :func:`optocell.maps.measure.contractility_pytfm`
    (which takes image axes, so ty is negated)."""
    from .measure import contractility_pytfm

    m = np.ones(np.shape(tx), bool) if mask is None else np.asarray(mask, bool)
    return float(contractility_pytfm(np.asarray(tx), -np.asarray(ty), m, pixel_um)[0])


def map_strain_energy_pJ(tx, ty, ux, uy, pixel_um: float, mask=None) -> float:
    """½ Σ T·u dA over ``mask`` (all pixels if None) [pJ] (kPa · µm · µm² = fJ)."""
    m = 1.0 if mask is None else np.asarray(mask, float)
    e = 0.5 * np.nansum(m * (np.asarray(tx) * ux + np.asarray(ty) * uy)) * float(pixel_um) ** 2
    return float(e) / 1000.0


def _quantities(prob: _Problem, lp: float, b: np.ndarray, tensors: np.ndarray) -> dict:
    from .. import observables as obs
    from ..params import Substrate

    model, s = prob.model, prob.settings
    system = model.system
    k = prob.k
    u = model.unit_nodal(lp) @ b[:k]
    Y = float(gm.y_of_lp(system.model.cell, lp))
    sub = system.model.substrate
    h_s = s.h_s_um if s.h_s_um is not None and math.isfinite(float(s.h_s_um)) else 1e12
    Y_s = Substrate(s.E_s_kPa, s.nu_s, h_s, sub.L_c).Y_s
    lam, mu = system.lame
    el = obs.stress_per_element(system.ops, lam, mu, u, 0.0)
    active = system.tension_per_kPa * np.einsum("k,kab->ab", b[:k], tensors)
    areas = system.mesh.areas
    normal = 0.5 * (el[:, 0, 0] + el[:, 1, 1]) + 0.5 * float(np.trace(active))
    T = np.einsum("k,kaij->aij", b[:k], model.unit_maps(lp))
    ux, uy = _forward(T[0], T[1], prob.grid.dx, s)
    return {
        "strain_energy_pJ": map_strain_energy_pJ(T[0], T[1], ux, uy, prob.grid.dx),
        "strain_energy_eq9_pJ": float(obs.strain_energy_pJ(system.ops, Y**2 / Y_s, u)),
        "total_force_nN": float(obs.total_force_nN(system.ops, Y, u)),
        "contractility_nN": contractility_nN(T[0], T[1], prob.grid.dx),
        "mean_normal_tension_mN_per_m": float(np.sum(normal * areas) / areas.sum()),
        "L_c_um": float(sub.L_c),
    }


def _embed(prob: _Problem, crop_maps: np.ndarray) -> np.ndarray:
    """(n_f, 2, ny_crop, nx_crop) → (n_f, 2, ny, nx), zero outside the crop."""
    out = np.zeros(crop_maps.shape[:2] + prob.data.grid.shape)
    out[:, :, prob.rows, prob.cols] = crop_maps
    return out


def _statistics(prob: _Problem, G, beta, R, kappa, n_params) -> dict:
    D = prob.D
    n = D.size
    rss = float(np.sum(R**2))
    half = D.shape[0] // 2

    def r2(d, r):
        tss = float(np.sum((d - d.mean(axis=0)) ** 2))
        return 1.0 - float(np.sum(r**2)) / tss if tss > 0 else 0.0

    unit = "kPa" if prob.settings.compare == "traction" else "um"
    return {"n_values": int(n), "n_parameters": int(n_params), "rss": rss, f"rms_residual_{unit}": math.sqrt(rss / n),
            "r_squared": r2(D, R), "r_squared_x": r2(D[:half], R[:half]), "r_squared_y": r2(D[half:], R[half:]),
            "aic": n * math.log(max(rss, 1e-300) / n) + 2 * n_params,
            "residual_correlation_area_px": kappa, "n_model_evaluations": prob.n_evals}


# -- the fit -------------------------------------------------------------------------------------


def _lp_resolution(prob: _Problem, lp: float, w: float, rss: float, scale: float, errors: dict) -> tuple:
    """(profile with ``lp_unresolved``, warnings) when l_p is fitted (module docstring)."""
    s = prob.settings
    if "lp_um" not in s.free:
        return {}, []
    profile = _lp_profile(prob, lp, w, rss, scale)
    unresolved = profile["at_lower_bound"] or profile["at_upper_bound"] or errors["lp_um"] > 0.5 * lp
    profile["lp_unresolved"] = bool(unresolved)
    if not unresolved:
        return profile, []
    msg = (f"the map does not resolve l_p: 95 % interval {profile['lp_ci95_um'][0]:.3g}-"
           f"{profile['lp_ci95_um'][1]:.3g} µm reaches the `lp_range` {s.lp_range_um[0]:g}-"
           f"{s.lp_range_um[1]:g} µm (or its error exceeds half its value): l_p = {lp:.3g} µm is a bound, "
           f"not a measurement (l_p below the resolution w = {w:.3g} µm?)")
    log.warning(msg)
    return profile, [msg]


def fit_maps(data: MapData, system, settings: MapFitSettings = MapFitSettings(),
             registration: Optional[gm.Registration] = None) -> MapFitResult:
    """Fit the layer model of ``system`` (its pattern, cell and mesh) to the maps ``data``.

    ``system`` is built with the motor ``settings.motor`` for a fixed motor spec (any
    :func:`~optocell.motor.motor_field` spec) and with any motor for ``isotropic``,
    ``aic:free`` and ``tensor:free`` (their loads are the unit tensors). ``registration``
    places the pattern in the map frame (default: identity, a pattern traced from the mask).

    Examples
    --------
    See ``examples/map_fit_synthetic.py`` and docs/maps.md.
    """
    s = settings
    mode = motor_mode(s.motor)
    reg = registration or gm.Registration()
    prob = _Problem(data, lambda grid, r: MapModel(system, grid, r, mode, s.lp_range_um), reg, s)
    if s.fit_rotation:  # offset (at the start angle), the angle at that offset, then the offset again
        if s.fit_offset:
            reg, lp, w = _fit_offset(prob, reg)
        reg = _fit_rotation(prob, reg)
    if s.fit_offset:
        reg, lp, w = _fit_offset(prob, reg)
    else:
        lp, w = _fit_theta(prob)
    G = prob.design(lp, w)
    beta, R = prob.solve(G)
    kappa = correlation_factor(prob, R)
    theta_names = s.free + (("offset_x_um", "offset_y_um") if s.fit_offset else ())
    theta_vals = np.array([{"lp_um": lp, "resolution_um": w}.get(n, 0.0) for n in theta_names])
    for i, n in enumerate(theta_names):
        if n.startswith("offset"):
            theta_vals[i] = reg.offset_um[0 if n.endswith("x_um") else 1]
    cov, s2 = _covariance(prob, G, beta, R, _dG(prob, lp, w, reg, theta_names), kappa)
    names, vals, C, sig, sig_err = _parameter_table(prob, beta, cov, theta_names, theta_vals, mode)
    err = np.sqrt(np.clip(np.diag(C), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = np.nan_to_num(C / np.outer(err, err))
    params = dict(zip(names, vals.tolist()))
    errors = dict(zip(names, err.tolist()))
    profile, warnings = _lp_resolution(prob, lp, w, float(np.sum(R**2)), s2 * kappa, errors)
    stats = _statistics(prob, G, beta, R, kappa, cov.shape[0])
    crop_model = np.einsum("kf,kaij->faij", beta[: prob.k], prob.maps(lp, w))
    if prob.n_drift:
        crop_model = crop_model + beta[prob.k:].T[:, :, None, None]
    crop_T = np.einsum("kf,kaij->faij", beta[: prob.k], prob.model.unit_maps(lp))
    model_values = _embed(prob, crop_model)
    resid = np.where(data.region[None, None], data.values - model_values, np.nan)
    quantities = _quantities(prob, lp, beta[:, 0], unit_tensors(mode, system))
    frames = {"sigma_back_kPa": sig, "sigma_back_kPa_err": sig_err, "beta": beta[: prob.k].T}
    return MapFitResult(s, params, errors, (names, corr), stats, profile, reg, frames, model_values,
                        _embed(prob, crop_T), resid, quantities, tuple(warnings))


def summary(result: MapFitResult) -> dict:
    """The keys of ``map_fit.json`` (units in the names; see docs/maps.md)."""
    p, e, s = result.params, result.errors, result.settings
    lp = p.get("lp_um", s.lp_um)
    out = {
        "sigma_back_kPa": p["sigma_back_kPa"], "sigma_back_kPa_err": e["sigma_back_kPa"],
        "lp_um": float(lp), "lp_um_err": e.get("lp_um", 0.0), "lp_fitted": "lp_um" in p,
        "lp_unresolved": bool(result.lp_profile.get("lp_unresolved", False)),
        "resolution_um": p.get("resolution_um", s.resolution_um), "resolution_um_err": e.get("resolution_um"),
        "offset_um": list(result.registration.offset_um), "rotation_deg": result.registration.rotation_deg,
        "compare": s.compare, "motor": s.motor,
    }
    for name in ("anisotropy_A", "stress_xx_kPa", "stress_yy_kPa", "stress_xy_kPa"):
        if name in p:
            out[name], out[f"{name}_err"] = p[name], e[name]
    out.update({k: v for k, v in result.statistics.items()})
    out.update(result.quantities)
    out["parameters"] = {n: {"value": p[n], "error": e[n]} for n in p}
    names, corr = result.correlation
    out["correlation"] = {"names": list(names), "matrix": np.round(corr, 6).tolist()}
    if result.lp_profile:
        out["lp_ci95_um"] = result.lp_profile["lp_ci95_um"]
        out["lp_profile"] = {"lp_um": result.lp_profile["lp_um"], "delta_chi2": result.lp_profile["delta_chi2"]}
    out["n_frames"] = int(result.frames["sigma_back_kPa"].size)
    out["warnings"] = list(result.warnings)
    return out
