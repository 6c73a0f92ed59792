"""gmsh → triangle mesh with tagged regions, conforming to every interface.

The cell outline is fragmented (OpenCASCADE boolean fragments) with every adhesive shape,
every motor-region boundary and the photoactivation region, so no triangle straddles an
interface. Each triangle is then classified by its centroid with the pattern's exact
predicates (Eq. 28 for the hazard), which gives per-element tags:

* ``adhesive`` — Y ≠ 0 on this triangle;
* ``motor_region`` — index into ``pattern.motor_regions``;
* ``pa`` — inside the photoactivation region (all True when PA is global).

The same tags are written as gmsh physical groups (``adhesive``, ``non_adhesive``, one per
motor region, ``pa``) and as XDMF cell data. Meshes are cached by their inputs, in-process and
on disk (:mod:`optocell.cache`: ``$OPTOCELL_CACHE_DIR``, default ``~/.cache/optocell``, ``off``
disables it; entries are checksummed and rebuilt when they fail verification).
"""

from __future__ import annotations

import functools
import hashlib
import logging
import math
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Union

import numpy as np

from .errors import InputError, require_positive
from .shapes import AnnularSector, Circle, Pattern, Polygon, Segment

__all__ = ["DEFAULT_MESH_SIZE_UM", "MESHER_VERSION", "DEFAULT_GRADING", "LP_ELEMENT_FACTOR", "LP_BAND", "LP_SLOPE",
           "HalfPlane", "PARegion", "Mesh", "build_mesh", "plan_mesh", "CURVE_FACTOR", "CURVE_LIMIT", "CURVE_MIN_H_UM",
           "min_curve_radius", "n_vertices", "mesh_sizes", "expected_boundary_error", "warn_coarse", "estimate_mesh",
           "write_msh", "export_npz"]

log = logging.getLogger(__name__)

#: default element size at boundaries [µm]: with the default grading, U_s within 1.5e-4 and u_r(r)
#: within 4.9e-4 (of max|u|) of the analytic disc (1000 µm², l_p 4 µm; measured by
#: tests/test_core_fe_disc.py), 6.8k DOFs
DEFAULT_MESH_SIZE_UM = 0.7
_MESHER_VERSION = "3"
#: version of the mesher's output (part of every mesh and result cache key)
MESHER_VERSION = _MESHER_VERSION
#: default grading: elements grow from h at every boundary/interface to GRADING·h in the
#: interior, where the displacement (∝ I1(r/l_p)) is smooth and small
DEFAULT_GRADING = 3.0
_gmsh_lock = threading.Lock()
#: l_p-resolved default mesh: where LP_ELEMENT_FACTOR·l_p is below the default size, the
#: elements at every boundary/interface are LP_ELEMENT_FACTOR·l_p, kept so out to LP_BAND·l_p
#: (the boundary layer of the foundation, ∝ exp(-d/l_p)), then graded (slope 0.3) to the
#: default interior size. Chosen from the disc error table in benchmarks/boundary_layer.py;
#: l_p ≥ DEFAULT_MESH_SIZE_UM / LP_ELEMENT_FACTOR (1.4 µm; the paper's cases are 2.65-4.62 µm)
#: keeps the default mesh exactly.
LP_ELEMENT_FACTOR = 0.5
LP_BAND = 1.0
#: slope of the element size away from the boundaries (size grows 0.3 µm per µm); steeper
#: (LP_SLOPE) beyond the band of an l_p-resolved mesh, where the solution has decayed
_SLOPE = 0.3
LP_SLOPE = 0.5


