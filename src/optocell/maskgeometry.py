"""Mask geometry: binary masks → polygons (µm, x right, y up) and → patterns.

:func:`mask_to_polygons` traces the 0.5 iso-line (scikit-image), :func:`mask_geometry` the pixel
edges (shapely; areas exact), :func:`mask_pattern` makes a :class:`~optocell.shapes.Pattern`
(:func:`optocell.geometry.from_geometry`). Coordinates: :mod:`optocell.pixelgrid`.
"""

from __future__ import annotations

import logging

import numpy as np

from .errors import InputError
from .imagefiles import check_mask, skimage_module
from .pixelgrid import Origin, PixelGrid

__all__ = ["polygon_area", "mask_to_polygons", "mask_geometry", "mask_pattern"]

log = logging.getLogger(__name__)


def polygon_area(xy: np.ndarray) -> float:
    """Signed area (shoelace) of an (N, 2) polygon; > 0 when counter-clockwise."""
    xy = np.asarray(xy, float)
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def mask_to_polygons(
    mask: np.ndarray,
    pixel_size_um: float,
    origin: Origin = "center",
    *,
    tolerance_px: float = 0.5,
    min_area_um2: float | None = None,
    with_holes: bool = False,
):
    """Outer contours of a binary mask as polygons in µm (x right, y up).

    The mask is padded by one empty pixel, its 0.5 iso-line is traced with
    ``skimage.measure.find_contours`` (so the outline runs along the pixel edges, corners cut
    by 1/8 px²) and simplified with ``approximate_polygon(tolerance=tolerance_px)``.

    Returns
    -------
    ``with_holes=False`` (default): ``list[np.ndarray]`` of outer polygons, each (N, 2) float,
    counter-clockwise, not closed (the first point is not repeated), largest first. Holes
    are **not** subtracted; if the mask has holes a warning is logged.

    ``with_holes=True``: ``list[tuple[outer, list[hole]]]``; holes are clockwise (N, 2)
    arrays assigned to the outer polygon that contains them.

    Components (and holes) with an area below ``min_area_um2`` (default: 10 pixel areas)
    are dropped as specks.
    """
    mask = check_mask(mask, field="mask")
    grid = PixelGrid(mask.shape, pixel_size_um, origin)
    p = grid.pixel_size_um
    if tolerance_px < 0:
        raise InputError(f"tolerance_px: must be >= 0, got {tolerance_px!r}")
    min_area = 10.0 * p * p if min_area_um2 is None else float(min_area_um2)
    outers, holes = _traced_rings(mask, grid, tolerance_px, min_area)
    if not outers:
        raise InputError(f"mask: no component larger than {min_area:g} µm² (min_area_um2)")
    outers.sort(key=lambda q: -abs(polygon_area(q)))
    log.info("mask_to_polygons: %d outer polygon(s), %d hole(s)", len(outers), len(holes))
    if not with_holes:
        if holes:
            log.warning("mask has %d hole(s); they are ignored (use with_holes=True to get them)", len(holes))
        return outers
    return _assign_holes(outers, holes)


def _traced_rings(mask: np.ndarray, grid: PixelGrid, tolerance_px: float, min_area: float) -> tuple:
    """(outer rings CCW, hole rings CW) in µm: the 0.5 iso-line of the mask padded by one empty
    pixel (``find_contours``), simplified at ``tolerance_px``, specks below ``min_area`` dropped."""
    measure = skimage_module("measure")
    padded = np.pad(mask.astype(np.float64), 1)
    outers, holes = [], []
    for c in measure.find_contours(padded, 0.5):
        if tolerance_px > 0:
            c = measure.approximate_polygon(c, tolerance=tolerance_px)
        if len(c) >= 2 and np.allclose(c[0], c[-1]):
            c = c[:-1]
        if len(c) < 3:
            continue
        x, y = grid.to_xy(c[:, 0] - 1.0, c[:, 1] - 1.0)  # undo the padding
        xy = np.column_stack([x, y])
        a = polygon_area(xy)
        if abs(a) < min_area:
            continue
        # find_contours (positive_orientation='low') traces outer boundaries clockwise in
        # (x, y-up) and holes counter-clockwise; flip both so outers are CCW, holes CW.
        (outers if a < 0 else holes).append(xy[::-1].copy())
    return outers, holes


def _assign_holes(outers: list, holes: list) -> list:
    """``[(outer, [holes inside it])]``: each hole goes to the smallest outer ring holding it."""
    from matplotlib.path import Path as MplPath

    result = [(o, []) for o in outers]
    paths = [MplPath(o) for o in outers]
    for h in holes:
        # a hole vertex lies on pixel edges strictly inside its outer polygon
        owners = [k for k, pth in enumerate(paths) if pth.contains_point(h[0])]
        if not owners:
            log.warning("hole with area %.3g µm² lies in no outer polygon; dropped", -polygon_area(h))
            continue
        k = min(owners, key=lambda k: abs(polygon_area(outers[k])))
        result[k][1].append(h)
    return result


