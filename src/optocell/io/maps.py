"""Traction-map readers and writers (issue 18): one reader, formats detected, units recorded.

:func:`read_maps` returns a :class:`~optocell.tractionmaps.TractionMaps` (traction kPa,
displacement µm, grid spacing µm, time s) from

==========  ===========================================================================
format      what is read
==========  ===========================================================================
``pytfm``   a pyTFM output prefix ``DIR/04`` → ``DIR/04tx.npy``, ``DIR/04ty.npy`` (traction,
            Pa) and, when present, ``DIR/04u.npy``, ``DIR/04v.npy`` (displacement in bead-image
            pixels: needs ``bead_pixel_um``); the grid spacing is ``map_pixel_um``. A folder
            holding several ``NNtx.npy`` is read as a stack, frame NN. (pyTFM's names:
            ``pyTFM/TFM_functions_for_clickpoints.py``, ``np.load(os.path.join(path, frame +
            "tx.npy"))``, fabrylab/pyTFM.)
``npz``     one ``.npz`` with arrays ``Tx, Ty[, Dx, Dy]`` (case-insensitive) shaped (y, x),
            (y, x, t) or (y, x, t, cell); units ``traction_unit`` (Pa|kPa) and
            ``displacement_unit`` (px|um|m); optocell's own files also hold the metadata.
``npy``     sibling files ``PREFIXTx.npy``, ``PREFIXTy.npy`` [``PREFIXDx.npy``, ``PREFIXDy.npy``]
            (give any one of them, the prefix or their folder), shaped as for npz.
``tiff``    the same with ``.tif``/``.tiff`` (tifffile); a plain multi-page TIFF is (t, y, x).
``mat``     Easy-to-use TFM results (Huang et al., Sci Rep 9:539, 2019):
            ``TFM_results(frame).pos`` (N×2, bead-image pixels), ``.traction`` (N×2, Pa),
            ``.displacement`` (N×2, pixels, optional) and ``TFM_settings.micrometer_per_pix``;
            scipy.io.loadmat, MATLAB v7.3 files through h5py.
``csv``     a long table ``x_um, y_um, tx_Pa, ty_Pa[, ux_um, uy_um][, frame | time_s]``: a unit in
            every name (``x_um``, ``Tx (kPa)``, ``ux [px]``), the unit-in-the-name rules of the
            curve reader (:mod:`optocell.fit.columns`; re-implemented here, since ``io`` sits
            below ``fit``).
==========  ===========================================================================

Axis convention (:mod:`optocell.tractionmaps`): y points up (towards row 0). The array formats
(pyTFM, npz, npy, TIFF, ``.mat`` positions) are image arrays whose y component is along
increasing row, as pyTFM computes them; the reader negates ``Ty``/``Dy`` (recorded) and the
writer negates them back. The CSV's coordinates are taken as written (largest y in row 0).

NaN holes are kept (masked, not fatal); a NaN-only frame, mismatched shapes, an unknown unit, a
missing file of a prefix or pixel displacements without ``bead_pixel_um`` raise one
:class:`~optocell.InputError` line naming the file or the field. ``record`` keeps the format,
every file with its sha256 and every unit conversion.

:func:`write_maps` writes every format the reader reads (``npz``, ``pytfm``, ``npy``, ``tiff``,
``mat``, ``csv``) so that a round trip gives the same numbers.
"""

from __future__ import annotations

import csv
import hashlib
import io as _io
import json
import logging
import os
import re
from pathlib import Path
from typing import Optional

import numpy as np

from ..errors import InputError
from ..tractionmaps import TractionMaps
from ..atomicfile import atomic_path

log = logging.getLogger(__name__)

__all__ = ["read_maps", "write_maps", "detect_format", "FORMATS", "WRITE_FORMATS"]

FORMATS = ("pytfm", "npz", "npy", "tiff", "mat", "csv")
WRITE_FORMATS = FORMATS
#: traction units → kPa
TRACTION_UNITS = {"pa": 1e-3, "kpa": 1.0}
#: displacement units → µm ("px" needs the bead-image pixel size)
DISPLACEMENT_UNITS = {"px": None, "um": 1.0, "m": 1e6}
_LENGTH_UNITS = {"um": 1.0, "m": 1e6, "mm": 1e3, "nm": 1e-3}
_TIME_UNITS = {"s": 1.0, "ms": 1e-3, "min": 60.0, "h": 3600.0}
_STACK_NAMES = ("tx", "ty", "dx", "dy")
_TIFF = (".tif", ".tiff")


# --------------------------------------------------------------------------- helpers
def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _unit_key(u: str) -> str:
    return u.strip().lower().replace("µ", "u").replace("μ", "u")


def _traction_factor(unit, field: str, source: str) -> float:
    if unit is None:
        raise InputError(f"traction_unit: {source} does not say the traction unit; give `traction_unit` Pa or kPa")
    f = TRACTION_UNITS.get(_unit_key(str(unit)))
    if f is None:
        raise InputError(f"{field}: unknown traction unit {unit!r} in {source}; allowed: Pa, kPa")
    return f


def _displacement_factor(unit, bead_pixel_um, field: str, source: str):
    """µm per unit of the displacement, or raise (unknown unit, pixels without a pixel size)."""
    if unit is None:
        raise InputError(f"displacement_unit: {source} does not say the displacement unit; give "
                         "`displacement_unit` px, um or m")
    key = _unit_key(str(unit))
    if key not in DISPLACEMENT_UNITS:
        raise InputError(f"{field}: unknown displacement unit {unit!r} in {source}; allowed: px, um, m")
    if key == "px":
        if bead_pixel_um is None:
            raise InputError(f"bead_pixel_um: the displacement in {source} is in bead-image pixels; give "
                             "`bead_pixel_um` (µm per pixel of the bead images)")
        return _positive(bead_pixel_um, "bead_pixel_um")
    return DISPLACEMENT_UNITS[key]