@dataclass(frozen=True)
class HalfPlane:
    """Photoactivation half-plane {x : n·x ≤ offset}, n = (cos θ, sin θ).

    Examples
    --------
    >>> from optocell import HalfPlane
    >>> HalfPlane(0.0, 0.0).angle_deg
    0.0
    """

    angle_deg: float
    offset_um: float = 0.0

    def contains(self, xy: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        t = math.radians(self.angle_deg)
        return math.cos(t) * xy[0] + math.sin(t) * xy[1] <= self.offset_um + tol


PARegion = Union[Circle, Polygon, HalfPlane]


@dataclass(frozen=True, eq=False)
class Mesh:
    """Linear triangle mesh (P2 elements are built on it) with per-triangle region tags."""

    points: np.ndarray  # (N, 2) µm
    triangles: np.ndarray  # (M, 3) vertex indices, counter-clockwise
    adhesive: np.ndarray  # (M,) bool
    motor_region: np.ndarray  # (M,) int
    pa: np.ndarray  # (M,) bool
    region_names: tuple
    mesh_size_um: float
    key: str
    grading: float = 1.0
    refine: Optional[tuple] = None  #: (interior size [µm], band width [µm], slope) of an l_p-resolved mesh

    @property
    def n_triangles(self) -> int:
        return len(self.triangles)

    @property
    def areas(self) -> np.ndarray:
        p = self.points[self.triangles]
        return 0.5 * np.abs(_cross2(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]))

    @property
    def cell_area_um2(self) -> float:
        return float(self.areas.sum())

    @property
    def adhesive_area_um2(self) -> float:
        return float(self.areas[self.adhesive].sum())

    @functools.cached_property
    def skfem(self):
        from skfem import MeshTri

        return MeshTri(np.ascontiguousarray(self.points.T), np.ascontiguousarray(self.triangles.T))


# --------------------------------------------------------------------------------------


def _cross2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """z-component of the cross product of 2D vectors (rows)."""
    return a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]


def _pa_key(pa: Optional[PARegion]) -> str:
    return "none" if pa is None else repr(pa)


def _gmsh_version() -> str:
    """gmsh's version without importing it (importing gmsh costs ~0.2 s on a cache hit)."""
    try:
        from .versions import dist_version

        found = dist_version("gmsh")
        if found is None:
            raise LookupError("gmsh")
        return found
    except Exception:  # not installed as a distribution (e.g. a system gmsh): ask the module
        import gmsh

        return gmsh.__version__


def _mesh_arrays_ok(z: dict) -> dict:
    """Shape/range checks of cached mesh arrays (on top of the cache checksum)."""
    pts, tri = np.asarray(z["points"]), np.asarray(z["triangles"])
    if pts.ndim != 2 or pts.shape[1] != 2 or not np.all(np.isfinite(pts)):
        raise ValueError("points must be a finite (N, 2) array")
    if tri.ndim != 2 or tri.shape[1] != 3 or tri.dtype.kind not in "iu" or tri.min() < 0 or tri.max() >= len(pts):
        raise ValueError("triangles must index the points")
    return {"points": pts, "triangles": tri}


@functools.lru_cache(maxsize=32)
def _build_cached(pattern: Pattern, h: float, pa_region: Optional[PARegion], grading: float = 1.0,
                  refine: Optional[tuple] = None) -> Mesh:
    from .cache import load_or_build

    pkey, pa, ref = pattern.key(), _pa_key(pa_region), "none" if refine is None else repr(refine)
    parts = [_MESHER_VERSION, _gmsh_version(), pkey, h, pa, grading, ref]  # the disk-cache key
    ident = [_MESHER_VERSION, parts[1], pkey, repr(h), pa, repr(grading)] + ([] if refine is None else [ref])
    key = hashlib.sha256("|".join(ident).encode()).hexdigest()[:20]  # Mesh.key: the same inputs

    def build() -> dict:
        from .resources import long_task, mesh_seconds

        est = mesh_seconds(estimate_mesh(pattern, h, grading, refine, pa_region), n_vertices(pattern))
        with long_task(f"meshing {pattern.name}", est):  # a progress display (CLI) when estimated > 2 s
            points, triangles = _gmsh_triangulate(pattern, h, pa_region, grading, refine=refine)
        return {"points": points, "triangles": triangles}

    z = load_or_build("mesh", parts, build, decode=_mesh_arrays_ok,
                      describe=f"{pattern.name} h={h:g} um grading={grading:g} pa={pa}"
                               + ("" if refine is None else f" refine={ref}"))
    return _tag(pattern, z["points"], z["triangles"], pa_region, h, key, grading, refine)


