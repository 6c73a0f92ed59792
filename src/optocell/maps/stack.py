"""From read maps to a map fit (issue 18, item 3): pattern, system, fit region, stacks.

:func:`prepare` turns a :class:`~optocell.tractionmaps.TractionMaps` (with its cell mask) and
the options into what :func:`optocell.maps.fit.fit_maps` needs:

* the pattern: traced from the cell mask (``maskgeometry.mask_pattern``: the mask is both the
  adhesive region and the outline, already in the map's frame, so no registration), or a given
  pattern placed by a registration (offset and rotation, given or fitted; the offset starts at
  the mask's centroid, else at the |T|-weighted centre of the map);
* the substrate as the TFM used it (E_s, ν_s, h_s). The foundation's L_c (Eq. 8) is the cell's
  equivalent diameter 2 √(A/π) (A: mask area, else the pattern's cell area). It enters only the
  Eq. 9 energy ``strain_energy_eq9_pJ``: the fit sets Y through l_p (Eq. 6) and compares
  tractions (or displacements through the finite-thickness forward), so σ_back and l_p do not
  depend on L_c;
* the mesh: resolving the smallest l_p of the trials (``optocell.mesh.build_mesh`` with
  ``lp_um`` = the lower end of the range, or the fixed l_p);
* the fit region: the given mask, else the cell mask grown by the resolution width
  (``resolution_um`` when given, else 5 µm; at least 2 pixels).

Stacks: every frame is fitted with l_p, the resolution and the pattern shared
(:func:`optocell.maps.fit.fit_maps` does it in one variable-projection problem);
:func:`sigma_table` gives σ_back(t) ± error per frame.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .. import gridmaps as gm
from ..errors import InputError
from .fit import MapData, MapFitSettings

log = logging.getLogger(__name__)

__all__ = ["Prepared", "prepare", "map_grid", "pattern_from_mask", "default_region", "sigma_table"]


@dataclass(frozen=True, eq=False)
class Prepared:
    data: MapData
    system: object
    registration: gm.Registration
    settings: MapFitSettings
    pattern_source: str  #: "mask" or the pattern's name
    L_c_um: float


def map_grid(maps) -> gm.Grid:
    """The :class:`~optocell.gridmaps.Grid` of a TractionMaps (x with the column, y up)."""
    ny, nx = maps.shape
    return gm.Grid(maps.origin_um[0], maps.pixel_um, nx, maps.origin_um[1], -maps.pixel_um, ny)


def pattern_from_mask(mask: np.ndarray, maps, name: str = "mask"):
    """The cell mask as a Pattern in the map's frame (adhesive region = outline = the mask).

    ``mask`` is at the map's resolution or at any resolution covering the same field of view
    (a mask drawn on the bead images): it is traced at its own resolution, so the outline is
    as sharp as the mask (at the map's 1-2 µm pixels a cell's outline is uncertain by a pixel,
    which biases σ_back and l_p by several % for a 600 µm² cell; tests/test_map_fit.py).

    The pixels' union (shapely, one box per run of a row) is simplified by half a pixel, like
    :func:`optocell.maskgeometry.mask_to_polygons` (which traces with scikit-image; its import costs
    seconds, this takes milliseconds); holes are filled, the largest component is kept.
    """
    import shapely

    from ..geometry import from_geometry

    m = np.asarray(mask, bool)
    ny, nx = maps.shape
    p = maps.pixel_um * nx / m.shape[1]  # the mask's own pixel, over the map's field of view
    x0 = maps.origin_um[0] - 0.5 * maps.pixel_um + 0.5 * p
    y0 = maps.origin_um[1] + 0.5 * maps.pixel_um - 0.5 * p
    boxes = []
    for i in np.flatnonzero(m.any(axis=1)):
        row = np.concatenate([[0], m[i].astype(np.int8), [0]])
        starts, stops = np.flatnonzero(np.diff(row) == 1), np.flatnonzero(np.diff(row) == -1)
        y_top, y_bot = y0 - (i - 0.5) * p, y0 - (i + 0.5) * p
        boxes += [shapely.box(x0 + (a - 0.5) * p, y_bot, x0 + (b - 0.5) * p, y_top) for a, b in zip(starts, stops)]
    geom = shapely.unary_union(boxes)
    parts = sorted(getattr(geom, "geoms", [geom]), key=lambda g: -g.area)
    if len(parts) > 1:
        log.warning("mask: %d components; the largest (%.4g µm²) is the cell", len(parts), parts[0].area)
    # 3/4 of a mask pixel (the staircase), at least 0.3 map pixel: sharper than the map
    # resolves, with few vertices (meshing and tagging cost grow with them)
    tol = max(0.75 * p, 0.3 * maps.pixel_um)
    cell = shapely.Polygon(parts[0].exterior).simplify(tol, preserve_topology=True)
    log.info("mask traced: %d vertices, %.4g µm² (mask pixels %.4g µm)", len(cell.exterior.coords) - 1, cell.area, p)
    return from_geometry(cell, cell, name=name, field="mask", default_motor="isotropic")


def default_region(mask: np.ndarray, pixel_um: float, resolution_um: Optional[float]) -> np.ndarray:
    from scipy import ndimage

    r = 5.0 if resolution_um is None else float(resolution_um)
    n = max(2, int(math.ceil(r / pixel_um)))
    yy, xx = np.mgrid[-n:n + 1, -n:n + 1]
    return ndimage.binary_dilation(mask, structure=(xx**2 + yy**2) <= n * n)


def _values(maps, compare: str) -> np.ndarray:
    if compare == "displacement":
        if not maps.has_displacement:
            raise InputError("compare: displacement needs maps with a displacement (u, v); these hold traction only")
        return np.stack([maps.ux_um, maps.uy_um], axis=1)
    return np.stack([maps.tx_kPa, maps.ty_kPa], axis=1)


def _start_offset(maps, mask) -> tuple:
    X, Y = maps.xy_um()
    if mask is not None:
        return float(X[mask].mean()), float(Y[mask].mean())
    w = np.nan_to_num(np.hypot(maps.tx_kPa, maps.ty_kPa)).mean(axis=0)
    return float((w * X).sum() / w.sum()), float((w * Y).sum() / w.sum())


def prepare(maps, settings: MapFitSettings, *, pattern=None, cell=None, mesh_size_um=None, mesh_grading=None,
            fit_region: Optional[np.ndarray] = None, offset_um=None, rotation_deg: float = 0.0,
            motor_spec: Optional[str] = None, outline_mask: Optional[np.ndarray] = None) -> Prepared:
    """Everything a fit of ``maps`` needs (module docstring). ``offset_um`` None: fitted for a
    given pattern; ``pattern`` None: traced from ``outline_mask`` (the mask file at its own
    resolution, covering the map's field of view), else from ``maps.mask``."""
    from ..params import Cell, Model, Substrate
    from ..system import build_system
    from .model import motor_mode

    mask = maps.mask
    if pattern is None and mask is None:
        raise InputError("mask: map fit needs a cell mask (or a pattern with `pattern`/`pattern_file`)")
    source = "mask" if pattern is None else pattern.name
    if pattern is None:
        if (offset_um is not None and offset_um != "fit") or (rotation_deg not in (0, 0.0, None) or settings.fit_rotation):
            raise InputError("offset: `offset` X,Y and `rotation` place a given `pattern`; the pattern traced from the "
                             "mask is already in the map's frame (`offset` fit refines its position)")
        pattern = pattern_from_mask(mask if outline_mask is None else outline_mask, maps)
        reg = gm.Registration((0.0, 0.0), 0.0)
        settings = _with(settings, fit_offset=offset_um == "fit" or settings.fit_offset)
    else:
        fitted = offset_um is None or offset_um == "fit"
        start = _start_offset(maps, mask) if fitted else offset_um
        reg = gm.Registration(start, rotation_deg if isinstance(rotation_deg, (int, float)) else 0.0)
        settings = _with(settings, fit_offset=fitted or settings.fit_offset)
    area = float(mask.sum()) * maps.pixel_um**2 if mask is not None else pattern.cell_area_um2
    L_c = 2.0 * math.sqrt(area / math.pi)
    h = settings.h_s_um if settings.h_s_um is not None and math.isfinite(float(settings.h_s_um)) else 1e12
    lp_mesh = settings.lp_um if settings.lp_um is not None else settings.lp_range_um[0]
    model = Model(cell or Cell(), Substrate(settings.E_s_kPa, settings.nu_s, h, L_c), lp=lp_mesh)
    mode = motor_mode(settings.motor)
    system = build_system(pattern, model, motor_spec if mode == "fixed" else "isotropic", mesh_size_um,
                          mesh_grading=mesh_grading)
    region = fit_region if fit_region is not None else (
        default_region(mask, maps.pixel_um, settings.resolution_um) if mask is not None else np.ones(maps.shape, bool))
    data = MapData(_values(maps, settings.compare), map_grid(maps), region, mask, maps.times_s)
    return Prepared(data, system, reg, settings, source, L_c)


def _with(settings: MapFitSettings, **kw) -> MapFitSettings:
    from dataclasses import replace

    return replace(settings, **kw)


def sigma_table(result, maps) -> dict:
    """Columns of ``sigma_t.csv``: time_s (or frame), sigma_back_kPa, sigma_back_kPa_err."""
    f = result.frames
    cols = {}
    if maps.times_s is not None:
        cols["time_s"] = np.asarray(maps.times_s, float)
    cols["frame"] = np.asarray(maps.frames, int)
    cols["sigma_back_kPa"] = np.asarray(f["sigma_back_kPa"], float)
    cols["sigma_back_kPa_err"] = np.asarray(f["sigma_back_kPa_err"], float)
    return cols
