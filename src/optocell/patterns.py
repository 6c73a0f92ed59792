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

import math
from typing import Optional, Sequence

import numpy as np

from .errors import InputError, require_positive
from .geometry import from_geometry
from .params import DEFAULT_AREA_UM2
from .shapes import AnnularSector, Circle, Pattern, Polygon, Segment, Shape

__all__ = ["disc", "donut", "hazard", "from_polygons", "ARC_STEPS", "square", "rectangle", "triangle", "h", "l",
           "Y_ARM_ANGLES_DEG", "y", "crossbow", "NAMED", "PATTERN_NAMES", "make_pattern"]

# --------------------------------------------------------------------------------------
# constructors


def _radius(area_um2: float) -> float:
    return math.sqrt(require_positive(area_um2, "area", "µm²") / math.pi)


def disc(area_um2: float = DEFAULT_AREA_UM2) -> Pattern:
    """Disc pattern of the given area [µm²]; adhesive everywhere; default motor σ_yy (Eq. 30).

    Examples
    --------
    >>> from optocell import disc
    >>> p = disc(1000.0)
    >>> p.kind, round(p.param("R_um"), 3), p.default_motor
    ('disc', 17.841, 'y')
    """
    R = _radius(area_um2)
    c = Circle(R)
    return Pattern("disc", "disc", c, (c,), (), ("cell",), "y", (("R_um", R), ("area_um2", float(area_um2))))


def donut(area_um2: float = DEFAULT_AREA_UM2, inner_radius_um: Optional[float] = None) -> Pattern:
    """Ring-shaped adhesive pattern R_in ≤ r ≤ R on a disc cell of the given projected area.

    Default ``inner_radius_um = R - 5 µm`` (the 5 µm adhesive band of the hazard arcs).
    Default motor: σ_yy as for the disc (Eq. 30).

    Examples
    --------
    >>> from optocell import donut
    >>> donut(1000.0).kind
    'donut'
    """
    R = _radius(area_um2)
    r_in = R - 5.0 if inner_radius_um is None else float(inner_radius_um)
    if not (0.0 < r_in < R):
        raise InputError(f"inner_radius: must lie in (0, {R:.4g}) µm for area {area_um2:g} µm², got {r_in:g}")
    outline = Circle(R)
    return Pattern("donut", "donut", outline, (Circle(r_in),), (), ("cell",), "y",
                   (("R_um", R), ("area_um2", float(area_um2)), ("inner_radius_um", r_in)))


def hazard(area_um2: float = DEFAULT_AREA_UM2, arm_width_um: float = 5.0, outline: str = "disc") -> Pattern:
    """The hazard pattern of Eq. 28 on a cell of the given projected area (see module doc).

    Examples
    --------
    >>> from optocell import hazard
    >>> hazard(1000.0).motor_regions  # Eq. 31 regions
    ('Omega1', 'Omega2', 'Omega3')
    """
    R = _radius(area_um2)
    w = require_positive(arm_width_um, "arm_width", "µm")
    if not w < R:
        raise InputError(f"arm_width: must be smaller than the radius {R:.4g} µm, got {w:g}")
    if not w < 2.0 * R / 3.0:  # the arms (half width w/2) must reach the inner arc radius R - w
        raise InputError(f"area: {float(area_um2):g} µm² (radius {R:.4g} µm) is too small for hazard arms of "
                         f"`arm_width` {w:g} µm: the width must stay below 2/3 of the radius ({2 * R / 3:.4g} µm); "
                         f"use an `area` of at least {math.pi * (1.5 * w) ** 2:.4g} µm² or a narrower `arm_width`")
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

    Examples
    --------
    >>> import numpy as np
    >>> from optocell import from_polygons
    >>> sq = np.array([[-10.0, -10.0], [10.0, -10.0], [10.0, 10.0], [-10.0, 10.0]])
    >>> round(from_polygons([sq]).cell_area_um2, 6)
    400.0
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