def build_mesh(pattern: Pattern, mesh_size_um: Optional[float] = None, pa_region: Optional[PARegion] = None,
               grading: Optional[float] = None, lp_um: Optional[float] = None) -> Mesh:
    """Mesh ``pattern`` with element size ``mesh_size_um`` (default ``DEFAULT_MESH_SIZE_UM`` = 0.7 µm) at every boundary.

    Elements grow linearly (slope 0.3) with the distance from the cell edge and from every
    interface, up to ``grading × mesh_size_um`` (default 3) in the interior; ``grading=1``
    gives a uniform mesh.

    ``lp_um`` (the force penetration length): the default mesh resolves the boundary layer,
    boundary elements ``min(0.7 µm, 0.5 l_p)`` out to ``l_p`` from every boundary, then
    graded (slope 0.5) to the default interior size (see :func:`mesh_sizes`). An explicit ``mesh_size_um``
    coarser than that is used as given, with a warning of the expected error.

    ``pa_region`` (a :class:`Circle`, :class:`Polygon` or :class:`HalfPlane` in µm) is embedded
    as well, for local photoactivation. The size of the mesh is estimated first and refused
    (:class:`InputError`, with the estimate and the limit) if it would not fit in memory,
    unless inside :func:`optocell.resources.allow_large`.

    Examples
    --------
    >>> from optocell import build_mesh, disc
    >>> m = build_mesh(disc(300.0), 3.0)
    >>> m.mesh_size_um, abs(m.cell_area_um2 / 300.0 - 1) < 0.02  # polygonal boundary
    (3.0, True)
    """
    h, g, refine = plan_mesh(pattern, mesh_size_um, pa_region, grading, lp_um)
    if mesh_size_um is not None and lp_um is not None:
        warn_coarse(h, lp_um, g)
    return _build_cached(pattern, float(h), pa_region, float(g), refine)


def plan_mesh(pattern: Pattern, mesh_size_um: Optional[float] = None, pa_region: Optional[PARegion] = None,
              grading: Optional[float] = None, lp_um: Optional[float] = None) -> tuple:
    """Every check of :func:`build_mesh` without meshing → ``(h, grading, refine)``: the sizes
    (:func:`mesh_sizes`), the size bound (h ≤ half the cell radius) and the memory estimate
    (:func:`estimate_mesh`, refused beyond the machine). ``validate-config`` runs it too."""
    g = DEFAULT_GRADING if grading is None else require_positive(grading, "grading")
    if g < 1.0:
        raise InputError(f"grading: must be ≥ 1 (interior size / boundary size), got {g:g}")
    if mesh_size_um is not None:
        require_positive(mesh_size_um, "mesh_size", "µm")
    h, refine = mesh_sizes(mesh_size_um, g, lp_um)
    rc = min_curve_radius(pattern)
    if mesh_size_um is None and rc is not None and h > CURVE_LIMIT * rc:
        # small curved cells: straight boundary elements lose ~0.16 (h/r)² of U_s (disc of 10 µm²
        # at 0.7 µm: -2.4 %), so the default mesh follows the curvature (h = CURVE_FACTOR·r)
        h = max(CURVE_FACTOR * rc, CURVE_MIN_H_UM)  # (not below 50 nm: such a cell is refused by the size bound)
        refine = None if refine is None or refine[0] <= h else (refine[0], max(refine[1], 1.5 * h), refine[2])
    R = math.sqrt(pattern.cell_area_um2 / math.pi)
    if h > R / 2:
        raise InputError(f"mesh_size: must be at most {R / 2:.3g} µm (half the cell radius) for this pattern, got {h:g}")
    from .resources import check_mesh_memory, check_mesh_time

    est = estimate_mesh(pattern, h, g, refine, pa_region)
    check_mesh_memory(est)
    check_mesh_time(est, n_vertices(pattern))
    return h, g, refine


#: the default mesh of a cell whose curved outline has radius r uses boundary elements of
#: CURVE_FACTOR·r where its size exceeds CURVE_LIMIT·r (cells below ~1000 µm²; larger cells
#: keep the default mesh): isotropic disc U_s against `optocell analytic`, measured at the
#: default mesh: 10 / 30 / 100 / 300 µm² -2.9e-4 / -2.7e-4 / -2.1e-4 / -1.4e-4 (was -2.4e-2 /
#: -1.5e-2 / -3.6e-3 / -8.1e-4), ~9 800 DOFs each; 1000 µm² unchanged at -1.5e-4
CURVE_FACTOR = 0.03
CURVE_LIMIT = 0.04
#: the smallest boundary element the default mesh refines to [µm] (a disc of 10 µm² needs 0.054)
CURVE_MIN_H_UM = 0.05


def min_curve_radius(pattern: Pattern) -> Optional[float]:
    """The radius of the cell outline where it is a circle [µm] (None: straight edges): the
    boundary layer of the traction lies along it."""
    return pattern.outline.r if isinstance(pattern.outline, Circle) else None


