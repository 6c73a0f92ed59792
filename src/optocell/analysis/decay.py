"""Substrate-displacement decay around the cell edge (Fig. S1a-b).

Pipeline: a displacement field on a regular grid (:class:`DisplacementGrid`) and a cell
outline (:class:`Outline`: a named pattern, a polygon or a mask image) give the binned
profile of |u| against the *signed distance from the cell edge* (:func:`decay_profile`).
Three decay measures can be read off it and compared in one table
(:func:`analyze_decay` / :func:`measures_table`):

``half_max_um``
    distance, inwards from the profile maximum (which sits at the edge for a contracting
    cell), at which the profile first falls to half of that maximum (linear interpolation
    between bin centres; Fig. 1c). For a pure exponential it equals λ ln 2.
``decay_length_um``
    length λ of the exponential ``|u| = A exp(-d/λ)`` least-squares fitted to the bins
    *inside* the cell from the profile maximum inwards (Fig. S1a, the theoretical 1-D
    decay of Eq. 5). The same fit to the bins *outside* (from the maximum outwards) is
    reported as ``decay_length_out_um`` (purely phenomenological: outside the cell the
    model has no displacement, the substrate decay is elastic).
``model_lp_um``
    penetration length l_p of a model profile fitted with a free amplitude
    (:func:`fit_model_lp`). For a disc of radius r0 the default model is the analytic
    isotropic disc, Eq. 10: ``u_r(r) ∝ I1(r/l_p)``, r = r0 - d. The model displacement is
    the cell-layer displacement, proportional to the substrate one (T = Y u = Y_s u_s), so
    only the shape is fitted, and **only on the bins inside the cell** (d ≥ 0): outside the
    cell the model has no displacement.

Sign convention: ``distance_um > 0`` inside the cell (towards its centre), ``< 0`` outside.
Units: µm throughout.
"""

from __future__ import annotations

import csv
import logging
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from ..errors import InputError

__all__ = ["GRID_COLUMNS", "DisplacementGrid", "grid_from_points", "read_displacement", "Outline", "disc_outline",
           "polygon_outline", "read_polygon", "mask_outline", "pattern_outline", "DecayProfile", "decay_profile",
           "half_max_distance", "disc_model_profile", "fit_model_lp", "DecayResult", "analyze_decay", "measures_table"]

log = logging.getLogger(__name__)

GRID_COLUMNS = ("x_um", "y_um", "ux_um", "uy_um")


# ------------------------------------------------------------------------ the field


@dataclass
class DisplacementGrid:
    """Displacement on a regular grid: ``x_um`` (nx,), ``y_um`` (ny,), ``ux_um``/``uy_um`` (ny, nx).

    NaN entries (e.g. holes of a PIV field) are allowed and ignored.
    """

    x_um: np.ndarray
    y_um: np.ndarray
    ux_um: np.ndarray
    uy_um: np.ndarray

    @property
    def spacing_um(self) -> float:
        return float(min(np.min(np.diff(self.x_um)), np.min(np.diff(self.y_um))))

    @property
    def magnitude_um(self) -> np.ndarray:
        return np.hypot(self.ux_um, self.uy_um)

    def points(self):
        """(X, Y) arrays of shape (ny, nx)."""
        return np.meshgrid(self.x_um, self.y_um)


def _regular_axis(values: np.ndarray, name: str, source: str) -> np.ndarray:
    u = np.unique(values)
    if len(u) < 2:
        raise InputError(f"{source}: grid is not regular ({name} takes fewer than 2 distinct values)")
    d = np.diff(u)
    if np.max(np.abs(d - d.mean())) > 1e-6 * max(abs(d.mean()), 1e-12) + 1e-9:
        raise InputError(f"{source}: grid is not regular ({name} spacing varies from {d.min():g} to {d.max():g} µm)")
    return u