def mask_geometry(mask: np.ndarray, pixel_size_um: float, origin: Origin = "center", *,
                  tolerance_px: float | None = None, min_area_um2: float | None = None):
    """The mask's region as one shapely (Multi)Polygon in µm, traced **along the pixel edges**
    (the union of the pixel squares, collinear vertices merged): a mask of N pixels has area
    N·px² exactly, rectangles stay rectangles, holes are kept (ring masks stay rings).

    Components and holes below ``min_area_um2`` (default: 10 pixel areas) are dropped as
    specks. ``tolerance_px`` > 0 uses the smoothed iso-line contour of
    :func:`mask_to_polygons` instead (corners cut; Douglas-Peucker at that tolerance).
    """
    import shapely

    if tolerance_px:
        comps = mask_to_polygons(mask, pixel_size_um, origin, tolerance_px=tolerance_px, min_area_um2=min_area_um2,
                                 with_holes=True)
        polys = []
        for outer, holes in comps:
            g = shapely.Polygon(outer, holes)
            if not g.is_valid:
                g = shapely.make_valid(g)
            polys.extend(q for q in shapely.get_parts(g) if q.geom_type == "Polygon" and q.area > 0)
        return shapely.unary_union(polys)
    mask = check_mask(mask, field="mask")
    grid = PixelGrid(mask.shape, pixel_size_um, origin)
    p = grid.pixel_size_um
    min_area = 10.0 * p * p if min_area_um2 is None else float(min_area_um2)
    union = shapely.union_all(_pixel_boxes(mask, grid))
    keep = []
    for g in shapely.get_parts(union):
        if g.geom_type != "Polygon" or g.area < min_area:
            continue
        holes = [r for r in g.interiors if shapely.Polygon(r).area >= min_area]
        keep.append(shapely.simplify(shapely.Polygon(g.exterior, holes), 0.0))  # drops collinear vertices only
    if not keep:
        raise InputError(f"mask: no component larger than {min_area:g} µm² (min_area_um2)")
    log.info("mask_geometry: %d component(s) traced along pixel edges, %.6g µm²", len(keep), sum(g.area for g in keep))
    return shapely.union_all(keep)


def _pixel_boxes(mask: np.ndarray, grid: PixelGrid):
    """The mask as axis-aligned boxes in µm: horizontal runs of each row, runs repeated in the
    next rows merged into one taller box (pixel (r, c) spans its centre ± px/2)."""
    import shapely

    x0, y0 = grid._offset()
    p = grid.pixel_size_um
    open_runs: dict = {}  # (first col, end col) -> first row
    boxes = []
    H = mask.shape[0]
    for r in range(H + 1):
        runs = set()
        if r < H:
            d = np.diff(np.concatenate(([0], mask[r].astype(np.int8), [0])))
            runs = set(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()))
        for run in [k for k in open_runs if k not in runs]:
            r0 = open_runs.pop(run)
            boxes.append((x0 + (run[0] - 0.5) * p, y0 - (r - 0.5) * p, x0 + (run[1] - 0.5) * p, y0 - (r0 - 0.5) * p))
        for run in runs:
            open_runs.setdefault(run, r)
    b = np.array(boxes, float)
    return shapely.box(b[:, 0], b[:, 1], b[:, 2], b[:, 3])


def mask_pattern(mask: np.ndarray, pixel_size_um: float, outline_mask: np.ndarray | None = None, origin: Origin = "center",
                 *, name: str = "mask", field: str = "--pattern-image"):
    """A :class:`~optocell.shapes.Pattern` from an adhesive mask (holes kept) and an optional
    outline mask (default outline: the convex hull of the adhesive region).

    Adhesive pixels outside the outline mask are clipped off (logged): both masks are traced
    independently, so their contours may differ by a fraction of a pixel.
    """
    from .geometry import from_geometry

    adh = mask_geometry(mask, pixel_size_um, origin)
    outline = None
    if outline_mask is not None:
        check_mask(outline_mask, field="outline mask", shape=np.asarray(mask).shape)
        og = mask_geometry(outline_mask, pixel_size_um, origin)
        parts = sorted(getattr(og, "geoms", [og]), key=lambda g: -g.area)
        outline = parts[0]
        if len(parts) > 1:
            log.warning("outline mask has %d components; using the largest (%.4g µm²)", len(parts), outline.area)
        outside = adh.difference(outline).area
        if outside > 0:
            log.info("clipping %.4g µm² of the adhesive region outside the outline mask", outside)
            adh = adh.intersection(outline)
    return from_geometry(adh, outline, name=name, field=field, default_motor="isotropic")