def n_vertices(pattern: Pattern) -> int:
    """Polygon vertices of a pattern (outline, adhesive pieces and their holes): each is a gmsh curve end."""
    pts = set()
    for s in [pattern.outline] + list(pattern.adhesive_shapes):
        if isinstance(s, Polygon):
            for ring in (s.points,) + tuple(getattr(s, "holes", ()) or ()):
                pts.update(map(tuple, ring))
    return len(pts)  # shared by the outline and the adhesive pieces: counted once


def _slender_triangles(pattern: Pattern, h: float) -> float:
    """Extra elements forced by polygons narrower than ``h`` (mean width 2·area/perimeter):
    gmsh fills such a strip with elements of about its width."""
    extra = 0.0
    for s in [pattern.outline] + list(pattern.adhesive_shapes):
        if not isinstance(s, Polygon):
            continue
        p = np.asarray(s.points, float)
        x, y = p[:, 0], p[:, 1]
        area = 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
        perim = float(np.sum(np.hypot(*(np.roll(p, -1, axis=0) - p).T)))
        w = 2.0 * area / perim if perim > 0 else h
        if 0 < w < h:
            extra += area / w**2 - area / h**2
    return extra


def mesh_sizes(mesh_size_um: Optional[float], grading: float, lp_um: Optional[float]) -> tuple:
    """``(boundary size h, refine)``: ``refine = (interior size, band width [µm], slope)`` for the
    l_p-resolved default mesh, ``None`` for the plain graded mesh of size ``h``."""
    if mesh_size_um is not None:
        return float(mesh_size_um), None
    h = DEFAULT_MESH_SIZE_UM
    if lp_um is None or grading <= 1.0 or LP_ELEMENT_FACTOR * float(lp_um) >= h:
        return h, None
    hb = LP_ELEMENT_FACTOR * float(lp_um)
    return hb, (h * grading, max(1.5 * hb, LP_BAND * float(lp_um)), LP_SLOPE)


def expected_boundary_error(h_um: float, lp_um: float) -> float:
    """Expected relative U_s error of the isotropic disc for boundary elements of size ``h_um``
    (measured, benchmarks/boundary_layer.py: |error| vs h/l_p, graded default meshes)."""
    x = float(h_um) / float(lp_um)
    xs, es = zip(*_ERROR_TABLE)
    return float(np.exp(np.interp(x, xs, np.log(es))))


#: (h/l_p, |relative U_s error|): upper envelope of the disc errors measured with forced graded
#: meshes at r0/l_p = 10-100 (benchmarks/boundary_layer.py --coarse; h/l_p = 39 is the -50 %
#: of the 0.7 µm mesh measured at r0/l_p = 1000)
_ERROR_TABLE = ((0.1, 1e-5), (0.5, 2e-4), (1.0, 1e-3), (2.0, 1e-2), (4.0, 6.5e-2), (8.0, 0.14), (39.0, 0.5))


def warn_coarse(h_um: float, lp_um: float, grading: float) -> None:
    """Warn when the boundary elements are too coarse for the boundary layer (∝ exp(-d/l_p))."""
    if h_um <= LP_ELEMENT_FACTOR * lp_um:
        return
    err = expected_boundary_error(h_um, lp_um)
    if err > 1.05e-3:  # the 1e-3 of the analytic-disc check (h/l_p > 1)
        log.warning("mesh_size: %.3g µm is coarse against l_p = %.3g µm (h/l_p = %.3g): expected strain-energy "
                    "error ~%.1e (disc, measured); omit `mesh_size` for a mesh that resolves l_p",
                    h_um, lp_um, h_um / lp_um, err)


def estimate_mesh(pattern: Pattern, h: float, grading: float, refine: Optional[tuple] = None,
                  pa_region: Optional[PARegion] = None) -> dict:
    """Triangles and P2 DOFs of a mesh before meshing, from the size field and the curve length.

    Band of width ``d`` along the curves (total length L): ``L ∫ dd / s(d)²`` elements per
    unit area (``s`` = the element size at distance d), the rest at the interior size; a
    triangle of size s covers ``√3/4 s²``. Measured within ±30 % of gmsh's counts.
    """
    A = pattern.cell_area_um2
    L = _curve_length(pattern, pa_region)
    hmax, dmin, slope = (h * grading, 1.5 * h, _SLOPE) if refine is None else refine
    if hmax <= h:
        n = A / h**2
    else:
        band = dmin / h**2 + (1.0 / h - 1.0 / hmax) / slope
        width = dmin + (hmax - h) / slope
        n = min(A / h**2, L * band + max(0.0, A - L * width) / hmax**2)
    n = max(n + _slender_triangles(pattern, h), n_vertices(pattern) / 2.0)  # every vertex is a node
    n_tri = n * 4.0 / math.sqrt(3.0)
    return {"n_triangles": n_tri, "n_dofs": 4.0 * n_tri, "h_boundary_um": h, "h_interior_um": hmax}


