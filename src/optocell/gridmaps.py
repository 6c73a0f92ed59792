"""The model on a regular grid: traction T = Y u and layer displacement sampled at map pixels,
and l_p trials without refactorising (a reduced basis in Y).

Grid sampling
-------------
A :class:`Grid` is a regular lattice of points (the pixel centres of a traction map) in µm;
a :class:`Registration` places the pattern in the map's frame (x_map = R(θ) x_pattern + offset).
:func:`grid_probes` locates every grid point in the mesh (a k-d tree of triangle centroids and
barycentric coordinates, no search over all elements) and returns the sparse probe matrix of
the P2 displacement at the points inside the cell; traction is ``Y u`` at points on the
adhesive region and zero elsewhere (also outside the cell). Probes are built once per (mesh,
grid, registration) and cached by content.

The reduced basis in Y
----------------------
The static solution under a motor load f (Eq. 27) is u(Y) = -T (K + Y M_adh)⁻¹ f with
Y = E_c h_c / ((1 - ν_c²) l_p²) (Eq. 6). K and M_adh are fixed for a pattern, so u(Y) is a
smooth (rational) function of the one scalar Y. :class:`YBasis` spans the solutions at a few
Y of the allowed range (greedy: start with both ends and the geometric middle, add the Y of
the largest full-space residual among 64 log-spaced candidates until every residual
‖(K + Y M) U + F‖ / ‖F‖ ≤ ``rtol``), Galerkin-projects K and M_adh on it and diagonalises the
small pencil once: with B = K_r + Y_ref M_r and M_r W = B W Λ (Wᵀ B W = I),

    U(Y) = V W diag(1 / (1 + (Y - Y_ref) λ_i)) Wᵀ Vᵀ F,

a closed form for every Y. The residual of every candidate Y is ≤ ``rtol`` when the basis is
built (``YBasis.certified``); a trial Y outside the range is checked in the full space
(:meth:`YBasis.residual`, O(n m)) and, if it fails, added to the basis (one more factorization,
logged), so a trial is never silently inexact. Building the basis costs one factorization per
snapshot Y (5-21 for l_p from 1 to 30 µm, three loads); trials cost none. The basis is kept in
the in-process cache and on disk (kind ``ybasis``: V, VᵀKV, VᵀM V), keyed by the mesh content,
the Lamé coefficients, the loads and the Y range.

Loads: a constant orientation tensor N enters linearly, f(N) = Nxx f_xx + Nyy f_yy + Nxy f_xy
with the unit loads f_ab = ∫ ε_ab-parts of ε(v) (:func:`unit_tensor_loads`), so a free
motor tensor (and ``aic:A``) is three (two) linear coefficients of the traction map.
"""

from __future__ import annotations

import hashlib
import logging
import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
import scipy.sparse as sp

from .errors import InputError
from .linalg import factorize
from .system import ContentCache

log = logging.getLogger(__name__)

__all__ = ["Grid", "Registration", "GridProbes", "grid_probes", "unit_tensor_loads", "YBasis", "y_basis",
           "y_of_lp", "lp_of_y", "DEFAULT_RTOL"]

DEFAULT_RTOL = 1e-10  #: relative full-space residual every Y of the range is solved to
_N_CANDIDATES = 64
_MAX_SNAPSHOTS = 24
_BASIS_VERSION = "2"


