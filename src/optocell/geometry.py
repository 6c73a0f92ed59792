"""Pattern geometry with shapely: build a :class:`~optocell.shapes.Pattern` from polygons
(union of overlapping pieces, holes, validity) and turn any pattern back into polygons.

This is the one place that does polygon algebra; it uses shapely (≥ 2.0) rather than
hand-written code. Coordinates are µm.

* :func:`from_geometry` — adhesive region (a shapely Polygon/MultiPolygon, or a list of
  them, holes allowed, overlaps merged) inside a cell outline (default: the convex hull of
  the adhesive region) → a ``Pattern`` of kind ``"polygons"``;
* :func:`pattern_geometry` — a pattern's adhesive region and outline as shapely geometry
  (curved patterns — disc, donut, hazard — as polygons with vertices every ≤ 1° of arc);
* :func:`check_geometry` — the validity test used for every user geometry.

Invalid input (self-intersecting rings, empty regions, an adhesive region sticking out of the
outline, an outline that is not one polygon) raises one :class:`~optocell.InputError`
naming ``field``.
"""

from __future__ import annotations

import logging
import math
from typing import Iterable, Optional, Union

import numpy as np

from .errors import InputError
from .shapes import AnnularSector, Circle, Pattern, Polygon

__all__ = ["OUTSIDE_TOL", "MERGE_TOL", "ARC_VERTICES", "FAR_UM", "check_geometry", "from_geometry",
           "polygons_to_geometry", "pattern_geometry", "geometry_pattern", "Geometry"]

log = logging.getLogger(__name__)

#: relative area by which the adhesive region may stick out of the outline (round-off)
OUTSIDE_TOL = 1e-9
#: vertices closer than this [µm] are merged (far below any mesh size)
MERGE_TOL = 1e-6
#: polygonisation of arcs in :func:`pattern_geometry`: vertices per full turn
ARC_VERTICES = 360
#: a pattern whose bounding-box centre lies farther than this from the origin [µm] is moved to
#: it (the offset is recorded as ``offset_x_um``/``offset_y_um``): at 1e7 µm shapely's
#: predicates lose the vertices of a 30-µm square (half its area was kept)
FAR_UM = 1e4


def _shapely():
    import shapely

    return shapely


def check_geometry(geom, field: str, what: str = "geometry"):
    """Return ``geom`` if it is a valid, non-empty polygonal geometry, else raise InputError."""
    shp = _shapely()
    from shapely.validation import explain_validity

    if geom is None or geom.is_empty:
        raise InputError(f"{field}: {what} is empty")
    if geom.geom_type not in ("Polygon", "MultiPolygon"):
        raise InputError(f"{field}: {what} must be a Polygon or MultiPolygon, got {geom.geom_type}")
    coords = shp.get_coordinates(geom)
    if not np.all(np.isfinite(coords)):
        raise InputError(f"{field}: {what} has non-finite coordinates")
    # a MultiPolygon whose parts overlap is invalid in the OGC sense but means their union:
    # check every part on its own (the union is taken by the caller)
    for i, part in enumerate(shp.get_parts(geom)):
        if not part.is_valid:
            where = f" part {i}" if geom.geom_type == "MultiPolygon" else ""
            raise InputError(f"{field}: {what}{where} is invalid ({explain_validity(part)}); rings must not self-intersect")
    if not geom.area > 0:
        raise InputError(f"{field}: {what} has zero area")
    return geom


def _union(pieces, field: str):
    shp = _shapely()
    if not isinstance(pieces, (list, tuple)):
        pieces = [pieces]
    if not pieces:
        raise InputError(f"{field}: the adhesive region is empty (no polygon given)")
    for i, g in enumerate(pieces):
        check_geometry(g, field, f"adhesive piece {i}" if len(pieces) > 1 else "adhesive region")
    merged = shp.unary_union(list(pieces))
    return _polygonal(merged)


def _polygonal(geom):
    """Keep only the polygonal part of a geometry (a union can return a GeometryCollection)."""
    shp = _shapely()
    polys = [g for g in shp.get_parts(geom) if g.geom_type in ("Polygon", "MultiPolygon") and g.area > 0]
    return shp.unary_union(polys) if polys else shp.Polygon()