def _curve_length(pattern: Pattern, pa_region=None) -> float:
    """Total length of the outline, adhesive shapes, cut lines (and PA boundary) [µm]."""
    R = math.sqrt(pattern.cell_area_um2 / math.pi)
    total = 0.0
    shapes = [pattern.outline] + list(pattern.adhesive_shapes if pattern.kind != "disc" else [])
    if isinstance(pa_region, (Circle, Polygon)):
        shapes.append(pa_region)
    for s in shapes:
        if isinstance(s, Circle):
            total += 2 * math.pi * s.r
        elif isinstance(s, Polygon):
            for ring in (s.points,) + tuple(getattr(s, "holes", ()) or ()):
                p = np.asarray(ring, float)
                total += float(np.sum(np.hypot(*(np.roll(p, -1, axis=0) - p).T)))
        elif isinstance(s, AnnularSector):
            w = 2 * s.half_width
            total += 2 * (s.r_out - s.r_in) + w * (s.r_in + s.r_out)
        else:
            total += 2 * math.pi * R
    for seg in pattern.cut_lines:
        total += math.hypot(seg.x1 - seg.x0, seg.y1 - seg.y0)
    if isinstance(pa_region, HalfPlane):
        total += 2 * R
    return total


def _tag(pattern: Pattern, points, triangles, pa_region, h, key, grading=1.0, refine=None) -> Mesh:
    c = points[triangles].mean(axis=1).T  # (2, M) centroids
    adhesive = pattern.is_adhesive(c)
    if not np.any(adhesive):
        raise InputError("pattern: the adhesive region is empty (no triangle has Y > 0); the cell would float freely")
    motor = pattern.motor_region(c)
    pa = np.ones(len(triangles), dtype=bool) if pa_region is None else pa_region.contains(c)
    if pa_region is not None and not np.any(pa):
        raise InputError("pa_region: does not overlap the cell")
    return Mesh(points, triangles, adhesive, motor, pa, tuple(pattern.motor_regions), h, key, grading, refine)


def _gmsh_triangulate(pattern: Pattern, h: float, pa_region, grading: float = 1.0, msh_path=None,
                      refine: Optional[tuple] = None) -> tuple[np.ndarray, np.ndarray]:
    """Points (n, 2) and counter-clockwise triangles of ``pattern`` meshed by gmsh (OCC kernel,
    Frontal-Delaunay, fixed seed), graded away from the boundaries when ``grading`` > 1."""
    import gmsh

    with _gmsh_lock:
        initialized = gmsh.isInitialized()
        if not initialized:
            try:
                gmsh.initialize(interruptible=False)
            except TypeError:  # older gmsh
                gmsh.initialize()
            _ignore_sigpipe_again()
        try:
            gmsh.option.setNumber("General.Terminal", 0)
            gmsh.option.setNumber("General.Verbosity", 1)
            gmsh.model.add(f"optocell-{pattern.name}")
            _gmsh_geometry(gmsh.model.occ, pattern, pa_region)
            _gmsh_sizes(gmsh, h, grading, refine)
            gmsh.option.setNumber("Mesh.Algorithm", 6)  # Frontal-Delaunay
            gmsh.option.setNumber("Mesh.RandomSeed", 1)
            gmsh.model.mesh.generate(2)
            node_tags, coords, tri_tags = _gmsh_triangles(gmsh)
            _physical_groups(gmsh, pattern, pa_region)
            if msh_path is not None:
                gmsh.option.setNumber("Mesh.SaveAll", 0)
                gmsh.write(str(msh_path))
        finally:
            gmsh.model.remove()
            if not initialized:
                gmsh.finalize()
    pts, tri = _inside_triangles(pattern, node_tags, coords, tri_tags)
    log.info("meshed %s: %d vertices, %d triangles (h = %g µm)", pattern.name, len(pts), len(tri), h)
    return pts, tri


