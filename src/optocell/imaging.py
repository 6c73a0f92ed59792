"""Image → model converters: masks to polygons, actin images to motor-tensor fields.

These functions turn microscopy images into the inputs of the FE model
(:func:`optocell.patterns.from_polygons` and :class:`optocell.motor.MotorField`). They need
the optional extra ``optocell[image]`` (scikit-image, tifffile); it is imported lazily.

Coordinate convention (used by every function here)
---------------------------------------------------
Pixel ``(row i, column j)`` has its centre at

* ``origin="center"`` (default): ``x = (j - (W-1)/2) * p``, ``y = ((H-1)/2 - i) * p``,
  i.e. the image centre is (0, 0);
* ``origin="lower_left"``: ``x = (j + 1/2) * p``, ``y = (H - 1/2 - i) * p``, i.e. the outer
  lower-left corner of the image is (0, 0);
* ``origin=(x0, y0)``: like ``"center"`` but the image centre sits at ``(x0, y0)`` µm;

with ``p`` the pixel size in µm. **x points right (increasing column), y points up
(decreasing row).** Angles are measured counter-clockwise from +x in this frame.

Intensities are returned as raw values (an 8-bit image gives 0..255, 16-bit 0..65535) in
float64; RGB(A) images are converted to grey by averaging the colour channels.
"""

from __future__ import annotations

import logging
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence, Union

import numpy as np

from .errors import InputError

log = logging.getLogger(__name__)

Origin = Union[str, Sequence[float]]

_IMAGE_SUFFIXES = (".tif", ".tiff", ".png", ".jpg", ".jpeg", ".bmp", ".gif")


def skimage_module(submodule: str):
    """Import ``skimage.<submodule>`` (the optional extra ``optocell[image]``) or raise a
    one-line :class:`InputError` saying how to install it."""
    import importlib

    try:
        return importlib.import_module(f"skimage.{submodule}")
    except ImportError:  # pragma: no cover - depends on the installation
        raise InputError("scikit-image: not installed; image analyses need it (install optocell[image])") from None


# ----------------------------------------------------------------------------- reading


def _load_array(path: Path, field: str) -> np.ndarray:
    if not path.exists():
        raise InputError(f"{field}: file {str(path)!r} does not exist")
    if path.is_dir():
        raise InputError(f"{field}: {str(path)!r} is a folder, expected an image file (TIFF/PNG)")
    suffix = path.suffix.lower()
    if suffix not in _IMAGE_SUFFIXES:
        raise InputError(f"{field}: {str(path)!r} has unsupported extension {suffix or '(none)'!r}; allowed: .tif, .tiff, .png")
    try:
        if suffix in (".tif", ".tiff"):
            try:
                import tifffile
            except ImportError:  # pragma: no cover
                raise InputError("tifffile: not installed; TIFF input needs it (install optocell[image])") from None
            arr = tifffile.imread(str(path))
        else:
            arr = _read_other(path)
    except InputError:
        raise
    except Exception as exc:  # corrupt / not an image
        raise InputError(f"{field}: cannot read image {str(path)!r} ({type(exc).__name__})") from None
    arr = np.asarray(arr)
    if arr.dtype == object or arr.size == 0:
        raise InputError(f"{field}: cannot read image {str(path)!r} (no pixel data)")
    if np.iscomplexobj(arr):  # (was numpy's ComplexWarning and the real part, exit 0)
        raise InputError(f"{field}: image {str(path)!r} has complex pixels ({arr.dtype}); give real intensities")
    return arr


def _read_other(path: Path) -> np.ndarray:
    """PNG & co. with scikit-image (imageio), or Pillow when scikit-image is absent."""
    try:
        import skimage.io as io
    except ImportError:
        io = None
    if io is not None:
        return io.imread(str(path))
    from PIL import Image  # a matplotlib dependency

    with Image.open(path) as im:
        return np.asarray(im)