def _tiny(ring_or_polygon) -> bool:
    """True for a feature narrower than the vertex merge tolerance (mean width < 2·MERGE_TOL)."""
    shp = _shapely()
    g = ring_or_polygon if ring_or_polygon.geom_type == "Polygon" else shp.Polygon(ring_or_polygon)
    x0, y0, x1, y1 = g.bounds
    return not g.area > 2 * MERGE_TOL * max(x1 - x0, y1 - y0, MERGE_TOL)


def _drop_tiny(geom, field: str, what: str):
    """``geom`` without parts and holes below the merge tolerance (noted in the log); an
    InputError naming ``field`` if nothing is left."""
    shp = _shapely()
    parts, removed = [], 0
    for g in shp.get_parts(geom):
        if _tiny(g):
            removed += 1
            continue
        holes = [r for r in g.interiors if not _tiny(r)]
        removed += len(g.interiors) - len(holes)
        parts.append(shp.Polygon(g.exterior, holes) if len(holes) != len(g.interiors) else g)
    if not parts:
        raise InputError(f"{field}: {what} is narrower than {MERGE_TOL:g} µm (the vertex merge tolerance); "
                         "coordinates are in µm")
    if removed:
        log.warning("%s: removed %d feature(s) of %s narrower than %g µm (pieces, islands or holes below the "
                    "vertex merge tolerance)", field, removed, what, MERGE_TOL)
        return shp.unary_union(parts)
    return geom


def _to_polygons(geom) -> tuple:
    """Shapely (Multi)Polygon → tuple of :class:`~optocell.shapes.Polygon` with holes."""
    shp = _shapely()
    from shapely.geometry.polygon import orient

    out = []
    for g in shp.get_parts(geom):
        # merge vertices closer than MERGE_TOL (the mesher cannot build shorter edges), drop
        # collinear ones, and fix the vertex order so equal regions give equal patterns
        try:
            g = shp.remove_repeated_points(g, MERGE_TOL).simplify(0.0)
        except shp.errors.GEOSException:
            g = shp.Polygon()
        if not g.is_valid or g.geom_type != "Polygon":
            raise InputError(f"pattern: a piece of the region is degenerate at the {MERGE_TOL:g} µm scale")
        g = orient(shp.normalize(g), 1.0)
        ext = np.asarray(g.exterior.coords)[:-1]
        holes = tuple(np.asarray(r.coords)[:-1] for r in g.interiors)
        out.append(Polygon(tuple(map(tuple, ext.tolist())), tuple(tuple(map(tuple, h.tolist())) for h in holes)))
    return tuple(out)