def _ignore_sigpipe_again() -> None:
    """gmsh.initialize resets SIGPIPE to the C default (terminate); Python ignores it so that a
    write to a closed pipe is a BrokenPipeError the program handles (``optocell ... | head``, a
    lost figure process). Measured: after gmsh.initialize() a write to a closed pipe killed the
    process (exit 141) instead of raising."""
    import signal
    import threading

    if hasattr(signal, "SIGPIPE") and threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGPIPE, signal.SIG_IGN)


def _gmsh_geometry(occ, pattern: Pattern, pa_region) -> None:
    """The cell outline fragmented by the adhesive shapes, cut lines and the PA region."""
    outline = _add_shape(occ, pattern.outline)
    tools = []
    if pattern.kind != "disc":
        tools += [(2, _add_shape(occ, s)) for s in pattern.adhesive_shapes]
    for seg in pattern.cut_lines:
        tools.append((1, _add_segment(occ, seg)))
    if pa_region is not None:
        tools += _add_pa(occ, pa_region, pattern)
    if tools:
        occ.fragment([(2, outline)], tools)
    occ.synchronize()


def _gmsh_sizes(gmsh, h: float, grading: float, refine: Optional[tuple]) -> None:
    """Element sizes: h at the curves, growing with distance to h·grading (a Threshold field)."""
    occ = gmsh.model.occ
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 1)
    hmax, dmin, slope = (h * grading, 1.5 * h, _SLOPE) if refine is None else refine
    gmsh.option.setNumber("Mesh.MeshSizeMax", hmax)
    gmsh.option.setNumber("Mesh.MeshSizeMin", 0.25 * h)
    if grading <= 1.0:
        return
    curves = [tag for dim, tag in gmsh.model.getEntities(1)]
    sampling = 200
    if refine is not None:  # sample every curve every ~3 boundary elements (within the band;
        # gmsh 4.x ignored the field with denser sampling at r0/l_p = 1000, measured)
        longest = max(occ.getMass(1, c) for c in curves)
        sampling = int(min(100_000, max(200, longest / (3.0 * h))))
    field = gmsh.model.mesh.field
    fd = field.add("Distance")
    field.setNumbers(fd, "CurvesList", curves)
    field.setNumber(fd, "Sampling", sampling)
    ft = field.add("Threshold")
    field.setNumber(ft, "InField", fd)
    field.setNumber(ft, "SizeMin", h)
    field.setNumber(ft, "SizeMax", hmax)
    field.setNumber(ft, "DistMin", dmin)
    field.setNumber(ft, "DistMax", dmin + (hmax - h) / slope)
    field.setAsBackgroundMesh(ft)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)


def _gmsh_triangles(gmsh):
    """(node tags, node coordinates (n, 2), triangles as node tags (m, 3)) of the 2D mesh."""
    node_tags, coords, _ = gmsh.model.mesh.getNodes()
    coords = coords.reshape(-1, 3)[:, :2]
    etypes, _, enodes = gmsh.model.mesh.getElements(2)
    tris = [np.asarray(en, dtype=np.int64).reshape(-1, 3) for et, en in zip(etypes, enodes) if et == 2]
    return node_tags, coords, np.concatenate(tris)  # et 2: 3-node triangles