@dataclass(frozen=True)
class Grid:
    """Regular grid of points: x = x0 + j dx (j < nx), y = y0 + i dy (i < ny) [µm].

    Row i, column j of a map (shape (ny, nx)) is the point (x_j, y_i); ``dy`` may be negative
    (image rows running downwards).

    Examples
    --------
    >>> from optocell.gridmaps import Grid
    >>> g = Grid(-1.0, 1.0, 3, -1.0, 1.0, 2)
    >>> g.xy().T.tolist()
    [[-1.0, -1.0], [0.0, -1.0], [1.0, -1.0], [-1.0, 0.0], [0.0, 0.0], [1.0, 0.0]]
    """

    x0: float
    dx: float
    nx: int
    y0: float
    dy: float
    ny: int

    def __post_init__(self):
        for name in ("x0", "dx", "y0", "dy"):
            v = float(getattr(self, name))
            if not math.isfinite(v):
                raise InputError(f"grid: {name} must be finite, got {v!r}")
            object.__setattr__(self, name, v)
        if self.dx <= 0 or self.dy == 0 or int(self.nx) < 1 or int(self.ny) < 1:
            raise InputError(f"grid: needs dx > 0, dy != 0 and at least one point, got {self!r}")
        object.__setattr__(self, "nx", int(self.nx))
        object.__setattr__(self, "ny", int(self.ny))

    @classmethod
    def centred(cls, pixel_um: float, shape: tuple, centre_um=(0.0, 0.0)) -> "Grid":
        """Square pixels of ``pixel_um``, ``shape`` (ny, nx), centred on ``centre_um``, y upwards."""
        ny, nx = int(shape[0]), int(shape[1])
        cx, cy = (float(v) for v in centre_um)
        p = float(pixel_um)
        return cls(cx - 0.5 * (nx - 1) * p, p, nx, cy - 0.5 * (ny - 1) * p, p, ny)

    @property
    def shape(self) -> tuple:
        return (self.ny, self.nx)

    @property
    def pixel_area_um2(self) -> float:
        return abs(self.dx * self.dy)

    def axes(self) -> tuple:
        """(x (nx,), y (ny,)) coordinates [µm]."""
        return self.x0 + self.dx * np.arange(self.nx), self.y0 + self.dy * np.arange(self.ny)

    def xy(self) -> np.ndarray:
        """(2, ny nx) coordinates of every point, row-major (x fastest) [µm]."""
        x, y = self.axes()
        X, Y = np.meshgrid(x, y)
        return np.vstack([X.ravel(), Y.ravel()])

    def key(self) -> str:
        return repr((self.x0, self.dx, self.nx, self.y0, self.dy, self.ny))


@dataclass(frozen=True)
class Registration:
    """Pattern → map frame: x_map = R(rotation) x_pattern + offset (µm, degrees counter-clockwise)."""

    offset_um: tuple = (0.0, 0.0)
    rotation_deg: float = 0.0

    def __post_init__(self):
        ox, oy = (float(v) for v in self.offset_um)
        r = float(self.rotation_deg)
        if not all(math.isfinite(v) for v in (ox, oy, r)):
            raise InputError(f"offset/rotation: must be finite, got {self.offset_um!r}, {self.rotation_deg!r}")
        object.__setattr__(self, "offset_um", (ox, oy))
        object.__setattr__(self, "rotation_deg", r)

    @property
    def rotation(self) -> np.ndarray:
        t = math.radians(self.rotation_deg)
        return np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])

    def to_pattern(self, xy_map: np.ndarray) -> np.ndarray:
        """Map-frame points (2, n) → pattern frame."""
        d = np.asarray(xy_map, float) - np.asarray(self.offset_um)[:, None]
        return self.rotation.T @ d


@dataclass(frozen=True, eq=False)
class GridProbes:
    """Sparse samplers of a nodal displacement vector on a grid (see the module docstring).

    ``P`` (2 n_in, n_dofs) gives the pattern-frame (x rows, then y rows) displacement at the
    ``inside`` points (flat grid indices), ``adhesive`` (n_in,) flags those on the adhesive
    region; ``rotation`` turns pattern-frame vectors into the map frame.
    """

    grid: Grid
    registration: Registration
    inside: np.ndarray
    adhesive: np.ndarray
    P: sp.csr_matrix
    rotation: np.ndarray
    P_traction: Optional[sp.csr_matrix] = None  #: like P, off-adhesive points counted as zero

    def traction(self, u: np.ndarray, Y: float) -> np.ndarray:
        """Map-frame traction Y u (2, n_in[, k]) [kPa]: zero off the adhesive region (pixel means
        of a supersampled grid count the non-adhesive points as zero)."""
        P = self.P if self.P_traction is None else self.P_traction
        v = P @ u
        v = Y * v.reshape((2, self.n_in) + v.shape[1:])
        return np.einsum("ab,b...->a...", self.rotation, v)

    @property
    def n_in(self) -> int:
        return int(self.inside.size)

    def sample(self, u: np.ndarray) -> np.ndarray:
        """Map-frame displacement (2, n_in[, k]) of nodal vector(s) ``u`` at the inside points."""
        v = self.P @ u
        n = self.n_in
        v = v.reshape((2, n) + v.shape[1:])
        return np.einsum("ab,b...->a...", self.rotation, v)

    def to_maps(self, values: np.ndarray, adhesive_only: bool = False) -> np.ndarray:
        """(2, n_in[, k]) values at the inside points → (2, ny, nx[, k]) maps, zero elsewhere."""
        values = np.asarray(values)
        out = np.zeros((2, self.grid.ny * self.grid.nx) + values.shape[2:])
        vals = values * self.adhesive.reshape((1, -1) + (1,) * (values.ndim - 2)) if adhesive_only else values
        out[:, self.inside] = vals
        return out.reshape((2,) + self.grid.shape + values.shape[2:])