def _to_grey(arr: np.ndarray, field: str, name: str) -> np.ndarray:
    arr = np.squeeze(arr)
    if arr.ndim == 3 and arr.shape[-1] in (3, 4):
        arr = arr[..., :3].astype(np.float64).mean(axis=-1)
    if arr.ndim != 2:
        raise InputError(f"{field}: {name!r} must be a single 2-D grey (or RGB) image, got array of shape {arr.shape}")
    if min(arr.shape) < 2:
        raise InputError(f"{field}: {name!r} must be at least 2x2 pixels, got {arr.shape}")
    return arr


def read_image(path: str | os.PathLike, *, field: str = "image") -> np.ndarray:
    """Read an 8/16-bit (or float) TIFF/PNG as a 2-D float64 array of raw intensities.

    Raises :class:`InputError` for missing, unreadable, non-2-D or non-finite images.
    """
    path = Path(path)
    from .resources import check_image_file

    check_image_file(path, field)  # refuse before reading pixels that would not fit in memory
    arr = _to_grey(_load_array(path, field), field, str(path))
    img = np.asarray(arr, dtype=np.float64)
    if not np.all(np.isfinite(img)):
        raise InputError(f"{field}: image {str(path)!r} contains NaN or infinite pixels")
    log.debug("read image %s shape=%s range=[%g, %g]", path, img.shape, img.min(), img.max())
    return img


def read_mask(path: str | os.PathLike, *, field: str = "mask") -> np.ndarray:
    """Read a binary mask image (TIFF/PNG); every non-zero pixel is ``True``.

    Raises :class:`InputError` when the file is unreadable or the mask is empty.
    """
    path = Path(path)
    from .resources import check_image_file

    check_image_file(path, field)
    arr = _load_array(path, field)
    arr = np.squeeze(arr)
    if arr.ndim == 3 and arr.shape[-1] in (3, 4):
        arr = np.any(arr[..., :3] != 0, axis=-1)
    arr = _to_grey(arr, field, str(path))
    mask = np.asarray(arr != 0, dtype=bool)
    check_mask(mask, field=field, name=str(path))
    return mask


def check_mask(mask: np.ndarray, *, field: str = "mask", name: str | None = None, shape=None) -> np.ndarray:
    """Validate a mask (2-D, non-empty, optionally of a given shape) and return it as bool."""
    mask = np.asarray(mask)
    label = f" {name!r}" if name else ""
    if mask.ndim != 2:
        raise InputError(f"{field}: mask{label} must be 2-D, got shape {mask.shape}")
    mask = mask.astype(bool)
    if not mask.any():
        raise InputError(f"{field}: mask{label} is empty (no non-zero pixel)")
    if shape is not None and tuple(mask.shape) != tuple(shape):
        raise InputError(f"{field}: mask{label} is {mask.shape[0]}x{mask.shape[1]} pixels but the image is {shape[0]}x{shape[1]}; sizes must match")
    return mask


# ------------------------------------------------------------------------- pixel grid


@dataclass(frozen=True)
class PixelGrid:
    """Mapping between pixel indices and µm coordinates (see the module docstring)."""

    shape: tuple  #: (H, W) pixels
    pixel_size_um: float
    origin: Origin = "center"

    def __post_init__(self):
        from .errors import require_positive

        object.__setattr__(self, "pixel_size_um", require_positive(self.pixel_size_um, "pixel_size_um", "µm"))
        object.__setattr__(self, "shape", (int(self.shape[0]), int(self.shape[1])))
        self._offset()  # validates origin

    def _offset(self):
        """Return (x of column 0 centre, y of row 0 centre) in µm."""
        H, W = self.shape
        p = self.pixel_size_um
        o = self.origin
        if isinstance(o, str):
            if o == "center":
                return (-(W - 1) / 2 * p, (H - 1) / 2 * p)
            if o == "lower_left":
                return (0.5 * p, (H - 0.5) * p)
            raise InputError(f"origin: expected 'center', 'lower_left' or (x_um, y_um), got {o!r}")
        try:
            x0, y0 = (float(v) for v in o)
        except (TypeError, ValueError):
            raise InputError(f"origin: expected 'center', 'lower_left' or (x_um, y_um), got {o!r}") from None
        return (x0 - (W - 1) / 2 * p, y0 + (H - 1) / 2 * p)

    def to_xy(self, rows, cols):
        """Pixel (row, col) (fractional allowed) → (x_um, y_um)."""
        x0, y0 = self._offset()
        p = self.pixel_size_um
        return x0 + np.asarray(cols, float) * p, y0 - np.asarray(rows, float) * p

    def to_rc(self, x, y):
        """(x_um, y_um) → fractional pixel (row, col)."""
        x0, y0 = self._offset()
        p = self.pixel_size_um
        return (y0 - np.asarray(y, float)) / p, (np.asarray(x, float) - x0) / p

    def pixel_centres(self):
        """(X, Y) arrays of shape (H, W) with the µm coordinates of every pixel centre."""
        H, W = self.shape
        rr, cc = np.mgrid[0:H, 0:W]
        return self.to_xy(rr, cc)