def _inside_triangles(pattern: Pattern, node_tags, coords, tri_tags):
    """Compact indices, only the triangles inside the cell outline, counter-clockwise."""
    # map gmsh node tags → compact indices, drop nodes not used by triangles (dangling lines)
    order = np.argsort(node_tags)
    sorted_tags = node_tags[order]
    idx = order[np.searchsorted(sorted_tags, tri_tags)]
    used, tri = np.unique(idx, return_inverse=True)
    tri = tri.reshape(-1, 3)
    pts = coords[used]
    # keep only triangles inside the cell outline (pieces of user polygons sticking out)
    c = pts[tri].mean(axis=1).T
    keep = pattern.in_cell(c)
    tri = tri[keep]
    used2, tri = np.unique(tri, return_inverse=True)
    tri = tri.reshape(-1, 3)
    pts = pts[used2]
    p = pts[tri]
    sgn = _cross2(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    tri[sgn < 0] = tri[sgn < 0][:, [0, 2, 1]]
    return np.ascontiguousarray(pts), np.ascontiguousarray(tri)


def _physical_groups(gmsh, pattern: Pattern, pa_region) -> None:
    """Named physical groups (adhesive, non_adhesive, one per motor region, pa) on the surfaces."""
    groups: dict = {}
    for dim, tag in gmsh.model.getEntities(2):
        types, _, nodes = gmsh.model.mesh.getElements(dim, tag)
        if not len(types):
            continue
        n0 = np.asarray(nodes[0][:3], dtype=np.int64)
        xyz = np.array([gmsh.model.mesh.getNode(int(n))[0][:2] for n in n0])
        c = xyz.mean(axis=0)[:, None]
        if not pattern.in_cell(c)[0]:
            continue
        names = ["adhesive" if pattern.is_adhesive(c)[0] else "non_adhesive"]
        names.append(f"motor_{pattern.motor_regions[int(pattern.motor_region(c)[0])]}")
        if pa_region is not None and pa_region.contains(c)[0]:
            names.append("pa")
        for nm in names:
            groups.setdefault(nm, []).append(tag)
    for i, (nm, tags) in enumerate(sorted(groups.items()), start=1):
        gmsh.model.addPhysicalGroup(2, tags, i, name=nm)


def write_msh(pattern: Pattern, path, mesh_size_um: Optional[float] = None, pa_region: Optional[PARegion] = None,
              grading: Optional[float] = None, lp_um: Optional[float] = None, mesh: Optional[Mesh] = None) -> Path:
    """Write the gmsh mesh (MSH 4.1, named physical groups) of ``pattern`` to ``path``.

    The triangulation is the same as :func:`build_mesh` (same options, deterministic mesher),
    or as the already built ``mesh``.
    """
    from .atomicfile import atomic_path

    m = mesh if mesh is not None else build_mesh(pattern, mesh_size_um, pa_region, grading, lp_um=lp_um)
    with atomic_path(path) as tmp:
        _gmsh_triangulate(pattern, m.mesh_size_um, pa_region, m.grading, msh_path=tmp, refine=m.refine)
    return Path(path)


def _add_shape(occ, s) -> int:
    if isinstance(s, Circle):
        return occ.addDisk(s.cx, s.cy, 0.0, s.r, s.r)
    if isinstance(s, Polygon):
        loops = []
        for ring in (s.points,) + tuple(s.holes):  # exterior, then the holes (if any)
            pts = [occ.addPoint(x, y, 0.0) for x, y in ring]
            lines = [occ.addLine(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
            loops.append(occ.addCurveLoop(lines))
        return occ.addPlaneSurface(loops)
    if isinstance(s, AnnularSector):
        c = occ.addPoint(0.0, 0.0, 0.0)
        a0, a1 = s.phi_center - s.half_width, s.phi_center + s.half_width

        def P(r, a):
            return occ.addPoint(r * math.cos(a), r * math.sin(a), 0.0)

        p1, p2, p3, p4 = P(s.r_in, a0), P(s.r_out, a0), P(s.r_out, a1), P(s.r_in, a1)
        curves = [occ.addLine(p1, p2), occ.addCircleArc(p2, c, p3), occ.addLine(p3, p4), occ.addCircleArc(p4, c, p1)]
        return occ.addPlaneSurface([occ.addCurveLoop(curves)])
    raise TypeError(f"cannot mesh shape {type(s).__name__}")


def _add_segment(occ, seg: Segment) -> int:
    return occ.addLine(occ.addPoint(seg.x0, seg.y0, 0.0), occ.addPoint(seg.x1, seg.y1, 0.0))


def _add_pa(occ, pa, pattern: Pattern):
    if isinstance(pa, HalfPlane):
        # embed the boundary line n·x = offset, clipped generously to the cell's extent
        t = math.radians(pa.angle_deg)
        n = np.array([math.cos(t), math.sin(t)])
        d = np.array([-n[1], n[0]])
        L = 4.0 * math.sqrt(pattern.cell_area_um2 / math.pi) + 4.0 * abs(pa.offset_um)
        p0 = pa.offset_um * n - L * d
        p1 = pa.offset_um * n + L * d
        return [(1, _add_segment(occ, Segment(p0[0], p0[1], p1[0], p1[1])))]
    return [(2, _add_shape(occ, pa))]


def export_npz(mesh: Mesh, path) -> None:
    """Write points/triangles/tags to ``.npz`` (the format of benchmarks/fenics_reference.py)."""
    from .atomicfile import atomic_path

    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, points=mesh.points, triangles=mesh.triangles, adhesive=mesh.adhesive,
                     motor_region=mesh.motor_region, pa=mesh.pa)