# --------------------------------------------------------------------------------------
# named polygon patterns (built as shapely geometry, see optocell.geometry)
#
# Each takes ``size_um`` (the length named in its docstring) or, when ``size_um`` is None,
# ``area_um2``: the projected area (the area of the default outline, the convex hull), from
# which the size is solved. Widths are absolute (µm) and do not scale with the size.
# Default motor: isotropic (no fibre direction is implied by these shapes).

#: vertices per full turn of an arc (crossbow)
ARC_STEPS = 180


def _box(x0, y0, x1, y1):
    import shapely

    return shapely.box(x0, y0, x1, y1)


def _sq_side(area_um2: float, size_um):
    return require_positive(size_um, "size", "µm") if size_um is not None else math.sqrt(require_positive(area_um2, "area", "µm²"))


def _size_from_area(hull_area, area_um2: float, lo: float, what: str) -> float:
    """Solve hull_area(s) = area for the size s (hull_area increasing in s, s > lo)."""
    from scipy.optimize import brentq

    a = require_positive(area_um2, "area", "µm²")
    hi = max(2.0 * lo, 1.0)
    while hull_area(hi) < a:
        hi *= 2.0
    if hull_area(lo * (1 + 1e-9)) >= a:
        raise InputError(f"area: {a:g} µm² is too small for the {what} pattern with this arm width (needs > {hull_area(lo * (1 + 1e-9)):.4g} µm²)")
    return float(brentq(lambda s: hull_area(s) - a, lo * (1 + 1e-9), hi, xtol=1e-13, rtol=1e-15))


def _named(name, adhesive, outline=None, **params):

    return from_geometry(adhesive, outline, name=name, default_motor="isotropic", field=name,
                         params=tuple((k, float(v)) for k, v in params.items()))


def square(area_um2: float = DEFAULT_AREA_UM2, size_um: Optional[float] = None) -> Pattern:
    """Square [-a/2, a/2]², adhesive everywhere; ``size_um`` = side a (default √area).

    Examples
    --------
    >>> from optocell import square
    >>> round(square(400.0).cell_area_um2, 6)
    400.0
    """
    a = _sq_side(area_um2, size_um)
    return _named("square", _box(-a / 2, -a / 2, a / 2, a / 2), size_um=a)


def rectangle(area_um2: float = DEFAULT_AREA_UM2, size_um: Optional[float] = None, aspect: float = 2.0) -> Pattern:
    """Rectangle [-a/2, a/2] × [-b/2, b/2] with a = ``size_um`` (long side, along x) and
    b = a / ``aspect`` (aspect ≥ 1, default 2), adhesive everywhere; area = a²/aspect.

    Examples
    --------
    >>> from optocell import rectangle
    >>> rectangle(800.0, aspect=2.0).name
    'rectangle'
    """
    k = require_positive(aspect, "aspect")
    if k < 1.0:
        raise InputError(f"aspect: must be ≥ 1 (long side / short side; the long side is along x), got {aspect:g}")
    a = require_positive(size_um, "size", "µm") if size_um is not None else math.sqrt(require_positive(area_um2, "area", "µm²") * k)
    b = a / k
    return _named("rectangle", _box(-a / 2, -b / 2, a / 2, b / 2), size_um=a, aspect=k)


def triangle(area_um2: float = DEFAULT_AREA_UM2, size_um: Optional[float] = None) -> Pattern:
    """Equilateral triangle of side a = ``size_um``, centroid at the origin, one vertex on +y,
    adhesive everywhere; area = √3 a²/4.

    Examples
    --------
    >>> from optocell import triangle
    >>> round(triangle(1000.0).cell_area_um2)
    1000
    """
    import shapely

    a = require_positive(size_um, "size", "µm") if size_um is not None else math.sqrt(4.0 * require_positive(area_um2, "area", "µm²") / math.sqrt(3.0))
    rc = a / math.sqrt(3.0)  # circumradius
    pts = [(rc * math.cos(math.radians(t)), rc * math.sin(math.radians(t))) for t in (90.0, 210.0, 330.0)]
    return _named("triangle", shapely.Polygon(pts), size_um=a)