def _positive(value, field: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{field}: expected a number > 0 µm, got {value!r}") from None
    if not (v > 0 and np.isfinite(v)):
        raise InputError(f"{field}: must be a finite number > 0 µm, got {value!r}")
    return v


class _Record:
    """Collects what a read used: files (sha256), the format, conversions."""

    def __init__(self, fmt: str):
        self.data = {"format": fmt, "files": [], "conversions": []}

    def file(self, path: Path) -> Path:
        self.data["files"].append({"path": str(path), "sha256": _sha256(path)})
        return path

    def convert(self, text: str) -> None:
        self.data["conversions"].append(text)


def _to_frames(a: np.ndarray, name: str, cell, source: str) -> np.ndarray:
    """(y, x) | (y, x, t) | (y, x, t, cell) → (t, y, x)."""
    a = np.asarray(a, dtype=float)
    if a.ndim == 4:
        n = a.shape[3]
        if cell is None and n > 1:
            raise InputError(f"cell: {source} holds {n} cells (axis 4 of {name}, shape {a.shape}); choose one "
                             f"with `cell` 0..{n - 1}")
        c = 0 if cell is None else int(cell)
        if not 0 <= c < n:
            raise InputError(f"cell: {c} is outside 0..{n - 1} ({source} holds {n} cells)")
        a = a[:, :, :, c]
    if a.ndim == 2:
        a = a[:, :, None]
    if a.ndim != 3:
        raise InputError(f"{source}: {name} has shape {a.shape}; expected (y, x), (y, x, t) or (y, x, t, cell)")
    return np.moveaxis(a, 2, 0)


def _check_finite_frames(tx: np.ndarray, source: str) -> None:
    bad = [i for i in range(tx.shape[0]) if not np.isfinite(tx[i]).any()]
    if bad:
        what = "the map" if tx.shape[0] == 1 else f"frame{'s' if len(bad) > 1 else ''} {', '.join(map(str, bad))}"
        raise InputError(f"{source}: {what} holds no finite traction (NaN only)")


def _check_shapes(arrays: dict, source: str) -> None:
    shapes = {k: v.shape for k, v in arrays.items() if v is not None}
    if len(set(shapes.values())) > 1:
        listed = ", ".join(f"{k} {s}" for k, s in shapes.items())
        raise InputError(f"{source}: the arrays differ in shape: {listed}")


def _centred_origin(shape, pixel_um: float) -> tuple:
    """Pixel [0, 0]'s centre when the grid's centre is (0, 0) (pixelgrid's origin='center')."""
    ny, nx = shape
    return (-(nx - 1) / 2 * pixel_um, (ny - 1) / 2 * pixel_um)


def _frame_times(frames: np.ndarray, times, frame_interval_s, rec: _Record):
    if times is not None:
        return np.asarray(times, dtype=float)
    if frame_interval_s is None:
        return None
    dt = float(frame_interval_s)
    if not (dt > 0 and np.isfinite(dt)):
        raise InputError(f"frame_interval_s: must be a finite number > 0 s, got {frame_interval_s!r}")
    rec.convert(f"time_s = frame x {dt:g} s (frame_interval)")
    return np.asarray(frames, dtype=float) * dt


def _assemble(arrays: dict, *, source: str, pixel_um: float, t_factor: float, d_factor, rec: _Record,
              frames=None, times=None, frame_interval_s=None, origin_um=None, mask=None,
              image_axes: bool = True) -> TractionMaps:
    """(t, y, x) arrays ``tx, ty[, dx, dy]`` in file units → TractionMaps (y flipped to up)."""
    _check_shapes(arrays, source)
    for k, a in arrays.items():
        if a is not None and np.isinf(a).any():
            raise InputError(f"{source}: {k} holds infinite values (NaN marks a pixel without data)")
    tx = arrays["tx"] * t_factor
    ty = arrays["ty"] * t_factor
    _check_finite_frames(tx, source)
    ux = uy = None
    if arrays.get("dx") is not None:
        ux, uy = arrays["dx"] * d_factor, arrays["dy"] * d_factor
    if image_axes:
        ty = -ty
        uy = None if uy is None else -uy
        rec.convert("y components negated: the file's y is along increasing row (image axes), optocell's y points up")
    n = tx.shape[0]
    frames = np.arange(n) if frames is None else np.asarray(frames, dtype=int)
    times = _frame_times(frames, times, frame_interval_s, rec)
    origin = _centred_origin(tx.shape[1:], pixel_um) if origin_um is None else tuple(origin_um)
    rec.data.update(pixel_um=pixel_um, origin_um=list(origin), n_frames=n, shape=list(tx.shape[1:]))
    return TractionMaps(tx_kPa=tx, ty_kPa=ty, ux_um=ux, uy_um=uy, pixel_um=pixel_um, origin_um=origin,
                        times_s=times, frames=frames, mask=mask, record=rec.data)


def _map_pixel(map_pixel_um, stored, source: str) -> float:
    if map_pixel_um is not None:
        return _positive(map_pixel_um, "map_pixel_um")
    if stored is not None:
        return float(stored)
    raise InputError(f"map_pixel_um: {source} does not say its grid spacing; give `map_pixel_um` (µm per map pixel)")


# --------------------------------------------------------------------------- pyTFM
def _pytfm_prefixes(path: Path) -> list:
    """Prefixes (``DIR/04``) of a pyTFM prefix or of a folder of pyTFM outputs."""
    if path.is_dir():
        found = sorted(p.name[: -len("tx.npy")] for p in path.glob("*tx.npy"))
        return [path / f for f in found]
    return [path]


def _load_npy(path: Path, rec: _Record) -> np.ndarray:
    try:
        a = np.load(rec.file(path), allow_pickle=False)
    except (ValueError, OSError) as exc:
        raise InputError(f"{path}: cannot read as a .npy array ({exc.__class__.__name__})") from None
    if not isinstance(a, np.ndarray) or a.dtype.kind not in "fiu":
        raise InputError(f"{path}: expected a numeric array")
    return np.asarray(a, dtype=float)


def _read_pytfm(path: Path, opts: dict) -> TractionMaps:
    rec = _Record("pytfm")
    prefixes = _pytfm_prefixes(path)
    if not prefixes:
        raise InputError(f"{path}: folder holds no pyTFM output (no *tx.npy)")
    tx, ty, dx, dy = [], [], [], []
    for pre in prefixes:
        files = {k: Path(f"{pre}{k}.npy") for k in ("tx", "ty", "u", "v")}
        for k in ("tx", "ty"):
            if not files[k].is_file():
                raise InputError(f"{files[k]}: missing file of the pyTFM prefix {pre} (needs {pre.name}tx.npy and "
                                 f"{pre.name}ty.npy)")
        if files["u"].is_file() != files["v"].is_file():
            gone = files["v"] if files["u"].is_file() else files["u"]
            raise InputError(f"{gone}: missing file of the pyTFM prefix {pre} (u.npy and v.npy go together)")
        tx.append(_load_npy(files["tx"], rec))
        ty.append(_load_npy(files["ty"], rec))
        if files["u"].is_file():
            dx.append(_load_npy(files["u"], rec))
            dy.append(_load_npy(files["v"], rec))
    if dx and len(dx) != len(tx):
        raise InputError(f"{path}: some frames have displacement files (u.npy, v.npy) and others not")
    source = f"pyTFM prefix {prefixes[0]}" if len(prefixes) == 1 else f"pyTFM folder {path}"
    for name, group in (("tx", tx), ("ty", ty), ("u", dx), ("v", dy)):
        if any(a.ndim != 2 for a in group):
            raise InputError(f"{source}: {name}.npy must be 2-D (y, x), got {[a.shape for a in group]}")
    arrays = {"tx": np.stack(tx), "ty": np.stack(ty), "dx": np.stack(dx) if dx else None,
              "dy": np.stack(dy) if dy else None}
    _check_shapes(arrays, source)
    pixel = _map_pixel(opts.get("map_pixel_um"), None, source)
    t_unit = opts.get("traction_unit") or "Pa"
    t_factor = _traction_factor(t_unit, "traction_unit", source)
    rec.convert(f"traction {t_unit} -> kPa (x {t_factor:g})")
    d_factor = None
    if dx:
        d_unit = opts.get("displacement_unit") or "px"
        d_factor = _displacement_factor(d_unit, opts.get("bead_pixel_um"), "displacement_unit", source)
        rec.convert(f"displacement {d_unit} -> um (x {d_factor:g})")
    names = [p.name for p in prefixes]
    frames = [int(n) if n.isdigit() else i for i, n in enumerate(names)]
    rec.data["prefixes"] = names
    return _assemble(arrays, source=source, pixel_um=pixel, t_factor=t_factor, d_factor=d_factor, rec=rec,
                     frames=frames, frame_interval_s=opts.get("frame_interval_s"))


# --------------------------------------------------------------------------- stacks
def _stack_arrays(found: dict, source: str, cell) -> dict:
    """{'tx','ty'[,'dx','dy']: (t, y, x)} from the named arrays of a stack."""
    for k in ("tx", "ty"):
        if k not in found:
            raise InputError(f"{source}: no array {k.capitalize()} (found: {', '.join(sorted(found)) or 'none'}); "
                             "a stack holds Tx, Ty and optionally Dx, Dy")
    if ("dx" in found) != ("dy" in found):
        raise InputError(f"{source}: Dx and Dy go together (found only {'Dx' if 'dx' in found else 'Dy'})")
    return {k: _to_frames(found[k], k.capitalize(), cell, source) if k in found else None for k in _STACK_NAMES}


def _stack_maps(found: dict, meta: dict, source: str, rec: _Record, opts: dict) -> TractionMaps:
    arrays = _stack_arrays(found, source, opts.get("cell"))
    t_unit = opts.get("traction_unit") or meta.get("traction_unit")
    t_factor = _traction_factor(t_unit, "traction_unit", source)
    if t_factor != 1.0:
        rec.convert(f"traction {t_unit} -> kPa (x {t_factor:g})")
    d_factor = None
    if arrays["dx"] is not None:
        d_unit = opts.get("displacement_unit") or meta.get("displacement_unit")
        bead = opts.get("bead_pixel_um") or meta.get("bead_pixel_um")
        d_factor = _displacement_factor(d_unit, bead, "displacement_unit", source)
        if d_factor != 1.0:
            rec.convert(f"displacement {d_unit} -> um (x {d_factor:g})")
    pixel = _map_pixel(opts.get("map_pixel_um"), meta.get("map_pixel_um"), source)
    times = meta.get("times_s") if opts.get("frame_interval_s") is None else None
    if "record" in meta:
        rec.data["source_record"] = meta["record"]
    return _assemble(arrays, source=source, pixel_um=pixel, t_factor=t_factor, d_factor=d_factor, rec=rec,
                     frames=meta.get("frames"), times=times, frame_interval_s=opts.get("frame_interval_s"),
                     origin_um=meta.get("origin_um"), mask=meta.get("mask"))


def _read_npz(path: Path, opts: dict) -> TractionMaps:
    rec = _Record("npz")
    try:
        with np.load(rec.file(path), allow_pickle=False) as z:
            data = {k: np.asarray(z[k]) for k in z.files}
    except (ValueError, OSError) as exc:
        raise InputError(f"{path}: cannot read as .npz ({exc.__class__.__name__})") from None
    meta = json.loads(str(data.pop("optocell_meta"))) if "optocell_meta" in data else {}
    mask = data.pop("mask", None)
    found = {k.lower(): v for k, v in data.items() if k.lower() in _STACK_NAMES}
    if mask is not None:
        meta["mask"] = mask.astype(bool)
    return _stack_maps(found, meta, f"{path}", rec, opts)


def _siblings(path: Path, suffixes: tuple) -> tuple:
    """(prefix, {name: file}) of a set of sibling array files PREFIX{Tx,Ty,Dx,Dy}.ext."""
    if path.is_dir():
        prefix, ext = f"{path}{os.sep}", None
    else:
        stem, ext = path.name, path.suffix
        if ext.lower() in suffixes:
            stem = stem[: -len(ext)]
            for k in _STACK_NAMES:
                if stem.lower().endswith(k) and (ext.lower() != ".npy" or stem[-2].isupper()):
                    stem = stem[: -len(k)]
                    break
        else:
            ext = None
        prefix = f"{path.parent}{os.sep}{stem}"
    found = {}
    for k in _STACK_NAMES:
        for e in ([ext] if ext else suffixes):
            cases = (k.capitalize(), k.upper()) if e == ".npy" else (k.capitalize(), k.upper(), k)
            for cand in (f"{prefix}{c}{e}" for c in cases):  # lower-case .npy names are pyTFM's
                if Path(cand).is_file():
                    found.setdefault(k, Path(cand))
    return prefix, found


def _sidecar(prefix, rec: _Record) -> dict:
    side = Path(f"{prefix}meta.json")
    if not side.is_file():
        return {}
    try:
        return json.loads(rec.file(side).read_text(encoding="utf-8"))
    except ValueError:
        raise InputError(f"{side}: not valid JSON") from None


def _read_npy(path: Path, opts: dict) -> TractionMaps:
    rec = _Record("npy")
    prefix, files = _siblings(path, (".npy",))
    found = {k: _load_npy(f, rec) for k, f in files.items()}
    return _stack_maps(found, _sidecar(prefix, rec), f"npy stack {prefix}*.npy", rec, opts)


def _load_tiff(path: Path, rec: _Record):
    import tifffile

    try:
        with tifffile.TiffFile(rec.file(path)) as tif:
            a = tif.asarray()
            meta = dict(tif.shaped_metadata[0]) if tif.is_shaped and tif.shaped_metadata else {}
            shaped = bool(tif.is_shaped)
    except (ValueError, OSError, tifffile.TiffFileError) as exc:
        raise InputError(f"{path}: cannot read as TIFF ({exc.__class__.__name__})") from None
    a = np.asarray(a, dtype=float)
    if a.ndim == 3 and (not shaped or meta.get("array_axes") == "t,y,x"):  # pages are frames
        a = np.moveaxis(a, 0, 2)
    meta.pop("shape", None)
    return a, meta


def _read_tiff(path: Path, opts: dict) -> TractionMaps:
    rec = _Record("tiff")
    prefix, files = _siblings(path, _TIFF)
    found, meta = {}, {}
    for k, f in files.items():
        found[k], m = _load_tiff(f, rec)
        meta = meta or m
    return _stack_maps(found, meta, f"TIFF stack {prefix}*.tif", rec, opts)


# --------------------------------------------------------------------------- point lists → grid
def _grid_points(x: np.ndarray, rows: np.ndarray, source: str, spacing=None, frame=None):
    """The grid of points: ``x`` grows with the column, ``rows`` with the row (both µm).
    Returns (row, col) indices, the shape (ny, nx), the spacing, x of column 0, rows of row 0."""
    uniq = [np.unique(v) for v in (x, rows)]
    steps = [float(np.diff(u).min()) for u in uniq if u.size > 1]
    if len(steps) == 2 and not np.isclose(*steps, rtol=1e-6):
        raise InputError(f"{source}: the grid spacing differs in x ({steps[0]:g} µm) and y ({steps[1]:g} µm); "
                         "a map needs square pixels")
    sp = spacing if spacing is not None else (steps[0] if steps else None)
    if sp is None:
        raise InputError(f"map_pixel_um: {source} has a single grid point; give `map_pixel_um`")
    x0, r0 = float(x.min()), float(rows.min())
    col, row = (x - x0) / sp, (rows - r0) / sp
    if not (np.allclose(col, np.round(col), atol=1e-6) and np.allclose(row, np.round(row), atol=1e-6)):
        raise InputError(f"{source}: the points are not on a regular grid of spacing {sp:g} µm")
    col, row = np.round(col).astype(int), np.round(row).astype(int)
    shape = (int(row.max()) + 1, int(col.max()) + 1)
    linear = row * shape[1] + col + (0 if frame is None else frame * (shape[0] * shape[1]))
    if np.unique(linear).size != row.size:
        raise InputError(f"{source}: two points share one grid position" + ("" if frame is None else " in one frame"))
    return (row, col), shape, sp, x0, r0


def _scatter(values: np.ndarray, index: tuple, shape: tuple, frame_index: np.ndarray, n_frames: int) -> np.ndarray:
    g = np.full((n_frames,) + tuple(shape), np.nan)
    g[(frame_index,) + tuple(index)] = values
    return g


# --------------------------------------------------------------------------- Easy-to-use TFM .mat
def _mat_frames_scipy(path: Path):
    """[(pos, traction, displacement or None)], settings dict, via scipy.io (MATLAB ≤ v7.2)."""
    import scipy.io

    m = scipy.io.loadmat(str(path), squeeze_me=True, struct_as_record=False)
    if "TFM_results" not in m:
        raise InputError(f"{path}: no variable TFM_results (an Easy-to-use TFM results file has TFM_results and "
                         "TFM_settings)")
    res = np.atleast_1d(m["TFM_results"])
    frames = []
    for r in res:
        names = getattr(r, "_fieldnames", [])
        for f in ("pos", "traction"):
            if f not in names:
                raise InputError(f"{path}: TFM_results has no field {f}")
        disp = np.asarray(r.displacement, float) if "displacement" in names and np.size(r.displacement) else None
        frames.append((np.atleast_2d(np.asarray(r.pos, float)), np.atleast_2d(np.asarray(r.traction, float)),
                       None if disp is None else np.atleast_2d(disp)))
    s = m.get("TFM_settings")
    settings = {k: _scalar(getattr(s, k)) for k in getattr(s, "_fieldnames", [])} if s is not None else {}
    return frames, settings


def _scalar(v):
    a = np.asarray(v)
    if a.dtype.kind in "fiu" and a.size == 1:
        return float(a)
    if a.dtype.kind == "U":
        return str(a)
    return None


def _mat_frames_h5(path: Path):
    """The same from a MATLAB v7.3 (HDF5) file through h5py; MATLAB stores arrays transposed."""
    import h5py

    with h5py.File(path, "r") as f:
        if "TFM_results" not in f:
            raise InputError(f"{path}: no variable TFM_results (an Easy-to-use TFM results file)")
        g = f["TFM_results"]

        def field(name):
            if name not in g:
                return None
            d = g[name]
            if d.dtype == h5py.ref_dtype:  # a struct array: one reference per frame
                return [np.asarray(f[r], float).T for r in d[()].ravel()]
            return [np.asarray(d, float).T]

        pos, trac = field("pos"), field("traction")
        if pos is None or trac is None:
            raise InputError(f"{path}: TFM_results has no field {'pos' if pos is None else 'traction'}")
        disp = field("displacement") or [None] * len(pos)
        disp = [None if d is None or d.size == 0 else d for d in disp]
        settings = {}
        if "TFM_settings" in f:
            for k, d in f["TFM_settings"].items():
                if isinstance(d, h5py.Dataset) and d.dtype.kind in "fiu" and d.size == 1:
                    settings[k] = float(np.asarray(d).ravel()[0])
    return list(zip(pos, trac, disp)), settings


def _read_mat(path: Path, opts: dict) -> TractionMaps:
    rec = _Record("mat")
    rec.file(path)
    import h5py

    try:
        if h5py.is_hdf5(path):  # MATLAB v7.3
            frames, settings = _mat_frames_h5(path)
            rec.data["format"] = "mat (v7.3, HDF5)"
        else:
            frames, settings = _mat_frames_scipy(path)
    except (ValueError, TypeError, OSError, KeyError, NotImplementedError) as exc:
        raise InputError(f"{path}: cannot read as a MATLAB file ({exc.__class__.__name__})") from None
    source = f"{path}"
    bead = opts.get("bead_pixel_um") or settings.get("micrometer_per_pix")
    bead = _displacement_factor("px", bead, "bead_pixel_um", f"{source} (positions in pixels)")
    rec.convert(f"positions and displacement px -> um (x {bead:g}, TFM_settings.micrometer_per_pix)")
    for i, (p, t, d) in enumerate(frames):
        if p.shape != t.shape or p.ndim != 2 or p.shape[1] != 2 or (d is not None and d.shape != p.shape):
            raise InputError(f"{source}: TFM_results({i + 1}): pos {p.shape}, traction {t.shape}"
                             f"{'' if d is None else f', displacement {d.shape}'} must all be N x 2")
    has_d = all(d is not None for _, _, d in frames)
    pos = np.concatenate([p for p, _, _ in frames]) * bead
    fi = np.concatenate([np.full(len(p), i) for i, (p, _, _) in enumerate(frames)])
    index, shape, sp, x0, r0 = _grid_points(pos[:, 0], pos[:, 1], source, opts.get("map_pixel_um"), fi)
    cat = lambda k, c: np.concatenate([fr[k][:, c] for fr in frames])
    n = len(frames)
    arrays = {"tx": _scatter(cat(1, 0), index, shape, fi, n), "ty": _scatter(cat(1, 1), index, shape, fi, n),
              "dx": _scatter(cat(2, 0), index, shape, fi, n) if has_d else None,
              "dy": _scatter(cat(2, 1), index, shape, fi, n) if has_d else None}
    t_unit = opts.get("traction_unit") or "Pa"
    t_factor = _traction_factor(t_unit, "traction_unit", source)
    rec.convert(f"traction {t_unit} -> kPa (x {t_factor:g})")
    rec.data["tfm_settings"] = {k: v for k, v in settings.items() if v is not None}
    return _assemble(arrays, source=source, pixel_um=sp, t_factor=t_factor, d_factor=bead if has_d else None,
                     rec=rec, frames=np.arange(1, n + 1), frame_interval_s=opts.get("frame_interval_s"),
                     origin_um=(x0, -r0))


# --------------------------------------------------------------------------- long CSV
_CSV_BASES = {"x": "x", "y": "y", "tx": "tx", "ty": "ty", "ux": "ux", "uy": "uy", "dx": "ux", "dy": "uy",
              "frame": "frame", "frames": "frame", "time": "time", "t": "time"}
_NAME = re.compile(r"^\s*([A-Za-z_]+?)\s*(?:[_ ]\s*([A-Za-zµμ]+)|\(\s*([^)]*)\)|\[\s*([^\]]*)\]|/\s*(\S+))?\s*$")


def _split_name(name: str):
    """``tx_Pa`` / ``Tx (kPa)`` / ``tx [Pa]`` / ``tx/Pa`` → ('tx', 'Pa'); ``frame`` → ('frame', None)."""
    raw = name.strip()
    low = raw.lower()
    if low in _CSV_BASES:
        return _CSV_BASES[low], None
    m = _NAME.match(raw)
    if not m:
        return None, None
    base, unit = m.group(1).lower().rstrip("_"), next((g for g in m.groups()[1:] if g), None)
    return _CSV_BASES.get(base), unit


def _csv_columns(header: list, source: str) -> dict:
    """{role: (index, unit)}; every problem in one line naming the file."""
    roles, problems = {}, []
    for i, name in enumerate(header):
        role, unit = _split_name(name)
        if role is None:
            continue
        if role in roles:
            problems.append(f"two {role} columns ({header[roles[role][0]]!r}, {name!r})")
        roles[role] = (i, unit)
    for need in ("x", "y", "tx", "ty"):
        if need not in roles:
            problems.append(f"no {need} column")
    for role, (i, unit) in roles.items():
        table = {"x": _LENGTH_UNITS, "y": _LENGTH_UNITS, "tx": TRACTION_UNITS, "ty": TRACTION_UNITS,
                 "ux": {**_LENGTH_UNITS, "px": None}, "uy": {**_LENGTH_UNITS, "px": None}, "time": _TIME_UNITS,
                 "frame": None}[role]
        if table is None:
            continue
        if unit is None:
            problems.append(f"column {header[i]!r} carries no unit (e.g. {role}_{next(iter(table))})")
        elif _unit_key(unit) not in table:
            problems.append(f"column {header[i]!r}: unknown unit {unit!r} (allowed: {', '.join(table)})")
    if ("ux" in roles) != ("uy" in roles):
        problems.append("ux and uy columns go together")
    if "frame" in roles and "time" in roles:
        problems.append("give a frame or a time column, not both")
    if problems:
        raise InputError(f"{source}: {'; '.join(problems)} (expected x_um, y_um, tx_Pa, ty_Pa[, ux_um, uy_um]"
                         "[, frame | time_s])")
    return roles


def _read_csv_table(path: Path, rec: _Record):
    text = rec.file(path).read_bytes().decode("utf-8-sig", errors="replace")
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if len(lines) < 2:
        raise InputError(f"{path}: needs a header row and data rows")
    delim = next((d for d in ("\t", ";", ",") if d in lines[0]), None)
    header = [h.strip() for h in (next(csv.reader(lines[:1], delimiter=delim)) if delim else lines[0].split())]
    try:  # the fast path: numpy's C parser (a clean numeric table)
        values = np.loadtxt(lines[1:], delimiter=delim, dtype=float, ndmin=2)
        if values.shape[1] == len(header):
            return header, values
    except ValueError:
        pass
    rows = list(csv.reader(lines[1:], delimiter=delim)) if delim else [ln.split() for ln in lines[1:]]
    bad = next((k for k, r in enumerate(rows) if len(r) != len(header)), None)
    if bad is not None:
        raise InputError(f"{path}: data row {bad + 1} has {len(rows[bad])} fields, the header {len(header)}")
    try:
        values = np.array([[float(c) if c.strip().lower() not in ("", "nan", "na") else np.nan for c in r]
                           for r in rows], dtype=float)
    except ValueError as exc:
        raise InputError(f"{path}: a value is not a number ({exc})") from None
    return header, values


def _read_csv(path: Path, opts: dict) -> TractionMaps:
    rec = _Record("csv")
    source = str(path)
    header, v = _read_csv_table(path, rec)
    roles = _csv_columns(header, source)
    col = lambda r: v[:, roles[r][0]]
    unit = lambda r: _unit_key(roles[r][1])
    lx, ly = _LENGTH_UNITS[unit("x")], _LENGTH_UNITS[unit("y")]
    x, y = col("x") * lx, col("y") * ly
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        raise InputError(f"{source}: x and y must be numbers in every row")
    t_factor = TRACTION_UNITS[unit("tx")]
    if TRACTION_UNITS[unit("ty")] != t_factor:
        raise InputError(f"{source}: tx and ty columns must have one unit, got {roles['tx'][1]} and {roles['ty'][1]}")
    rec.convert(f"traction {roles['tx'][1]} -> kPa (x {t_factor:g}); positions -> um (x {lx:g})")
    d_factor = None
    if "ux" in roles:
        d_factor = _displacement_factor(roles["ux"][1], opts.get("bead_pixel_um"), "displacement_unit", source)
        rec.convert(f"displacement {roles['ux'][1]} -> um (x {d_factor:g})")
    frames, times = np.zeros(len(v), dtype=int), None
    if "frame" in roles:
        if not np.isfinite(col("frame")).all() or not np.allclose(col("frame"), np.round(col("frame"))):
            raise InputError(f"{source}: the frame column must hold whole numbers")
        numbers, frames = np.unique(col("frame").astype(int), return_inverse=True)
    elif "time" in roles:
        tt = col("time") * _TIME_UNITS[unit("time")]
        if not np.isfinite(tt).all():
            raise InputError(f"{source}: the time column must be a number in every row")
        times, frames = np.unique(tt, return_inverse=True)
        numbers = np.arange(times.size)
        rec.convert(f"time {roles['time'][1]} -> s (x {_TIME_UNITS[unit('time')]:g})")
    else:
        numbers = np.array([0])
    index, shape, sp, x0, r0 = _grid_points(x, -y, source, opts.get("map_pixel_um"), frames)
    n = numbers.size
    arrays = {k: _scatter(col(k), index, shape, frames, n) for k in ("tx", "ty")}
    for k, r in (("dx", "ux"), ("dy", "uy")):
        arrays[k] = _scatter(col(r), index, shape, frames, n) if r in roles else None
    return _assemble(arrays, source=source, pixel_um=sp, t_factor=t_factor, d_factor=d_factor, rec=rec,
                     frames=numbers, times=times, frame_interval_s=None if times is not None else
                     opts.get("frame_interval_s"), origin_um=(x0, -r0), image_axes=False)


# --------------------------------------------------------------------------- the reader
def _pytfm_file(p: Path) -> bool:
    return p.suffix == ".npy" and p.name[:-4].endswith(("tx", "ty")) and Path(f"{str(p)[:-6]}tx.npy").is_file()


def detect_format(path) -> str:
    """The format of ``path`` (see the module docstring), or raise naming the file.

    pyTFM's files are lower case (``04tx.npy``); a .npy stack's are ``Tx.npy``, ``Ty.npy``, ...
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if p.is_file():
        if _pytfm_file(p):
            return "pytfm"
        fmt = {".npz": "npz", ".npy": "npy", ".mat": "mat", ".csv": "csv", ".tsv": "csv", ".txt": "csv",
               ".tif": "tiff", ".tiff": "tiff"}.get(suffix)
        if fmt is None:
            raise InputError(f"{p}: unknown map format {suffix or '(no extension)'!r}; expected a pyTFM prefix, "
                             ".npz, .npy, .tif, .mat or .csv")
        return fmt
    if p.is_dir():
        if any(p.glob("*tx.npy")):
            return "pytfm"
        for fmt, suffixes in (("npy", (".npy",)), ("tiff", _TIFF)):
            if _siblings(p, suffixes)[1]:
                return fmt
        raise InputError(f"{p}: folder holds no maps (pyTFM *tx.npy, Tx.npy or Tx.tif)")
    if Path(f"{p}tx.npy").is_file() or Path(f"{p}ty.npy").is_file():
        return "pytfm"
    for fmt, suffixes in (("npy", (".npy",)), ("tiff", _TIFF)):
        if _siblings(p, suffixes)[1]:
            return fmt
    if not p.parent.is_dir():
        raise InputError(f"{p}: no such file or folder")
    raise InputError(f"{p}: no such file, and no pyTFM output {p.name}tx.npy / {p.name}ty.npy next to it")


_READERS = {"pytfm": _read_pytfm, "npz": _read_npz, "npy": _read_npy, "tiff": _read_tiff, "mat": _read_mat,
            "csv": _read_csv}


def read_maps(path, *, map_pixel_um=None, bead_pixel_um=None, traction_unit=None, displacement_unit=None,
              frame_interval_s=None, cell=None, fmt: Optional[str] = None) -> TractionMaps:
    """Read traction maps (module docstring: formats, units, axes) → :class:`TractionMaps`.

    ``map_pixel_um`` grid spacing [µm] (pyTFM, stacks without metadata; overrides a stored
    one); ``bead_pixel_um`` µm per bead-image pixel (pixel displacements); ``traction_unit``
    Pa|kPa and ``displacement_unit`` px|um|m (stacks; they override a stored unit);
    ``frame_interval_s`` [s] gives times = frame × interval; ``cell`` the index along a
    (y, x, t, cell) stack's last axis; ``fmt`` forces a format.
    """
    for name, value in (("map_pixel_um", map_pixel_um), ("bead_pixel_um", bead_pixel_um)):
        if value is not None:
            _positive(value, name)
    for name, value, table in (("traction_unit", traction_unit, TRACTION_UNITS),
                               ("displacement_unit", displacement_unit, DISPLACEMENT_UNITS)):
        if value is not None and _unit_key(str(value)) not in table:
            raise InputError(f"{name}: unknown unit {value!r}; allowed: {', '.join(table).replace('pa', 'Pa').replace('kPa'.lower(), 'kPa')}")
    if fmt is not None and fmt not in FORMATS:
        raise InputError(f"fmt: must be one of {', '.join(FORMATS)}, got {fmt!r}")
    p = Path(path)
    fmt = fmt or detect_format(p)
    if fmt == "pytfm" and p.is_file():
        p = Path(str(p)[:-6])  # DIR/04tx.npy → the prefix DIR/04
    opts = dict(map_pixel_um=map_pixel_um, bead_pixel_um=bead_pixel_um, traction_unit=traction_unit,
                displacement_unit=displacement_unit, frame_interval_s=frame_interval_s, cell=cell)
    maps = _READERS[fmt](p, opts)
    log.info("read %s maps %s: %d frame(s) of %dx%d, %.4g µm per pixel", fmt, p, maps.n_frames, *maps.shape,
             maps.pixel_um)
    return maps


# --------------------------------------------------------------------------- writers
def _meta(maps: TractionMaps, **extra) -> dict:
    meta = {"traction_unit": "kPa", "displacement_unit": "um", "map_pixel_um": maps.pixel_um,
            "origin_um": list(maps.origin_um), "frames": [int(f) for f in maps.frames],
            "y_components": "along increasing row (image axes)"}
    if maps.times_s is not None:
        meta["times_s"] = [float(t) for t in maps.times_s]
    if maps.record:  # where the maps came from (files, sha256, conversions; a synthesis's command line)
        meta["record"] = json.loads(json.dumps(maps.record, default=_plain))
    meta.update(extra)
    return meta


def _plain(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


def _image_stack(maps: TractionMaps) -> dict:
    """{'Tx','Ty'[,'Dx','Dy']: (y, x, t)} in image axes (y component along increasing row)."""
    out = {"Tx": maps.tx_kPa, "Ty": -maps.ty_kPa}
    if maps.has_displacement:
        out.update(Dx=maps.ux_um, Dy=-maps.uy_um)
    return {k: np.moveaxis(v, 0, 2) for k, v in out.items()}


def _save_npy(path: Path, array: np.ndarray) -> Path:
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.save(f, array, allow_pickle=False)
    return path


def _write_npz(maps: TractionMaps, path: Path) -> list:
    arrays = dict(_image_stack(maps), optocell_meta=np.array(json.dumps(_meta(maps))))
    if maps.mask is not None:
        arrays["mask"] = maps.mask
    buf = _io.BytesIO()
    np.savez(buf, **arrays)  # uncompressed: TFM maps hardly compress and zlib costs seconds per stack
    with atomic_path(path) as tmp:
        tmp.write_bytes(buf.getvalue())
    return [path]


def _write_npy(maps: TractionMaps, prefix: str) -> list:
    written = [_save_npy(Path(f"{prefix}{k}.npy"), v) for k, v in _image_stack(maps).items()]
    side = Path(f"{prefix}meta.json")
    with atomic_path(side) as tmp:
        tmp.write_text(json.dumps(_meta(maps), indent=1), encoding="utf-8")
    return written + [side]


def _write_tiff(maps: TractionMaps, prefix: str) -> list:
    import tifffile

    written = []
    for k, v in _image_stack(maps).items():
        path = Path(f"{prefix}{k}.tif")
        with atomic_path(path) as tmp:
            pages = np.moveaxis(v, 2, 0)  # one page per frame, as microscopy stacks are
            tifffile.imwrite(tmp, pages.astype(np.float64), photometric="minisblack",
                             metadata=_meta(maps, array_axes="t,y,x"))
        written.append(path)
    return written


def _write_pytfm(maps: TractionMaps, path: Path, bead_pixel_um: float) -> list:
    """pyTFM's files: NNtx.npy, NNty.npy [Pa], NNu.npy, NNv.npy [bead-image pixels], image axes."""
    if maps.n_frames == 1:
        prefixes = [str(path)]
    else:
        prefixes = [str(path / f"{int(f):02d}") for f in maps.frames]
    written = []
    for i, pre in enumerate(prefixes):
        written += [_save_npy(Path(f"{pre}tx.npy"), maps.tx_kPa[i] * 1e3),
                    _save_npy(Path(f"{pre}ty.npy"), -maps.ty_kPa[i] * 1e3)]
        if maps.has_displacement:
            written += [_save_npy(Path(f"{pre}u.npy"), maps.ux_um[i] / bead_pixel_um),
                        _save_npy(Path(f"{pre}v.npy"), -maps.uy_um[i] / bead_pixel_um)]
    return written


def _write_mat(maps: TractionMaps, path: Path, bead_pixel_um: float) -> list:
    """Easy-to-use TFM's layout: TFM_results(frame).pos/.traction/.displacement, TFM_settings."""
    import scipy.io

    X, Y = maps.xy_um()
    pos = np.column_stack([X.ravel() / bead_pixel_um, -Y.ravel() / bead_pixel_um])  # image pixels
    names = ["pos", "traction", "traction_magnitude"] + (["displacement"] if maps.has_displacement else [])
    res = np.empty((1, maps.n_frames), dtype=[(n, object) for n in names])
    for i in range(maps.n_frames):
        t = np.column_stack([maps.tx_kPa[i].ravel(), -maps.ty_kPa[i].ravel()]) * 1e3  # Pa, image axes
        res[0, i]["pos"], res[0, i]["traction"] = pos, t
        res[0, i]["traction_magnitude"] = np.hypot(t[:, 0], t[:, 1])[:, None]
        if maps.has_displacement:
            res[0, i]["displacement"] = np.column_stack([maps.ux_um[i].ravel(), -maps.uy_um[i].ravel()]) / bead_pixel_um
    settings = {"micrometer_per_pix": float(bead_pixel_um), "meshsize": maps.pixel_um / bead_pixel_um}
    buf = _io.BytesIO()
    scipy.io.savemat(buf, {"TFM_results": res, "TFM_settings": settings})
    with atomic_path(path) as tmp:
        tmp.write_bytes(buf.getvalue())
    return [path]


def _write_csv(maps: TractionMaps, path: Path) -> list:
    X, Y = maps.xy_um()
    cols = ["x_um", "y_um", "tx_kPa", "ty_kPa"] + (["ux_um", "uy_um"] if maps.has_displacement else [])
    cols.append("time_s" if maps.times_s is not None else "frame")
    n, px = maps.n_frames, X.size
    tag = maps.times_s if maps.times_s is not None else maps.frames.astype(float)
    parts = [np.tile(X.ravel(), n), np.tile(Y.ravel(), n), maps.tx_kPa.ravel(), maps.ty_kPa.ravel()]
    if maps.has_displacement:
        parts += [maps.ux_um.ravel(), maps.uy_um.ravel()]
    parts.append(np.repeat(tag, px))
    buf = _io.StringIO()
    fmt = ["%.17g"] * (len(parts) - 1) + (["%.17g"] if maps.times_s is not None else ["%d"])
    np.savetxt(buf, np.column_stack(parts), fmt=fmt, delimiter=",", header=",".join(cols), comments="")
    with atomic_path(path) as tmp:
        tmp.write_text(buf.getvalue(), encoding="utf-8")
    return [path]


def write_maps(maps: TractionMaps, path, fmt: str, *, bead_pixel_um: Optional[float] = None) -> list:
    """Write ``maps`` as ``fmt`` (one of :data:`WRITE_FORMATS`); returns the files written.

    ``path``: npz/mat/csv a file; pytfm a prefix (``DIR/04``; a folder for several frames,
    prefixes ``NN`` = frame numbers); npy/tiff a prefix (``DIR/cell_`` → ``DIR/cell_Tx.npy``).
    ``bead_pixel_um`` the pixel size the pytfm/mat displacement (and .mat positions) are
    counted in (default: the map's grid spacing). Values are written in image axes where the
    format is an image array (module docstring), so :func:`read_maps` gives the same numbers.
    """
    if fmt not in WRITE_FORMATS:
        raise InputError(f"fmt: must be one of {', '.join(WRITE_FORMATS)}, got {fmt!r}")
    bead = maps.pixel_um if bead_pixel_um is None else _positive(bead_pixel_um, "bead_pixel_um")
    p = Path(path)
    if fmt in ("pytfm",) and maps.n_frames > 1:
        p.mkdir(parents=True, exist_ok=True)
    else:
        p.parent.mkdir(parents=True, exist_ok=True)
    writers = {"npz": lambda: _write_npz(maps, p), "npy": lambda: _write_npy(maps, str(p)),
               "tiff": lambda: _write_tiff(maps, str(p)), "pytfm": lambda: _write_pytfm(maps, p, bead),
               "mat": lambda: _write_mat(maps, p, bead), "csv": lambda: _write_csv(maps, p)}
    written = writers[fmt]()
    log.info("wrote %s maps: %s", fmt, ", ".join(str(w) for w in written))
    return written