def from_geometry(adhesive, outline=None, *, name: str = "polygons", default_motor: str = "isotropic",
                  field: str = "pattern", params: Iterable = ()) -> Pattern:
    """A pattern from shapely geometry (µm): ``adhesive`` (a Polygon/MultiPolygon or a list of
    them; overlaps are merged, holes kept) inside ``outline`` (one Polygon; default: the convex
    hull of the adhesive region, i.e. the projected area the cell spreads over).

    ``params`` are extra ``(key, value)`` pairs recorded in ``Pattern.params`` (e.g. the size
    options of a named pattern).

    Examples
    --------
    >>> from shapely.geometry import box
    >>> from optocell import from_geometry
    >>> round(from_geometry(box(-10, -10, 10, 10)).cell_area_um2, 6)
    400.0
    """
    shp = _shapely()
    adhesive, outline, offset = _centred(adhesive, outline)
    adh = _union(adhesive, field)
    if adh.is_empty:
        raise InputError(f"{field}: the adhesive region is empty")
    adh = _drop_tiny(adh, field, "the adhesive region")
    if outline is None:
        out = adh.convex_hull
    else:
        out = outline
        if isinstance(out, Polygon):
            out = shp.Polygon(out.points, out.holes)
        elif isinstance(out, Circle):
            out = shp.Point(out.cx, out.cy).buffer(out.r, quad_segs=ARC_VERTICES // 4)
        check_geometry(out, field, "outline")
        out = _drop_tiny(out, field, "the outline")
        if out.geom_type == "MultiPolygon" and len(shp.get_parts(out)) == 1:
            out = shp.get_parts(out)[0]
        if out.geom_type != "Polygon":
            raise InputError(f"{field}: outline must be one polygon, got a {out.geom_type} of {len(shp.get_parts(out))} parts")
    outside = adh.difference(out).area
    if outside > OUTSIDE_TOL * adh.area:
        raise InputError(f"{field}: {outside:.4g} µm² of the adhesive region lies outside the outline")
    (outline_poly,) = _to_polygons(out)
    adh_polys = _to_polygons(adh)
    p = dict(params)
    if offset != (0.0, 0.0):
        p["offset_x_um"], p["offset_y_um"] = offset
    p.setdefault("area_um2", float(out.area))
    p["adhesive_area_um2"] = float(adh.area)
    return Pattern(name, "polygons", outline_poly, adh_polys, (), ("cell",), default_motor, tuple(sorted(p.items())))


def _centred(adhesive, outline):
    """``(adhesive, outline, (ox, oy))`` moved by −(ox, oy) if the pattern lies beyond
    :data:`FAR_UM` of the origin (else unchanged, offset (0, 0)); coordinates must be finite."""
    shp = _shapely()
    from shapely import affinity

    pieces = list(adhesive) if isinstance(adhesive, (list, tuple)) else [adhesive]
    if isinstance(outline, Polygon):
        outline = shp.Polygon(outline.points, outline.holes)
    elif isinstance(outline, Circle):
        outline = shp.Point(outline.cx, outline.cy).buffer(outline.r, quad_segs=ARC_VERTICES // 4)
    geoms = [g for g in pieces + [outline] if g is not None and hasattr(g, "bounds") and not g.is_empty]
    if not geoms:
        return adhesive, outline, (0.0, 0.0)
    b = np.array([g.bounds for g in geoms], dtype=float)
    if not np.all(np.isfinite(b)):
        return adhesive, outline, (0.0, 0.0)  # refused by check_geometry, naming the field
    ox = 0.5 * (b[:, 0].min() + b[:, 2].max())
    oy = 0.5 * (b[:, 1].min() + b[:, 3].max())
    if math.hypot(ox, oy) <= FAR_UM:
        return adhesive, outline, (0.0, 0.0)
    move = lambda g: g if g is None else affinity.translate(g, -ox, -oy)  # noqa: E731
    return [move(g) for g in pieces], move(outline), (float(ox), float(oy))


def polygons_to_geometry(polys: Iterable[Polygon]):
    """Union of :class:`~optocell.shapes.Polygon` shapes as one shapely geometry."""
    shp = _shapely()
    return shp.unary_union([shp.Polygon(p.points, p.holes) for p in polys])


def _shape_geometry(s):
    shp = _shapely()
    if isinstance(s, Polygon):
        return shp.Polygon(s.points, s.holes)
    if isinstance(s, Circle):
        return shp.Point(s.cx, s.cy).buffer(s.r, quad_segs=ARC_VERTICES // 4)
    if isinstance(s, AnnularSector):
        n = max(2, int(math.ceil(2 * s.half_width / (2 * math.pi) * ARC_VERTICES)))
        t = np.linspace(s.phi_center - s.half_width, s.phi_center + s.half_width, n + 1)
        outer = np.column_stack([s.r_out * np.cos(t), s.r_out * np.sin(t)])
        inner = np.column_stack([s.r_in * np.cos(t[::-1]), s.r_in * np.sin(t[::-1])])
        return shp.Polygon(np.concatenate([outer, inner]))
    raise TypeError(f"no geometry for shape {type(s).__name__}")


def pattern_geometry(pattern: Pattern):
    """``(adhesive, outline)`` of ``pattern`` as shapely geometry (arcs polygonised, see module doc).

    Examples
    --------
    >>> from optocell import pattern_geometry, square
    >>> adhesive, outline = pattern_geometry(square(400.0))
    >>> round(adhesive.area, 6), round(outline.area, 6)
    (400.0, 400.0)
    """
    shp = _shapely()
    outline = _shape_geometry(pattern.outline)
    if pattern.kind == "disc":
        return outline, outline
    if pattern.kind == "donut":
        inner = _shape_geometry(Circle(pattern.param("inner_radius_um")))
        return outline.difference(inner), outline
    adh = shp.unary_union([_shape_geometry(s) for s in pattern.adhesive_shapes])
    return _polygonal(adh.intersection(outline)), outline


def geometry_pattern(pattern: Pattern, name: Optional[str] = None, default_motor: Optional[str] = None) -> Pattern:
    """``pattern`` rebuilt as a polygon pattern (what an exported file describes)."""
    adh, out = pattern_geometry(pattern)
    return from_geometry(adh, out, name=name or pattern.name, default_motor=default_motor or pattern.default_motor)


Geometry = Union["shapely.Polygon", "shapely.MultiPolygon"]  # noqa: F821 (documentation alias)
