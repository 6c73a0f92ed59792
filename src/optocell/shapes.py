"""The plain data a micropattern is made of: geometric primitives and :class:`Pattern`.

:class:`Circle`, :class:`Polygon` (with holes), :class:`AnnularSector` and :class:`Segment` are
what the mesher embeds; a :class:`Pattern` holds them with the exact point predicates that
classify mesh elements (adhesive or not, motor region), including the hazard set of Eq. 28
(:func:`hazard_predicate`). The named patterns that are built from them live in
:mod:`optocell.patterns`; :mod:`optocell.geometry` converts
them to and from shapely geometry.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from typing import Union

import numpy as np

from .errors import InputError

__all__ = ["Circle", "Polygon", "AnnularSector", "Segment", "Shape", "Pattern", "hazard_predicate"]

# --------------------------------------------------------------------------------------
# geometric primitives (plain data, consumed by the mesher)


@dataclass(frozen=True)
class Circle:
    r: float
    cx: float = 0.0
    cy: float = 0.0

    def contains(self, xy: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        return (xy[0] - self.cx) ** 2 + (xy[1] - self.cy) ** 2 <= (self.r + tol) ** 2

    @property
    def area(self) -> float:
        return math.pi * self.r**2

    def boundary(self, n: int = 256) -> np.ndarray:
        t = np.linspace(0, 2 * math.pi, n, endpoint=False)
        return np.stack([self.cx + self.r * np.cos(t), self.cy + self.r * np.sin(t)], axis=1)


@dataclass(frozen=True)
class Polygon:
    """A simple polygon, optionally with holes (rings of (x, y) vertices, not closed).

    The exterior is stored counter-clockwise, every hole clockwise. A point is inside when it
    is inside the exterior and not strictly inside a hole.
    """

    points: tuple  # ((x, y), ...) counter-clockwise, not closed
    holes: tuple = ()  # (((x, y), ...), ...) clockwise, not closed

    def __post_init__(self):
        object.__setattr__(self, "points", _ring(self.points, ccw=True, what="polygon"))
        if self.holes:
            object.__setattr__(self, "holes", tuple(_ring(h, ccw=False, what="polygon hole") for h in self.holes))
        else:
            object.__setattr__(self, "holes", ())

    @property
    def array(self) -> np.ndarray:
        return np.asarray(self.points, dtype=float)

    def contains(self, xy: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        inside = _path_contains(self.array, xy, tol)
        for h in self.holes:
            inside &= ~_path_contains(np.asarray(h, dtype=float), xy, -tol)
        return inside

    @property
    def area(self) -> float:
        return abs(_signed_area(self.array)) - sum(abs(_signed_area(np.asarray(h, float))) for h in self.holes)

    def boundary(self, n: int = 0) -> np.ndarray:
        return self.array


def _ring(points, ccw: bool, what: str) -> tuple:
    """Validate a ring of vertices and orient it (counter-clockwise when ``ccw``)."""
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3:
        raise InputError(f"{what}: needs at least 3 (x, y) vertices")
    if not np.all(np.isfinite(pts)):
        raise InputError(f"{what}: vertices must be finite numbers")
    if len(pts) > 3 and np.allclose(pts[0], pts[-1]):
        pts = pts[:-1]  # a closed ring (GeoJSON style): drop the repeated vertex
    a = _signed_area(pts)
    if not abs(a) > 0:
        raise InputError(f"{what}: has zero area")
    if (a < 0) == ccw:
        pts = pts[::-1]
    return tuple(map(tuple, pts.tolist()))


def _path_contains(pts: np.ndarray, xy: np.ndarray, tol: float) -> np.ndarray:
    """Points (2, n) inside the ring ``pts``; ``tol`` > 0 includes the boundary, < 0 excludes it."""
    from matplotlib.path import Path

    q = np.asarray(xy, dtype=float).T
    a = Path(pts).contains_points(q, radius=abs(tol))
    b = Path(pts[::-1]).contains_points(q, radius=abs(tol))
    # matplotlib grows the ring for one orientation and shrinks it for the other
    return (a | b) if tol >= 0 else (a & b)


@dataclass(frozen=True)
class AnnularSector:
    """{r_in ≤ r ≤ r_out, |φ - phi_center| ≤ half_width} (angles in radians)."""

    r_in: float
    r_out: float
    phi_center: float
    half_width: float

    def contains(self, xy: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        r = np.hypot(xy[0], xy[1])
        dphi = np.angle(np.exp(1j * (np.arctan2(xy[1], xy[0]) - self.phi_center)))
        return (r >= self.r_in - tol) & (r <= self.r_out + tol) & (np.abs(dphi) <= self.half_width + tol)


@dataclass(frozen=True)
class Segment:
    """A straight line to embed in the mesh (an interface between motor regions)."""

    x0: float
    y0: float
    x1: float
    y1: float


Shape = Union[Circle, Polygon, AnnularSector]


def _signed_area(pts: np.ndarray) -> float:
    x, y = pts[:, 0], pts[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Pattern:
    """A micropattern: cell outline, adhesive region and motor regions (plain data).

    ``adhesive_shapes`` and ``cut_lines`` are what the mesher embeds; ``kind`` and
    ``params`` select the exact predicates below.

    Examples
    --------
    >>> from optocell import disc
    >>> p = disc(500.0)
    >>> import numpy as np
    >>> round(p.cell_area_um2, 6), bool(p.is_adhesive(np.array([[0.0], [0.0]]))[0])
    (500.0, True)
    """

    name: str
    kind: str  # "disc" | "donut" | "hazard" | "polygons"
    outline: Shape
    adhesive_shapes: tuple
    cut_lines: tuple = ()
    motor_regions: tuple = ("cell",)
    default_motor: str = "y"
    params: tuple = ()  # sorted (key, value) pairs, see .param()

    # -- parameters -----------------------------------------------------------------
    def param(self, key, default=None):
        return dict(self.params).get(key, default)

    @property
    def cell_area_um2(self) -> float:
        return self.outline.area

    def key(self) -> str:
        """A stable hash of everything that determines the geometry (mesh cache key)."""
        payload = json.dumps([self.kind, repr(self.outline), [repr(s) for s in self.adhesive_shapes],
                              [repr(c) for c in self.cut_lines], list(self.params)], sort_keys=True)
        return hashlib.sha256(payload.encode()).hexdigest()[:16]

    # -- predicates -----------------------------------------------------------------
    def in_cell(self, xy: np.ndarray) -> np.ndarray:
        return self.outline.contains(np.asarray(xy, dtype=float), tol=1e-6)

    def is_adhesive(self, xy: np.ndarray) -> np.ndarray:
        """Y(x) ≠ 0 here (vectorised over xy of shape (2, n))."""
        xy = np.asarray(xy, dtype=float)
        if self.kind == "hazard":
            return hazard_predicate(xy, self.param("R_um"), self.param("arm_width_um"), self.param("alpha_out_rad"))
        if self.kind == "donut":
            r = np.hypot(xy[0], xy[1])
            return (r >= self.param("inner_radius_um") - 1e-9) & self.in_cell(xy)
        if self.kind == "disc":
            return self.in_cell(xy)
        mask = np.zeros(xy.shape[1], dtype=bool)
        for s in self.adhesive_shapes:
            mask |= s.contains(xy)
        return mask & self.in_cell(xy)

    def motor_region(self, xy: np.ndarray) -> np.ndarray:
        """Index into ``motor_regions`` for each point (vectorised)."""
        xy = np.asarray(xy, dtype=float)
        if self.kind == "hazard":
            phi = np.degrees(np.arctan2(xy[1], xy[0])) % 360.0
            region = np.full(xy.shape[1], 2, dtype=int)  # Ω3: 330°-90° (wraps through 0°)
            region[(phi >= 90.0) & (phi < 210.0)] = 1  # Ω2
            region[(phi >= 210.0) & (phi < 330.0)] = 0  # Ω1
            return region
        return np.zeros(xy.shape[1], dtype=int)

    def adhesive_area_estimate(self, n: int = 400) -> float:
        """Adhesive area by a fine grid (used only as a cross-check in tests)."""
        b = self.outline.boundary() if not isinstance(self.outline, Circle) else None
        if isinstance(self.outline, Circle):
            L = self.outline.r
            x0, x1, y0, y1 = self.outline.cx - L, self.outline.cx + L, self.outline.cy - L, self.outline.cy + L
        else:
            x0, y0 = b.min(axis=0)
            x1, y1 = b.max(axis=0)
        xs = np.linspace(x0, x1, n)
        ys = np.linspace(y0, y1, n)
        X, Y = np.meshgrid(xs, ys)
        pts = np.stack([X.ravel(), Y.ravel()])
        return float(np.mean(self.is_adhesive(pts)) * (x1 - x0) * (y1 - y0))


# --------------------------------------------------------------------------------------
# Eq. 28


def hazard_predicate(xy: np.ndarray, R: float, w: float = 5.0, alpha_out: float = math.pi / 2) -> np.ndarray:
    """The adhesive set of the hazard pattern, Eq. 28, literally (vectorised over (2, n))."""
    x, y = np.asarray(xy[0], float), np.asarray(xy[1], float)
    tol = 1e-9
    r = np.hypot(x, y)
    R_in = R - w
    ang = np.arctan2(y, x)  # polar angle in (-π, π]; see module docstring for the reading of Eq. 28
    half = alpha_out / 2.0
    overhang = 5 * math.pi / 6 + half - math.pi
    alpha_overhang = overhang if overhang > 0 else 0.0
    in_window = (
        ((math.pi / 2 - half - tol <= ang) & (ang <= math.pi / 2 + half + tol))
        | ((-math.pi / 6 - half - tol <= ang) & (ang <= -math.pi / 6 + half + tol))
        | ((-5 * math.pi / 6 - half - tol <= ang) & (ang <= -5 * math.pi / 6 + half + tol))
        | ((math.pi - alpha_overhang - tol <= ang) & (ang <= math.pi + tol))
    )
    arcs = (R_in - tol <= r) & (r <= R + tol) & in_window
    c, s = math.cos(2 * math.pi / 3), math.sin(2 * math.pi / 3)
    x1, y1 = x, y
    x2, y2 = x * c - y * s, x * s + y * c
    x3, y3 = x * c + y * s, -x * s + y * c
    h = w / 2.0 + tol
    arms = (r <= R_in + tol) & (
        ((np.abs(x1) <= h) & (y1 >= -tol)) | ((np.abs(x2) <= h) & (y2 >= -tol)) | ((np.abs(x3) <= h) & (y3 >= -tol))
    )
    return arcs | arms