def grid_from_points(x, y, ux, uy, source: str = "displacement") -> DisplacementGrid:
    """Build a :class:`DisplacementGrid` from scattered columns that must form a full regular grid."""
    x, y, ux, uy = (np.asarray(a, dtype=np.float64).ravel() for a in (x, y, ux, uy))
    if not (len(x) == len(y) == len(ux) == len(uy)):
        raise InputError(f"{source}: columns x_um, y_um, ux_um, uy_um must have equal length")
    if len(x) < 4:
        raise InputError(f"{source}: need at least a 2x2 grid of points, got {len(x)}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise InputError(f"{source}: x_um and y_um must be finite numbers")
    xs = _regular_axis(x, "x_um", source)
    ys = _regular_axis(y, "y_um", source)
    if len(xs) * len(ys) != len(x):
        raise InputError(f"{source}: grid is not regular ({len(x)} points but {len(xs)} x values × {len(ys)} y values)")
    dx = xs[1] - xs[0]
    dy = ys[1] - ys[0]
    j = np.rint((x - xs[0]) / dx).astype(int)
    i = np.rint((y - ys[0]) / dy).astype(int)
    flat = i * len(xs) + j
    if len(np.unique(flat)) != len(flat):
        raise InputError(f"{source}: grid is not regular (duplicate grid points)")
    UX = np.full((len(ys), len(xs)), np.nan)
    UY = np.full_like(UX, np.nan)
    UX[i, j] = ux
    UY[i, j] = uy
    return DisplacementGrid(xs, ys, UX, UY)


def read_displacement(path: str | os.PathLike) -> DisplacementGrid:
    """Read a displacement field.

    * CSV with header columns ``x_um, y_um, ux_um, uy_um`` (any order, extra columns ignored);
    * NPY: an (N, 4) array with columns in that order;
    * NPZ: arrays named ``x_um, y_um, ux_um, uy_um``, either all flat of length N, or
      ``x_um`` (nx,), ``y_um`` (ny,) axes with ``ux_um``/``uy_um`` of shape (ny, nx), or all
      four (ny, nx) meshgrids.
    """
    path = Path(path)
    src = str(path)
    if not path.is_file():
        raise InputError(f"displacement: file {src!r} {'is not a regular file' if path.exists() else 'does not exist'}")
    if not os.access(path, os.R_OK):
        raise InputError(f"displacement: cannot read {src!r} (permission denied)")
    suffix = path.suffix.lower()
    try:
        if suffix == ".csv":
            with open(path, newline="", encoding="utf-8-sig") as fh:
                reader = csv.reader(fh)
                header = [h.strip() for h in next(reader, [])]
                missing = [c for c in GRID_COLUMNS if c not in header]
                if missing:
                    raise InputError(f"{src}: missing column(s) {', '.join(missing)}; required: {', '.join(GRID_COLUMNS)}")
                idx = [header.index(c) for c in GRID_COLUMNS]
                rows = []
                for k, row in enumerate(reader, start=2):
                    if not row or all(not s.strip() for s in row):
                        continue
                    try:
                        rows.append([float(row[i]) for i in idx])
                    except (ValueError, IndexError):
                        raise InputError(f"{src}: line {k}: expected numbers in columns {', '.join(GRID_COLUMNS)}") from None
            if not rows:
                raise InputError(f"{src}: no data rows")
            a = np.asarray(rows)
            return grid_from_points(a[:, 0], a[:, 1], a[:, 2], a[:, 3], src)
        if suffix == ".npy":
            a = np.load(path, allow_pickle=False)
            if a.ndim != 2 or a.shape[1] != 4:
                raise InputError(f"{src}: NPY must hold an (N, 4) array with columns x_um, y_um, ux_um, uy_um, got shape {a.shape}")
            return grid_from_points(a[:, 0], a[:, 1], a[:, 2], a[:, 3], src)
        if suffix == ".npz":
            with np.load(path, allow_pickle=False) as z:
                missing = [c for c in GRID_COLUMNS if c not in z.files]
                if missing:
                    raise InputError(f"{src}: missing array(s) {', '.join(missing)}; required: {', '.join(GRID_COLUMNS)}")
                x, y, ux, uy = (np.asarray(z[c], float) for c in GRID_COLUMNS)
            if x.ndim == 1 and y.ndim == 1 and ux.ndim == 2:
                if ux.shape != (len(y), len(x)) or uy.shape != ux.shape:
                    raise InputError(f"{src}: ux_um/uy_um must have shape (len(y_um), len(x_um)) = ({len(y)}, {len(x)}), got {ux.shape}, {uy.shape}")
                x, y = np.meshgrid(x, y)
            elif not (x.shape == y.shape == ux.shape == uy.shape):
                raise InputError(f"{src}: arrays x_um, y_um, ux_um, uy_um have mismatched sizes {x.shape}, {y.shape}, {ux.shape}, {uy.shape}")
            return grid_from_points(x, y, ux, uy, src)
    except InputError:
        raise
    except Exception as exc:
        raise InputError(f"{src}: cannot read displacement field ({type(exc).__name__})") from None
    raise InputError(f"{src}: unsupported extension {suffix or '(none)'!r}; allowed: .csv, .npy, .npz")


# ---------------------------------------------------------------------- the outline


def _segment_distance(px, py, poly):
    """Distance from points (px, py) to the closed polygon boundary."""
    a = poly
    b = np.roll(poly, -1, axis=0)
    d = np.full(px.shape, np.inf)
    for (ax, ay), (bx, by) in zip(a, b):
        ex, ey = bx - ax, by - ay
        L2 = ex * ex + ey * ey
        t = np.clip(((px - ax) * ex + (py - ay) * ey) / L2 if L2 > 0 else 0.0, 0.0, 1.0)
        d = np.minimum(d, np.hypot(px - (ax + t * ex), py - (ay + t * ey)))
    return d


@dataclass
class Outline:
    """Cell outline able to give the signed distance (> 0 inside) of any point, in µm.

    Build it with :func:`disc_outline`, :func:`polygon_outline`, :func:`mask_outline` or
    :func:`pattern_outline`.
    """

    kind: str  #: "disc", "polygon" or "mask"
    center_um: tuple = (0.0, 0.0)
    radius_um: float | None = None
    polygon_um: np.ndarray | None = None
    _sdf: np.ndarray | None = field(default=None, repr=False)
    _grid: object = field(default=None, repr=False)

    @property
    def area_um2(self) -> float:
        if self.kind == "disc":
            return math.pi * self.radius_um**2
        if self.kind == "polygon":
            from ..maskgeometry import polygon_area

            return abs(polygon_area(self.polygon_um))
        return float(np.count_nonzero(self._sdf > 0)) * self._grid.pixel_size_um**2

    def signed_distance(self, x, y) -> np.ndarray:
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        if self.kind == "disc":
            cx, cy = self.center_um
            return self.radius_um - np.hypot(x - cx, y - cy)
        if self.kind == "polygon":
            from matplotlib.path import Path as MplPath

            d = _segment_distance(x.ravel(), y.ravel(), self.polygon_um)
            inside = MplPath(self.polygon_um).contains_points(np.column_stack([x.ravel(), y.ravel()]))
            return np.where(inside, d, -d).reshape(x.shape)
        # mask: nearest pixel of the precomputed signed-distance map (beyond: clamp + offset)
        g = self._grid
        r, c = g.to_rc(x, y)
        H, W = self._sdf.shape
        rc = np.clip(np.rint(r), 0, H - 1).astype(int)
        cc = np.clip(np.rint(c), 0, W - 1).astype(int)
        out = self._sdf[rc, cc]
        # points beyond the image: add the distance to the nearest image pixel (outside)
        xe, ye = g.to_xy(rc, cc)
        return out - np.hypot(x - xe, y - ye) * ((r < -0.5) | (r > H - 0.5) | (c < -0.5) | (c > W - 0.5))


def disc_outline(area_um2: float, center_um: Sequence[float] = (0.0, 0.0)) -> Outline:
    """Disc of area ``area_um2`` (radius sqrt(A/π)) centred at ``center_um``."""
    from ..errors import require_positive

    A = require_positive(area_um2, "area_um2", "µm²")
    cx, cy = (float(v) for v in center_um)
    return Outline("disc", (cx, cy), radius_um=math.sqrt(A / math.pi))


def polygon_outline(xy) -> Outline:
    """Polygon given as an (N, 2) array of vertices in µm (closed implicitly)."""
    P = np.asarray(xy, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != 2 or len(P) < 3:
        raise InputError(f"polygon: expected an (N, 2) array of vertices with N >= 3, got shape {P.shape}")
    if not np.all(np.isfinite(P)):
        raise InputError("polygon: vertices must be finite numbers")
    if len(P) > 3 and np.allclose(P[0], P[-1]):
        P = P[:-1]
    from ..maskgeometry import polygon_area

    if abs(polygon_area(P)) <= 0:
        raise InputError("polygon: vertices enclose no area")
    c = P.mean(axis=0)
    return Outline("polygon", (float(c[0]), float(c[1])), polygon_um=P)


def read_polygon(path: str | os.PathLike) -> Outline:
    """Read a polygon CSV (columns ``x_um, y_um``; or two unnamed numeric columns) or NPY (N, 2)."""
    path = Path(path)
    src = str(path)
    if not path.is_file():
        raise InputError(f"polygon: file {src!r} {'is not a regular file' if path.exists() else 'does not exist'}")
    if not os.access(path, os.R_OK):
        raise InputError(f"polygon: cannot read {src!r} (permission denied)")
    try:
        if path.suffix.lower() == ".npy":
            P = np.load(path, allow_pickle=False)
        else:
            with open(path, newline="", encoding="utf-8-sig") as fh:
                rows = [r for r in csv.reader(fh) if r and any(s.strip() for s in r)]
            if rows and not _is_number(rows[0][0]):
                header = [h.strip() for h in rows[0]]
                if "x_um" not in header or "y_um" not in header:
                    raise InputError(f"{src}: polygon CSV needs columns x_um, y_um")
                ix, iy = header.index("x_um"), header.index("y_um")
                rows = rows[1:]
            else:
                ix, iy = 0, 1
            P = np.array([[float(r[ix]), float(r[iy])] for r in rows])
    except InputError:
        raise
    except Exception as exc:
        raise InputError(f"{src}: cannot read polygon ({type(exc).__name__}); expected columns x_um, y_um") from None
    return polygon_outline(P)


def _is_number(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


def mask_outline(mask: np.ndarray, pixel_size_um: float, origin="center") -> Outline:
    """Outline from a binary mask image (coordinate convention of :mod:`optocell.pixelgrid`).

    The signed distance is computed on the pixel grid with Euclidean distance transforms
    (±half a pixel so that the edge lies between the last inside and first outside pixel).
    """
    from scipy import ndimage

    from ..imagefiles import check_mask
    from ..pixelgrid import PixelGrid

    m = check_mask(mask, field="mask")
    g = PixelGrid(m.shape, pixel_size_um, origin)
    p = g.pixel_size_um
    inside = ndimage.distance_transform_edt(m) * p - 0.5 * p
    outside = ndimage.distance_transform_edt(~m) * p - 0.5 * p
    sdf = np.where(m, inside, -outside)
    rr, cc = np.nonzero(m)
    xs, ys = g.to_xy(rr, cc)
    return Outline("mask", (float(xs.mean()), float(ys.mean())), _sdf=sdf, _grid=g)


def pattern_outline(name: str, area_um2: float, center_um: Sequence[float] = (0.0, 0.0)) -> Outline:
    """Named pattern of given area and centre: ``disc`` or ``square`` (axis-aligned)."""
    name = str(name).lower()
    if name == "disc":
        return disc_outline(area_um2, center_um)
    if name == "square":
        from ..errors import require_positive

        h = 0.5 * math.sqrt(require_positive(area_um2, "area_um2", "µm²"))
        cx, cy = (float(v) for v in center_um)
        return polygon_outline([[cx - h, cy - h], [cx + h, cy - h], [cx + h, cy + h], [cx - h, cy + h]])
    raise InputError(f"pattern: {name!r} is not supported here; allowed: disc, square (or give a polygon or mask)")


# ---------------------------------------------------------------------- the profile


@dataclass
class DecayProfile:
    """Binned |u| against signed distance from the edge (> 0 inside), all in µm."""

    distance_um: np.ndarray  #: bin centres
    displacement_um: np.ndarray  #: mean |u| in the bin
    std_um: np.ndarray  #: standard deviation of |u| in the bin
    count: np.ndarray  #: grid points in the bin
    bin_um: float

    def as_columns(self) -> dict:
        return {
            "distance_um": self.distance_um,
            "displacement_um": self.displacement_um,
            "displacement_std_um": self.std_um,
            "n_points": self.count,
        }


def decay_profile(grid: DisplacementGrid, outline: Outline, bin_um: float | None = None, max_distance_um: float | None = None) -> DecayProfile:
    """Bin |u| by signed distance from the outline (bin width default: the grid spacing)."""
    X, Y = grid.points()
    d = outline.signed_distance(X, Y).ravel()
    u = grid.magnitude_um.ravel()
    ok = np.isfinite(u) & np.isfinite(d)
    if max_distance_um is not None:
        ok &= np.abs(d) <= float(max_distance_um)
    d, u = d[ok], u[ok]
    if len(u) == 0:
        raise InputError("displacement: no finite displacement values")
    h = grid.spacing_um if bin_um is None else float(bin_um)
    if not (h > 0 and math.isfinite(h)):
        raise InputError(f"bin_um: must be a finite number > 0 µm, got {bin_um!r}")
    # bin edges on multiples of h, so that no bin straddles the cell edge: bin k holds
    # k h <= d < (k+1) h and is reported at its centre (k + 1/2) h
    k = np.floor(d / h).astype(int)
    ks = np.unique(k)
    idx = np.searchsorted(ks, k)
    n = np.bincount(idx, minlength=len(ks))
    s1 = np.bincount(idx, weights=u, minlength=len(ks))
    s2 = np.bincount(idx, weights=u * u, minlength=len(ks))
    mean = s1 / n
    var = np.maximum(s2 / n - mean**2, 0.0)
    if not np.any(ks >= 0):
        raise InputError("outline: no grid point lies inside the cell outline (check `center`/`area` or the mask)")
    return DecayProfile((ks + 0.5) * h, mean, np.sqrt(var), n, h)


# -------------------------------------------------------------------------- fitting


def _fit_exponential(d, u, n=None):
    """Least-squares fit of u = A exp(-d/λ) (:func:`optocell.fit.baseline.fit_lp_from_decay`,
    the one l_p fitter); bins weighted by their point count ``n`` (residual sigma ∝ 1/sqrt(n)),
    so sparsely filled bins (e.g. at a disc centre) count less. Returns (λ, A), NaN if fewer
    than 3 bins hold a displacement."""
    from ..fit.baseline import fit_lp_from_decay

    d = np.asarray(d, float)
    u = np.asarray(u, float)
    if np.count_nonzero(u > 0) < 3:
        return float("nan"), float("nan")
    sigma = None if n is None else 1.0 / np.sqrt(np.maximum(np.asarray(n, float), 1.0))
    fit = fit_lp_from_decay(d, u, method="exponential", sigma=sigma)
    return float(fit.lp_um), float(fit.amplitude_um)


def half_max_distance(profile: DecayProfile) -> float:
    """Inward distance from the profile maximum (inside the cell) to where |u| first falls
    to half of that maximum (linear interpolation between bin centres). For a maximum at
    the edge this is the distance from the edge; for ``u = A exp(-d/λ)`` it is λ ln 2."""
    d, u = profile.distance_um, profile.displacement_um
    inside = d >= 0
    di, ui = d[inside], u[inside]
    k = int(np.argmax(ui))
    half = 0.5 * ui[k]
    for j in range(k + 1, len(ui)):
        if ui[j] <= half:
            # linear interpolation between bins j-1 and j
            u0, u1 = ui[j - 1], ui[j]
            t = (u0 - half) / (u0 - u1) if u0 != u1 else 0.0
            return float(di[j - 1] + t * (di[j] - di[j - 1]) - di[k])
    log.warning("the displacement never falls to half its maximum inside the cell")
    return float("nan")


def disc_model_profile(radius_um: float) -> Callable:
    """Model shape for an isotropic disc (Eq. 10): f(d, l_p) = I1((r0-d)/l_p) / I1(r0/l_p) for
    0 ≤ d ≤ r0 and 0 outside the cell (d < 0). Scaled Bessel functions avoid overflow."""
    from ..analytic import decay_shape

    r0 = float(radius_um)

    def f(d, lp):
        d = np.asarray(d, float)
        return np.where(d >= 0, decay_shape(d, r0, lp), 0.0)

    return f


def fit_model_lp(profile: DecayProfile, model_profile: Callable, lp_bounds_um=(0.1, 200.0), inside_only: bool = True) -> dict:
    """Fit the penetration length l_p of ``model_profile(d_um, lp_um)`` (shape, any amplitude).

    Least squares on the bins with ``d ≥ 0`` (inside the cell) when ``inside_only`` (the
    model has no displacement outside), by :func:`optocell.fit.baseline.fit_lp_from_decay`
    (the one l_p fitter). Returns ``{"lp_um", "amplitude_um", "rms_um"}``.
    """
    from ..fit.baseline import fit_lp_from_decay

    d, u = profile.distance_um, profile.displacement_um
    sel = d >= 0 if inside_only else np.ones_like(d, bool)
    d, u = d[sel], u[sel]
    lo, hi = (float(v) for v in lp_bounds_um)
    if not (0 < lo < hi):
        raise InputError(f"lp_bounds_um: expected 0 < low < high, got {lp_bounds_um!r}")
    fit = fit_lp_from_decay(d, u, method=model_profile, lp_bounds_um=(lo, hi))
    if not lo * 1.001 < fit.lp_um < hi / 1.001:
        log.warning("model l_p fit hit the bound %.3g µm", fit.lp_um)
    rms = math.sqrt(float(np.mean((u - fit.model_um(d)) ** 2))) if len(u) else float("nan")
    return {"lp_um": float(fit.lp_um), "amplitude_um": float(fit.amplitude_um), "rms_um": rms}


# ------------------------------------------------------------------------- analysis


@dataclass
class DecayResult:
    profile: DecayProfile
    decay_length_um: float
    amplitude_um: float
    decay_length_out_um: float
    half_max_um: float
    peak_distance_um: float
    max_displacement_um: float
    model_lp_um: float | None
    model_amplitude_um: float | None
    outline: Outline
    model_func: Callable | None = field(default=None, repr=False)  #: the fitted model shape f(d, l_p)

    def to_dict(self) -> dict:
        return {
            "decay_length_um": self.decay_length_um,
            "half_max_um": self.half_max_um,
            "model_lp_um": self.model_lp_um,
            "decay_length_out_um": self.decay_length_out_um,
            "fit_amplitude_um": self.amplitude_um,
            "peak_distance_um": self.peak_distance_um,
            "max_displacement_um": self.max_displacement_um,
            "model_amplitude_um": self.model_amplitude_um,
            "outline": self.outline.kind,
            "outline_area_um2": self.outline.area_um2,
            "bin_um": self.profile.bin_um,
        }

    def fit_curve(self, d):
        """The fitted exponential (inside, from the peak) evaluated at ``d``."""
        d = np.asarray(d, float)
        return self.amplitude_um * np.exp(-d / self.decay_length_um)


def analyze_decay(grid: DisplacementGrid, outline: Outline, bin_um: float | None = None, model_profile="auto", max_distance_um: float | None = None) -> DecayResult:
    """Profile + the three decay measures (see the module docstring).

    ``model_profile``: ``"auto"`` (default; :func:`disc_model_profile` for a disc outline,
    no model fit for other outlines), ``"disc"`` (the disc model with the equivalent radius
    sqrt(area/π) of any outline, e.g. a mask of a round cell), ``"none"``/``None``, or a
    callable ``f(d_um, lp_um)``.
    """
    prof = decay_profile(grid, outline, bin_um, max_distance_um)
    d, u = prof.distance_um, prof.displacement_um
    inside = d >= 0
    k_in = np.flatnonzero(inside)[int(np.argmax(u[inside]))]
    d_peak = float(d[k_in])
    sel_in = inside & (d >= d_peak)
    lam, A = _fit_exponential(d[sel_in], u[sel_in], prof.count[sel_in])
    k_all = int(np.argmax(u))
    sel_out = d <= min(d[k_all], 0.0)
    lam_out, _ = _fit_exponential(-d[sel_out], u[sel_out], prof.count[sel_out]) if np.count_nonzero(sel_out) >= 3 else (float("nan"), None)
    if np.count_nonzero(sel_in) < 3:
        log.warning("fewer than 3 bins inside the cell beyond the peak: no exponential fit")
    hm = half_max_distance(prof)
    if isinstance(model_profile, str):
        if model_profile not in ("auto", "disc", "none"):
            raise InputError(f"model: {model_profile!r} is not allowed; choose auto, disc or none")
        if model_profile == "disc" or (model_profile == "auto" and outline.kind == "disc"):
            r0 = outline.radius_um if outline.kind == "disc" else math.sqrt(outline.area_um2 / math.pi)
            model_profile = disc_model_profile(r0)
        else:
            model_profile = None
    lp = lpA = None
    if model_profile is not None:
        fit = fit_model_lp(prof, model_profile)
        lp, lpA = fit["lp_um"], fit["amplitude_um"]
    log.info("decay: λ=%.3g µm, half-max=%.3g µm, model l_p=%s", lam, hm, lp)
    res = DecayResult(prof, lam, A, lam_out, hm, d_peak, float(u[k_in]), lp, lpA, outline)
    res.model_func = model_profile
    return res


def measures_table(results: Sequence[DecayResult], labels: Sequence[str] | None = None) -> dict:
    """One row per result with the three measures (Fig. S1b): columns carry µm units."""
    labels = list(labels) if labels is not None else [f"{r.outline.area_um2:.0f}" for r in results]
    return {
        "label": labels,
        "area_um2": [r.outline.area_um2 for r in results],
        "half_max_um": [r.half_max_um for r in results],
        "decay_length_um": [r.decay_length_um for r in results],
        "model_lp_um": [np.nan if r.model_lp_um is None else r.model_lp_um for r in results],
    }