# ---------------------------------------------------------------------- mask → polygon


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
    measure = skimage_module("measure")
    mask = check_mask(mask, field="mask")
    grid = PixelGrid(mask.shape, pixel_size_um, origin)
    p = grid.pixel_size_um
    if tolerance_px < 0:
        raise InputError(f"tolerance_px: must be >= 0, got {tolerance_px!r}")
    min_area = 10.0 * p * p if min_area_um2 is None else float(min_area_um2)
    padded = np.pad(mask.astype(np.float64), 1)
    contours = measure.find_contours(padded, 0.5)
    outers, holes = [], []
    for c in contours:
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
        if a < 0:
            outers.append(xy[::-1].copy())
        else:
            holes.append(xy[::-1].copy())
    if not outers:
        raise InputError(f"mask: no component larger than {min_area:g} µm² (min_area_um2)")
    outers.sort(key=lambda q: -abs(polygon_area(q)))
    log.info("mask_to_polygons: %d outer polygon(s), %d hole(s)", len(outers), len(holes))
    if not with_holes:
        if holes:
            log.warning("mask has %d hole(s); they are ignored (use with_holes=True to get them)", len(holes))
        return outers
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
    """A :class:`~optocell.patterns.Pattern` from an adhesive mask (holes kept) and an optional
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


# ------------------------------------------------------------------ orientation field


def structure_tensor_xy(image: np.ndarray, sigma_px: float = 2.0):
    """Structure tensor ``(Jxx, Jxy, Jyy)`` in the (x right, y up) frame.

    Derivatives are central differences (``skimage.feature.structure_tensor``), their
    products are smoothed by a Gaussian window of standard deviation ``sigma_px`` pixels
    (the integration scale).
    """
    feature = skimage_module("feature")
    sigma = float(sigma_px)
    if not (sigma > 0 and math.isfinite(sigma)):
        raise InputError(f"sigma_px: must be a finite number > 0 pixels, got {sigma_px!r}")
    img = np.asarray(image, dtype=np.float64)
    if img.ndim != 2:
        raise InputError(f"image: must be 2-D, got shape {img.shape}")
    scale = float(np.max(np.abs(img))) or 1.0
    Arr, Arc, Acc = feature.structure_tensor(img / scale, sigma=sigma, mode="reflect", order="rc")
    # d/dx = d/dcol, d/dy = -d/drow
    return Acc, -Arc, Arr


def local_orientation(image: np.ndarray, sigma_px: float = 2.0):
    """Local fibre angle [rad, in (-π/2, π/2]] along the fibres and coherence in [0, 1].

    The fibre direction is the eigenvector of the structure tensor with the *smaller*
    eigenvalue (perpendicular to the intensity gradient). Coherence
    ``c = (λ1 - λ2) / (λ1 + λ2)``; pixels without any gradient get ``c = 0`` and angle 0.
    Returns ``(theta, coherence, energy)`` with ``energy = λ1 + λ2`` (trace of J).
    """
    Jxx, Jxy, Jyy = structure_tensor_xy(image, sigma_px)
    tr = Jxx + Jyy
    diff = np.sqrt((Jxx - Jyy) ** 2 + 4.0 * Jxy**2)
    eps = 1e-12 * max(float(np.max(tr)), 1e-300)
    good = tr > eps
    coh = np.zeros_like(tr)
    coh[good] = np.clip(diff[good] / tr[good], 0.0, 1.0)
    theta_grad = 0.5 * np.arctan2(2.0 * Jxy, Jxx - Jyy)
    theta = theta_grad + 0.5 * np.pi
    theta = np.where(theta > 0.5 * np.pi, theta - np.pi, theta)
    theta = np.where(good, theta, 0.0)
    return theta, coh, tr


@dataclass
class OrientationField:
    """Local fibre direction n(x) and order S(x) on a pixel grid.

    ``theta_rad`` (H, W): fibre angle counter-clockwise from +x (y up) along the fibres;
    ``order`` (H, W): local order S = structure-tensor coherence in [0, 1] at the
    integration window ``sigma_px``; pixels outside ``mask`` carry the value of the nearest
    pixel inside it.
    """

    theta_rad: np.ndarray
    order: np.ndarray
    grid: PixelGrid
    sigma_px: float
    mask: np.ndarray | None = None
    interpolation: str = "bilinear"
    isotropic_fill: bool = False
    _T: np.ndarray | None = field(default=None, init=False, repr=False, compare=False)

    @property
    def pixel_size_um(self) -> float:
        return self.grid.pixel_size_um

    @property
    def mean_angle_deg(self) -> float:
        """Order-weighted mean fibre angle, degrees in [0, 180) (ccw from +x, y up)."""
        z = np.sum(self.order * np.exp(2j * self.theta_rad))
        return float(np.degrees(0.5 * np.angle(z)) % 180.0)

    def content_key(self) -> str:
        """Hash of everything that determines :meth:`tensor_at` (cache key of a motor field)."""
        import hashlib

        h = hashlib.sha256()
        for a in (self.theta_rad, self.order, self.mask):
            a = None if a is None else np.ascontiguousarray(a)
            h.update(b"none" if a is None else f"{a.dtype.str}{a.shape}".encode() + a.tobytes())
        h.update(repr((self.grid.shape, float(self.grid.pixel_size_um), self.grid.origin, float(self.sigma_px),
                       self.interpolation, bool(self.isotropic_fill))).encode())
        return h.hexdigest()[:24]

    def tensor_grid(self) -> np.ndarray:
        """The tensor field on the pixel grid, shape (2, 2, H, W) (computed once, cached)."""
        if self._T is None:
            self._T = self._tensor_grid()
        return self._T

    def _tensor_grid(self) -> np.ndarray:
        c, s = np.cos(self.theta_rad), np.sin(self.theta_rad)
        S = self.order
        T = np.empty((2, 2) + self.theta_rad.shape)
        T[0, 0] = S * c * c
        T[0, 1] = T[1, 0] = S * c * s
        T[1, 1] = S * s * s
        if self.isotropic_fill:
            T[0, 0] += 0.5 * (1.0 - S)
            T[1, 1] += 0.5 * (1.0 - S)
        return T

    def tensor_at(self, xy: np.ndarray) -> np.ndarray:
        """``S(x) n(x)⊗n(x)`` at points ``xy`` of shape (2, n) in µm → array (2, 2, n).

        With ``isotropic_fill=True`` the isotropic remainder ``(1 - S) I / 2`` is added so the
        trace is 1 everywhere. Interpolation (``self.interpolation``): ``"bilinear"`` of the
        tensor components or ``"nearest"`` pixel; points outside the image take the nearest
        edge pixel. A perfectly aligned field gives exactly n⊗n.
        """
        xy = np.asarray(xy, dtype=np.float64)
        if xy.ndim == 1 and xy.shape[0] == 2:
            xy = xy[:, None]
        if xy.ndim != 2 or xy.shape[0] != 2:
            raise InputError(f"xy: expected an array of shape (2, n) in µm, got {xy.shape}")
        T = self.tensor_grid()
        H, W = self.theta_rad.shape
        r, c = self.grid.to_rc(xy[0], xy[1])
        r = np.clip(r, 0.0, H - 1.0)
        c = np.clip(c, 0.0, W - 1.0)
        if self.interpolation == "nearest":
            ri = np.rint(r).astype(int)
            ci = np.rint(c).astype(int)
            return T[:, :, ri, ci]
        if self.interpolation != "bilinear":
            raise InputError(f"interpolation: expected 'bilinear' or 'nearest', got {self.interpolation!r}")
        r0 = np.clip(np.floor(r).astype(int), 0, max(H - 2, 0))
        c0 = np.clip(np.floor(c).astype(int), 0, max(W - 2, 0))
        fr = r - r0
        fc = c - c0
        r1 = np.minimum(r0 + 1, H - 1)
        c1 = np.minimum(c0 + 1, W - 1)
        return (
            T[:, :, r0, c0] * (1 - fr) * (1 - fc)
            + T[:, :, r0, c1] * (1 - fr) * fc
            + T[:, :, r1, c0] * fr * (1 - fc)
            + T[:, :, r1, c1] * fr * fc
        )

    __call__ = tensor_at


def orientation_field(
    actin_image: np.ndarray,
    pixel_size_um: float,
    sigma_px: float = 2.0,
    mask: np.ndarray | None = None,
    *,
    origin: Origin = "center",
    interpolation: str = "bilinear",
    isotropic_fill: bool = False,
) -> OrientationField:
    """Fibre orientation field of an actin image for an image-driven motor stress.

    The structure tensor is computed on the whole image at integration scale ``sigma_px``
    pixels (Gaussian window; default 2 px). n is the fibre direction (perpendicular to the
    intensity gradient) and S the local coherence. With a ``mask``, pixels outside it take
    the values of the nearest pixel inside (so the field is defined up to and beyond the
    cell edge). ``OrientationField.tensor_at(xy)`` then gives ``S n⊗n`` (Eq. 29 uniaxial
    motor-stress direction, S = 1 for a perfectly aligned image).
    """
    img = np.asarray(actin_image, dtype=np.float64)
    if img.ndim != 2:
        raise InputError(f"actin_image: must be a 2-D grey image, got shape {img.shape}")
    grid = PixelGrid(img.shape, pixel_size_um, origin)
    if interpolation not in ("bilinear", "nearest"):
        raise InputError(f"interpolation: expected 'bilinear' or 'nearest', got {interpolation!r}")
    if mask is not None:
        mask = check_mask(mask, field="mask", shape=img.shape)
    if float(np.ptp(img)) == 0.0:  # as analyze actin: no fibres, the motor stress would be zero everywhere
        raise InputError("actin_image: is constant (no fibre structure to orient the motor stress)")
    theta, coh, _ = local_orientation(img, sigma_px)
    if mask is not None:
        mask = check_mask(mask, field="mask", shape=img.shape)
        if not mask.all():
            from scipy import ndimage

            _, (ri, ci) = ndimage.distance_transform_edt(~mask, return_indices=True)
            theta = theta[ri, ci]
            coh = coh[ri, ci]
    return OrientationField(theta, coh, grid, float(sigma_px), mask, interpolation, bool(isotropic_fill))


# ----------------------------------------------------------------- writing (samples)


def write_image(path: str | os.PathLike, array: np.ndarray) -> Path:
    """Atomically write a 2-D uint8/uint16 array as TIFF (.tif/.tiff) or PNG (.png)."""
    from .atomicfile import atomic_path

    path = Path(path)
    arr = np.asarray(array)
    if arr.dtype == bool:
        arr = arr.astype(np.uint8) * 255
    suffix = path.suffix.lower()
    with atomic_path(path) as tmp:
        if suffix in (".tif", ".tiff"):
            import tifffile

            tifffile.imwrite(str(tmp), arr)
        elif suffix == ".png":
            try:
                import skimage.io as io
            except ImportError:
                io = None
            if io is not None:
                io.imsave(str(tmp), arr, check_contrast=False)
            else:
                from PIL import Image

                Image.fromarray(arr).save(str(tmp), format="PNG")
        else:
            raise InputError(f"path: {str(path)!r}: image output must end in .tif, .tiff or .png")
    return path