def _arm_width(w, limit, what, limit_text):
    w = require_positive(w, "arm_width", "µm")
    if not w < limit:
        raise InputError(f"arm_width: must be smaller than {limit_text} ({limit:.4g} µm) for the {what} pattern, got {w:g}")
    return w


def _radial_arm_pattern(name, geometry, area_um2, size_um, arm_width_um, limit_text) -> Pattern:
    """A pattern of arms of width w reaching radius s/2 (``geometry(s, w)`` → polygons), sized
    by ``size_um`` = s or by its convex-hull area (``area_um2``); w must stay below s/2."""
    import shapely

    w = require_positive(arm_width_um, "arm_width", "µm")

    def hull(s):
        return shapely.unary_union(geometry(s, w)).convex_hull.area

    s = require_positive(size_um, "size", "µm") if size_um is not None else _size_from_area(hull, area_um2, 2 * w, name)
    w = _arm_width(w, s / 2, name, limit_text)
    return _named(name, geometry(s, w), size_um=s, arm_width_um=w)


def _h_geometry(s, w):
    return [_box(-s / 2, -s / 2, -s / 2 + w, s / 2), _box(s / 2 - w, -s / 2, s / 2, s / 2), _box(-s / 2, -w / 2, s / 2, w / 2)]


def h(area_um2: float = DEFAULT_AREA_UM2, size_um: Optional[float] = None, arm_width_um: float = 5.0) -> Pattern:
    """H: two vertical bars x ≤ -s/2 + w and x ≥ s/2 - w and the cross-bar |y| ≤ w/2 inside the
    square [-s/2, s/2]² (s = ``size_um``, default √area; w = ``arm_width_um``, default 5 µm).
    Outline: the square (= convex hull). Adhesive area 2ws + (s - 2w)w (625 µm² for s = 45,
    w = 5).

    Examples
    --------
    >>> from optocell import h
    >>> h(1000.0).name
    'h'
    """
    s = _sq_side(area_um2, size_um)
    w = _arm_width(arm_width_um, s / 2, "h", "half the side")
    return _named("h", _h_geometry(s, w), size_um=s, arm_width_um=w)


def _l_geometry(s, w):
    return [_box(-s / 2, -s / 2, -s / 2 + w, s / 2), _box(-s / 2, -s / 2, s / 2, -s / 2 + w)]


def l(area_um2: float = DEFAULT_AREA_UM2, size_um: Optional[float] = None, arm_width_um: float = 5.0) -> Pattern:  # noqa: E743
    """L: a vertical bar -s/2 ≤ x ≤ -s/2 + w and a horizontal bar -s/2 ≤ y ≤ -s/2 + w of
    length s = ``size_um`` (bounding box [-s/2, s/2]², corner at lower left). Outline: the
    convex hull (pentagon, area s² - (s - w)²/2). Adhesive area 2ws - w².

    Examples
    --------
    >>> from optocell import l
    >>> l(1000.0).name
    'l'
    """
    w = require_positive(arm_width_um, "arm_width", "µm")
    if size_um is None:
        s = _size_from_area(lambda s: s * s - (s - w) ** 2 / 2, area_um2, w, "l")
    else:
        s = require_positive(size_um, "size", "µm")
    w = _arm_width(w, s, "l", "the arm length")
    return _named("l", _l_geometry(s, w), size_um=s, arm_width_um=w)


Y_ARM_ANGLES_DEG = (270.0, 30.0, 150.0)


def _y_geometry(s, w):
    from shapely import affinity

    arm = _box(0.0, -w / 2, s / 2, w / 2)
    return [affinity.rotate(arm, a, origin=(0.0, 0.0)) for a in Y_ARM_ANGLES_DEG]


