"""Micropatterns (Section 6, Fig. S1c): the cell outline, the adhesive region, motor regions.

A :class:`Pattern` is plain data: geometric primitives that the mesher embeds (so the mesh
conforms to every interface) plus exact point predicates that classify mesh elements:

* ``is_adhesive(xy)`` — where the foundation stiffness Y(x) is non-zero (the fibronectin);
* ``motor_region(xy)`` — index into ``motor_regions`` (regions of different fibre orientation).

The cell covers the pattern's projected (convex) area. Coordinates are µm with the pattern
centred at the origin; angles are the usual polar angle φ = atan2(y, x) measured
counter-clockwise from +x.

Built-in patterns
-----------------
``disc(area)``
    adhesive everywhere on a disc of the given area.
``donut(area, inner_radius_um=None)``
    a ring R_in ≤ r ≤ R on a disc-shaped cell of the given (projected) area. Default inner
    radius: R - 5 µm, i.e. the same 5 µm adhesive band as the hazard pattern's arcs.
``hazard(area, arm_width_um=5)``
    Eq. 28. The set written there with ``arctan2(x, y)`` is read as the polar angle of the point
    (numpy ``arctan2(y, x)``): only then do the three 90° arcs (α_out = π/2) centred at π/2,
    -π/6, -5π/6 cap the three arms, whose directions follow from the rotated coordinates
    (x_k, y_k) of Eq. 28 (arm 1 along +y, arms 2 and 3 rotated by ∓120°). The overhang rule for
    the arc at -5π/6 (its window reaches below -π) is applied literally: α_overhang = π/12.
    The cell outline is the disc of radius R with πR² = area, as in the supplement's FEM
    ("springs ... at those positions of the disc"). The convex hull of the adhesive set is that
    disc minus three 30° circular segments (1.1 % less area); ``hazard(..., outline="hull")``
    uses it instead.
    Motor regions (Eq. 31; the supplement does not draw them): the three sectors between
    neighbouring arms, bounded by the arm centre lines (rays at 90°, 210°, 330°). In each sector
    the stress fibres run parallel to the chord that joins the two arcs bounding it:
    Ω1 = bottom sector (210°-330°): fibres along x (0°);
    Ω2 = upper-left sector (90°-210°): fibres at 60°;
    Ω3 = upper-right sector (330°-90°): fibres at -60°.
``from_polygons(adhesive, outline=None)``
    any user pattern: adhesive polygons (µm) inside a cell outline (default: their convex hull).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from typing import Optional, Sequence, Union

import numpy as np

from .errors import InputError, require_positive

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
    points: tuple  # ((x, y), ...) counter-clockwise, not closed

    def __post_init__(self):
        pts = np.asarray(self.points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3:
            raise InputError("polygon: needs at least 3 (x, y) vertices")
        if not np.all(np.isfinite(pts)):
            raise InputError("polygon: vertices must be finite numbers")
        if _signed_area(pts) < 0:
            pts = pts[::-1]
        if abs(_signed_area(pts)) <= 0:
            raise InputError("polygon: has zero area")
        object.__setattr__(self, "points", tuple(map(tuple, pts.tolist())))

    @property
    def array(self) -> np.ndarray:
        return np.asarray(self.points, dtype=float)

    def contains(self, xy: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        from matplotlib.path import Path

        return Path(self.array).contains_points(np.asarray(xy).T, radius=tol) | Path(self.array[::-1]).contains_points(
            np.asarray(xy).T, radius=tol
        )

    @property
    def area(self) -> float:
        return abs(_signed_area(self.array))

    def boundary(self, n: int = 0) -> np.ndarray:
        return self.array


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


# --------------------------------------------------------------------------------------
# constructors


def _radius(area_um2: float) -> float:
    return math.sqrt(require_positive(area_um2, "area", "µm²") / math.pi)


def disc(area_um2: float = 1000.0) -> Pattern:
    """Disc pattern of the given area [µm²]; adhesive everywhere; default motor σ_yy (Eq. 30)."""
    R = _radius(area_um2)
    c = Circle(R)
    return Pattern("disc", "disc", c, (c,), (), ("cell",), "y", (("R_um", R), ("area_um2", float(area_um2))))


def donut(area_um2: float = 1000.0, inner_radius_um: Optional[float] = None) -> Pattern:
    """Ring-shaped adhesive pattern R_in ≤ r ≤ R on a disc cell of the given projected area.

    Default ``inner_radius_um = R - 5 µm`` (the 5 µm adhesive band of the hazard arcs).
    Default motor: σ_yy as for the disc (Eq. 30).
    """
    R = _radius(area_um2)
    r_in = R - 5.0 if inner_radius_um is None else float(inner_radius_um)
    if not (0.0 < r_in < R):
        raise InputError(f"inner_radius: must lie in (0, {R:.4g}) µm for area {area_um2:g} µm², got {r_in:g}")
    outline = Circle(R)
    return Pattern("donut", "donut", outline, (Circle(r_in),), (), ("cell",), "y",
                   (("R_um", R), ("area_um2", float(area_um2)), ("inner_radius_um", r_in)))


def hazard(area_um2: float = 1000.0, arm_width_um: float = 5.0, outline: str = "disc") -> Pattern:
    """The hazard pattern of Eq. 28 on a cell of the given projected area (see module doc)."""
    R = _radius(area_um2)
    w = require_positive(arm_width_um, "arm_width", "µm")
    if not w < R:
        raise InputError(f"arm_width: must be smaller than the radius {R:.4g} µm, got {w:g}")
    alpha_out = math.pi / 2
    R_in = R - w
    arcs = tuple(AnnularSector(R_in, R, phi, alpha_out / 2) for phi in (math.pi / 2, -math.pi / 6, -5 * math.pi / 6))
    arms = []
    for phi in (math.pi / 2, -math.pi / 6, -5 * math.pi / 6):
        d = np.array([math.cos(phi), math.sin(phi)])
        n = np.array([-d[1], d[0]])
        L = R_in
        pts = [w / 2 * n, w / 2 * n + L * d, -w / 2 * n + L * d, -w / 2 * n]
        # arms are the strips |x_k| ≤ w/2, y_k ≥ 0 inside r ≤ R_in: the strip's far end is cut by
        # the circle r = R_in, which the arc sectors' inner boundary already embeds; extend the
        # rectangle to r = R_in along its edges so no sliver remains between arm and arc.
        ext = math.sqrt(max(R_in**2 - (w / 2) ** 2, 0.0))
        pts = [w / 2 * n, w / 2 * n + ext * d, -w / 2 * n + ext * d, -w / 2 * n]
        arms.append(Polygon(tuple(map(tuple, np.array(pts)))))
    cuts = tuple(Segment(0.0, 0.0, R * math.cos(math.radians(a)), R * math.sin(math.radians(a))) for a in (90.0, 210.0, 330.0))
    if outline == "disc":
        out: Shape = Circle(R)
    elif outline == "hull":
        # convex hull of the three arcs: arcs joined by chords across the 30° gaps
        pts = []
        for phi in (-5 * math.pi / 6, -math.pi / 6, math.pi / 2):
            for t in np.linspace(phi - alpha_out / 2, phi + alpha_out / 2, 25):
                pts.append((R * math.cos(t), R * math.sin(t)))
        out = Polygon(tuple(pts))
    else:
        raise InputError(f"hazard outline: must be 'disc' or 'hull', got {outline!r}")
    return Pattern(
        "hazard", "hazard", out, arcs + tuple(arms), cuts, ("Omega1", "Omega2", "Omega3"), "hazard",
        (("R_um", R), ("alpha_out_rad", alpha_out), ("area_um2", float(area_um2)), ("arm_width_um", w), ("outline", outline)),
    )


def from_polygons(adhesive: Sequence, outline=None, name: str = "polygons", default_motor: str = "isotropic") -> Pattern:
    """A user pattern: adhesive polygons [(N,2) arrays in µm] inside a cell outline polygon.

    ``outline=None`` uses the convex hull of all adhesive vertices (the projected area).
    """
    polys = []
    for i, p in enumerate(adhesive):
        try:
            polys.append(Polygon(tuple(map(tuple, np.asarray(p, dtype=float)))))
        except InputError as exc:
            raise InputError(f"adhesive polygon {i}: {str(exc).split(': ', 1)[-1]}") from None
    if not polys:
        raise InputError("adhesive: at least one polygon is required")
    if outline is None:
        from scipy.spatial import ConvexHull

        pts = np.concatenate([p.array for p in polys])
        hull = ConvexHull(pts)
        out = Polygon(tuple(map(tuple, pts[hull.vertices])))
    elif isinstance(outline, (Circle, Polygon)):
        out = outline
    else:
        out = Polygon(tuple(map(tuple, np.asarray(outline, dtype=float))))
    return Pattern(name, "polygons", out, tuple(polys), (), ("cell",), default_motor, (("area_um2", out.area),))


def make_pattern(name: str, area_um2: float = 1000.0, **kw) -> Pattern:
    """Pattern by name: ``disc``, ``donut``, ``hazard`` (CLI entry point)."""
    builders = {"disc": disc, "donut": donut, "hazard": hazard}
    if name not in builders:
        raise InputError(f"pattern: must be one of {', '.join(builders)}, got {name!r}")
    return builders[name](area_um2, **{k: v for k, v in kw.items() if v is not None})


PATTERN_NAMES = ("disc", "donut", "hazard")