_PROBES = ContentCache(16)


def _locate(mesh, xy: np.ndarray, k: int = 12):
    """Triangle index of every point (2, n) (-1 outside the mesh) and its barycentric coordinates."""
    from scipy.spatial import cKDTree

    pts, tri = mesh.points, mesh.triangles
    cent = pts[tri].mean(axis=1)
    k = min(k, len(tri))
    _, cand = cKDTree(cent).query(xy.T, k=k)
    cand = cand.reshape(xy.shape[1], k)
    a, b, c = (pts[tri[cand, i]] for i in range(3))  # (n, k, 2)
    p = xy.T[:, None, :]
    det = (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (c[..., 0] - a[..., 0]) * (b[..., 1] - a[..., 1])
    l1 = ((p[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (c[..., 0] - a[..., 0]) * (p[..., 1] - a[..., 1])) / det
    l2 = ((b[..., 0] - a[..., 0]) * (p[..., 1] - a[..., 1]) - (p[..., 0] - a[..., 0]) * (b[..., 1] - a[..., 1])) / det
    tol = -1e-9
    ok = (l1 >= tol) & (l2 >= tol) & (1.0 - l1 - l2 >= tol)
    first = np.argmax(ok, axis=1)
    found = ok[np.arange(len(first)), first]
    return np.where(found, cand[np.arange(len(first)), first], -1)


def _probe_matrix(basis, xy: np.ndarray, cells: np.ndarray) -> sp.csr_matrix:
    """skfem's ``CellBasis.probes`` with the cells already known (its own finder is O(n²))."""
    mapping = basis.mapping
    pts = mapping.invF(xy[:, :, np.newaxis], tind=cells)
    phis = np.array([basis.elem.gbasis(mapping, pts, j, tind=cells)[0] for j in range(basis.Nbfun)]).flatten()
    n = xy.shape[1]
    rows = np.tile(np.arange(2 * n, dtype=np.int64), basis.Nbfun)
    cols = basis.element_dofs[:, np.tile(cells, 2)].flatten()
    return sp.coo_matrix((phis, (rows, cols)), shape=(2 * n, basis.N)).tocsr()


def grid_probes(ops, grid: Grid, registration: Optional[Registration] = None, supersample: int = 1) -> GridProbes:
    """Probe matrix of ``ops``' mesh on ``grid`` placed by ``registration`` (cached by content).

    ``supersample`` = s > 1: each pixel's value is the mean over s × s points spread evenly over
    the pixel (a pixel average, which a band narrower than a pixel, e.g. the traction of a small
    l_p at the edge, needs); ``adhesive`` then flags pixels with any adhesive point, and the
    traction (:meth:`GridProbes.traction`, matrix ``P_traction``) averages Y u over the pixel's
    points with the non-adhesive ones counted as zero.

    Examples
    --------
    >>> from optocell import Model, build_system, disc
    >>> from optocell.gridmaps import Grid, grid_probes
    >>> s = build_system(disc(300.0), Model(lp=4.0), "isotropic", mesh_size_um=3.0)
    >>> gp = grid_probes(s.ops, Grid.centred(2.0, (16, 16)))
    >>> gp.n_in > 0 and bool(gp.adhesive.all())
    True
    """
    reg = registration or Registration()
    ss = int(supersample)
    if ss < 1:
        raise InputError(f"supersample: must be a whole number >= 1, got {supersample!r}")
    key = (ops.mesh.key, _mesh_digest(ops.mesh), grid.key(), reg.offset_um, reg.rotation_deg, ss)
    return _PROBES.get(key, lambda: _build_probes(ops, grid, reg, ss))


def _mesh_digest(mesh) -> str:
    from .operators import mesh_digest

    return mesh_digest(mesh)


def _build_probes(ops, grid: Grid, reg: Registration, ss: int = 1) -> GridProbes:
    n_px = grid.nx * grid.ny
    frac = (np.arange(ss) + 0.5) / ss - 0.5  # sub-point offsets in pixels
    sub = np.array([(a, b) for b in frac for a in frac])  # (ss², 2): (x, y) fractions
    base = grid.xy()
    xy = np.hstack([base + np.array([[a * grid.dx], [b * grid.dy]]) for a, b in sub])  # (2, ss² n_px)
    xy = reg.to_pattern(xy)
    mesh = ops.mesh
    lo, hi = mesh.points.min(axis=0) - 1e-9, mesh.points.max(axis=0) + 1e-9
    box = np.flatnonzero(np.all((xy.T >= lo) & (xy.T <= hi), axis=1))
    cells = _locate(mesh, xy[:, box]) if box.size else np.zeros(0, int)
    pts, cells = box[cells >= 0], cells[cells >= 0]
    adh_pt = np.asarray(mesh.adhesive, bool)[cells]
    pix = pts % n_px
    inside = np.unique(pix)
    row = np.searchsorted(inside, pix)
    Pp = _probe_matrix(ops.basis, xy[:, pts], cells) if pts.size else sp.csr_matrix((0, ops.n_dofs))
    npt = pts.size

    def averaging(weights):  # (2 n_in, 2 npt): mean over a pixel's points, x rows then y rows
        A = sp.coo_matrix((np.tile(weights, 2), (np.concatenate([row, row + inside.size]),
                                                 np.concatenate([np.arange(npt), np.arange(npt) + npt]))),
                          shape=(2 * inside.size, 2 * npt)).tocsr()
        return A @ Pp

    w_all = np.full(npt, 1.0 / ss**2)
    P = averaging(w_all)
    P_T = averaging(w_all * adh_pt)  # traction: the adhesive points' share of the pixel mean
    adhesive = np.bincount(row, weights=adh_pt.astype(float), minlength=inside.size) > 0
    log.debug("grid probes: %d of %d pixels inside the cell (%d points each)", inside.size, n_px, ss**2)
    return GridProbes(grid, reg, inside, adhesive, P.tocsr(), reg.rotation, P_T.tocsr())


def unit_tensor_loads(ops) -> np.ndarray:
    """(n_dofs, 3) loads of unit tensors: columns f_xx = ∫ ∂x v_x, f_yy = ∫ ∂y v_y,
    f_xy = ∫ (∂y v_x + ∂x v_y), so f(N) = Nxx f_xx + Nyy f_yy + Nxy f_xy for a constant N
    (the operators' f_motor of a uniform tensor field)."""
    from skfem import LinearForm, asm

    forms = (lambda v, w: v.grad[0, 0], lambda v, w: v.grad[1, 1], lambda v, w: v.grad[0, 1] + v.grad[1, 0])
    return np.column_stack([asm(LinearForm(f), ops.basis) for f in forms])


def y_of_lp(cell, lp_um):
    """Y = E_c h_c / ((1 - ν_c²) l_p²) [nN/µm³] (Eq. 6)."""
    return cell.plane_modulus / np.asarray(lp_um, float) ** 2


def lp_of_y(cell, Y):
    return np.sqrt(cell.plane_modulus / np.asarray(Y, float))


class YBasis:
    """u(Y) for every Y of [Y_lo, Y_hi] on one reduced basis (see the module docstring).

    ``unit(Y)`` returns U (n_dofs, k) with (K + Y M) U = F for the k loads F; the static
    displacement of a motor tension T [nN/µm] along load j is ``-T U[:, j]``.
    """

    def __init__(self, K, M, F: np.ndarray, Y_lo: float, Y_hi: float, rtol: float = DEFAULT_RTOL,
                 stored: Optional[dict] = None):
        self.K, self.M = K.tocsr(), M.tocsr()
        self.F = np.asarray(F, float).reshape(K.shape[0], -1)
        self.Y_lo, self.Y_hi, self.rtol = float(Y_lo), float(Y_hi), float(rtol)
        self.Y_ref = math.sqrt(self.Y_lo * self.Y_hi)
        self.Ys: list = []
        self.n_factorizations = 0
        self.V = np.zeros((K.shape[0], 0))
        self._KV = self._MV = None
        self._Fnorm = np.linalg.norm(self.F, axis=0)
        self.certified = math.inf  #: max residual over the candidate Y of the range (checked at build)
        if stored is not None:  # from the disk cache: V and its projections, no sparse products
            self.V, self.Ys, self.certified = np.asarray(stored["V"]), [float(y) for y in stored["Ys"]], float(stored["certified"])
            self._diagonalise(np.asarray(stored["Kr"]), np.asarray(stored["Mr"]))
        else:
            self._greedy()

    def stored(self) -> dict:
        """What the disk cache keeps (V, V^T K V, V^T M V, the snapshot Y, the certified residual)."""
        return {"V": self.V, "Kr": self.Kr, "Mr": self.Mr, "Ys": np.asarray(self.Ys), "certified": np.float64(self.certified)}

    # -- building -------------------------------------------------------------------------
    def _solve(self, Y: float) -> np.ndarray:
        self.n_factorizations += 1
        return factorize((self.K + Y * self.M).tocsc()).solve(self.F)

    @property
    def KV(self) -> np.ndarray:
        if self._KV is None or self._KV.shape[1] != self.m:
            self._KV = self.K @ self.V
        return self._KV

    @property
    def MV(self) -> np.ndarray:
        if self._MV is None or self._MV.shape[1] != self.m:
            self._MV = self.M @ self.V
        return self._MV

    def _extend(self, U: np.ndarray, Ys: list) -> None:
        W = U.reshape(U.shape[0], -1)
        W = W / np.where(np.linalg.norm(W, axis=0) > 0, np.linalg.norm(W, axis=0), 1.0)
        for _ in range(2):  # classical Gram-Schmidt, twice (re-orthogonalisation)
            W = W - self.V @ (self.V.T @ W)
        Q, R = np.linalg.qr(W)
        keep = np.abs(np.diag(R)) > 1e-13 * max(np.abs(np.diag(R)).max(), 1e-300)
        new = Q[:, keep]
        KV, MV = self.KV, self.MV  # of the old columns
        self.V = np.hstack([self.V, new])
        self._KV, self._MV = np.hstack([KV, self.K @ new]), np.hstack([MV, self.M @ new])
        self.Ys += [float(y) for y in Ys]
        self._diagonalise(self.V.T @ self._KV, self.V.T @ self._MV)

    def _diagonalise(self, Kr: np.ndarray, Mr: np.ndarray) -> None:
        from scipy.linalg import eigh

        self.Kr, self.Mr = 0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T)
        lam, W = eigh(self.Mr, self.Kr + self.Y_ref * self.Mr)
        self.lam, self.W = lam, W
        self.WtFr = W.T @ (self.V.T @ self.F)

    def add(self, Y: float) -> None:
        """Add the exact solutions at ``Y`` to the basis (one factorization)."""
        log.info("Y basis: adding a snapshot at Y = %.4g nN/um^3 (basis %d)", Y, self.V.shape[1])
        self._extend(self._solve(Y), [Y])

    def _greedy(self) -> None:
        self._extend(np.hstack([self._solve(y) for y in (self.Y_lo, self.Y_ref_guess(), self.Y_hi)]),
                     [self.Y_lo, self.Y_ref_guess(), self.Y_hi])
        cands = np.geomspace(self.Y_lo, self.Y_hi, _N_CANDIDATES)
        while len(self.Ys) < _MAX_SNAPSHOTS:
            res = self.residuals(cands)
            worst = int(np.argmax(res))
            self.certified = float(res[worst])
            if res[worst] <= self.rtol:
                break
            self.add(float(cands[worst]))
        else:
            self.certified = float(self.residuals(cands).max())
            log.warning("Y basis: %d snapshots without reaching rtol %.1e", len(self.Ys), self.rtol)

    def Y_ref_guess(self) -> float:
        return math.sqrt(self.Y_lo * self.Y_hi)

    # -- evaluation -----------------------------------------------------------------------
    def coefficients(self, Y: float) -> np.ndarray:
        """Reduced coordinates c (m, k) of U(Y) = V c."""
        d = 1.0 / (1.0 + (float(Y) - self.Y_ref) * self.lam)
        return self.W @ (d[:, None] * self.WtFr)

    def unit(self, Y: float, check: bool = False) -> np.ndarray:
        """U(Y) (n_dofs, k) with (K + Y M) U = F; ``check``: verify (and if needed extend) first."""
        if check:
            self.ensure(Y)
        return self.V @ self.coefficients(Y)

    def residual(self, Y: float) -> float:
        """max_j ‖(K + Y M) V c_j(Y) - F_j‖ / ‖F_j‖: the reduced solution's residual in the full space."""
        return float(self.residuals(np.array([float(Y)]))[0])

    def residuals(self, Ys: np.ndarray) -> np.ndarray:
        """:meth:`residual` at every Y of ``Ys`` (vectorised: two dense products)."""
        Ys = np.asarray(Ys, float)
        d = 1.0 / (1.0 + (Ys[:, None] - self.Y_ref) * self.lam[None, :])  # (nY, m)
        C = np.einsum("ab,yb,bk->ayk", self.W, d, self.WtFr).reshape(self.m, -1)  # (m, nY k)
        k = self.F.shape[1]
        R = self.KV @ C + (self.MV @ C) * np.repeat(Ys, k)[None, :] - np.tile(self.F, (1, Ys.size))
        norms = np.linalg.norm(R, axis=0).reshape(Ys.size, k) / np.where(self._Fnorm > 0, self._Fnorm, 1.0)
        return norms.max(axis=1)

    def ensure(self, Y: float) -> float:
        """A residual bound at Y: inside the range the certified one (every candidate Y of the
        range was checked when the basis was built); outside, the full-space residual, after
        adding a snapshot at Y if it was above ``rtol``."""
        if self.Y_lo * (1 - 1e-12) <= Y <= self.Y_hi * (1 + 1e-12) and self.certified <= self.rtol:
            return self.certified
        r = self.residual(Y)
        if r > self.rtol:
            self.add(float(Y))
            r = self.residual(Y)
        return r

    @property
    def m(self) -> int:
        return self.V.shape[1]


_BASES = ContentCache(8)


def _digest(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()[:24]


def y_basis(system, loads: np.ndarray, lp_range_um: tuple, rtol: float = DEFAULT_RTOL) -> YBasis:
    """The :class:`YBasis` of ``system`` (K from its cell, M_adh of its mesh) for ``loads`` over
    l_p in ``lp_range_um`` (cached in process and on disk by content).

    Examples
    --------
    >>> from optocell import Model, build_system, disc
    >>> from optocell.gridmaps import y_basis, y_of_lp
    >>> s = build_system(disc(300.0), Model(lp=4.0), "isotropic", mesh_size_um=3.0)
    >>> b = y_basis(s, s.ops.f_motor, (1.0, 20.0))
    >>> b.residual(float(y_of_lp(s.model.cell, 3.3))) < 1e-10
    True
    """
    from .cache import load_or_build

    cell = system.model.cell
    lo, hi = (float(v) for v in lp_range_um)
    if not (0 < lo < hi and math.isfinite(hi)):
        raise InputError(f"lp_range: needs 0 < lower < upper µm, got {lp_range_um!r}")
    Y_lo, Y_hi = float(y_of_lp(cell, hi)), float(y_of_lp(cell, lo))
    F = np.asarray(loads, float).reshape(system.n_dofs, -1)
    parts = [_BASIS_VERSION, _mesh_digest(system.mesh), repr(system.lame), _digest(F), repr((Y_lo, Y_hi)), repr(rtol)]
    key = tuple(parts)

    def build() -> YBasis:
        K, M = system.K, system.ops.M_adh

        def make():
            return YBasis(K, M, F, Y_lo, Y_hi, rtol)

        def decode(z):
            if np.asarray(z["V"]).shape[0] != system.n_dofs or not np.all(np.isfinite(z["V"])):
                raise ValueError("basis does not match the system")
            return YBasis(K, M, F, Y_lo, Y_hi, rtol, stored=z)

        return load_or_build("ybasis", parts, make, encode=YBasis.stored, decode=decode,
                             describe=f"mesh {system.mesh.key}, l_p {lo:g}-{hi:g} um, {F.shape[1]} loads")

    return _BASES.get(key, build)