def y(area_um2: float = DEFAULT_AREA_UM2, size_um: Optional[float] = None, arm_width_um: float = 5.0) -> Pattern:
    """Y: three arms of width w = ``arm_width_um`` from the origin to radius s/2 (s =
    ``size_um``, the diameter of the circle through the arm ends), along 270° (stem) and 30°,
    150° (upper arms), flat ends. Outline: the convex hull (a hexagon).

    Examples
    --------
    >>> from optocell import y
    >>> y(1000.0).name
    'y'
    """
    return _radial_arm_pattern("y", _y_geometry, area_um2, size_um, arm_width_um, "the arm length s/2")


def _crossbow_geometry(s, w):
    import shapely

    R = s / 2
    t = np.linspace(0.0, math.pi, ARC_STEPS // 2 + 1)
    outer = np.column_stack([R * np.cos(t), R * np.sin(t)])
    inner = np.column_stack([(R - w) * np.cos(t[::-1]), (R - w) * np.sin(t[::-1])])
    arc = shapely.Polygon(np.concatenate([outer, inner]))
    return [arc, _box(-w / 2, -R, w / 2, R - w / 2)]


def crossbow(area_um2: float = DEFAULT_AREA_UM2, size_um: Optional[float] = None, arm_width_um: float = 5.0) -> Pattern:
    """Crossbow: the bow, a half ring R - w ≤ r ≤ R over 0° ≤ φ ≤ 180° (R = s/2, s =
    ``size_um``; the arc is a polygon with a vertex every 2°), and the arrow, a vertical bar
    |x| ≤ w/2 from y = -R up into the bow. Outline: the convex hull (half disc on top, a
    triangle down to the arrow's tip).

    Examples
    --------
    >>> from optocell import crossbow
    >>> crossbow(1000.0).name
    'crossbow'
    """
    return _radial_arm_pattern("crossbow", _crossbow_geometry, area_um2, size_um, arm_width_um, "the radius s/2")


#: named patterns → (constructor, options it takes besides area_um2)
NAMED = {
    "disc": (disc, ()),
    "donut": (donut, ("inner_radius_um",)),
    "hazard": (hazard, ("arm_width_um", "outline")),
    "square": (square, ("size_um",)),
    "rectangle": (rectangle, ("size_um", "aspect")),
    "h": (h, ("size_um", "arm_width_um")),
    "crossbow": (crossbow, ("size_um", "arm_width_um")),
    "y": (y, ("size_um", "arm_width_um")),
    "l": (l, ("size_um", "arm_width_um")),
    "triangle": (triangle, ("size_um",)),
}
PATTERN_NAMES = tuple(NAMED)


def make_pattern(name: str, area_um2: float = DEFAULT_AREA_UM2, **kw) -> Pattern:
    """Pattern by name (one of :data:`PATTERN_NAMES`); options a pattern does not take are ignored
    when None and refused otherwise.

    Parameters
    ----------
    name : str
        One of :data:`PATTERN_NAMES` (``disc``, ``donut``, ``hazard``, ``h``, ``crossbow``, ...).
    area_um2 : float
        Projected cell area [µm²].
    **kw
        The pattern's own options (``inner_radius_um``, ``arm_width_um``, ``size_um``, ...).

    Returns
    -------
    Pattern

    Examples
    --------
    >>> from optocell import make_pattern
    >>> make_pattern("hazard", 1000.0, arm_width_um=5.0).kind
    'hazard'
    """
    if name not in NAMED:
        raise InputError(f"pattern: must be one of {', '.join(NAMED)}, got {name!r}")
    fn, allowed = NAMED[name]
    extra = [k for k, v in kw.items() if v is not None and k not in allowed]
    if extra:
        raise InputError(f"{extra[0].removesuffix('_um')}: not an option of the {name} pattern (it takes: {', '.join(allowed) or 'area only'})")
    return fn(area_um2, **{k: v for k, v in kw.items() if v is not None})
