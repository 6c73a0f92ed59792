"""Cell masks on the map grid (issue 18).

A mask is a PNG/TIFF image (non-zero = cell) or a ``.npy`` array, either at the map's
resolution or at any resolution covering the same field of view (a mask drawn on the bead or
bright-field images, as pyTFM's masks are): it is then resampled to the grid by area (the
fraction of mask pixels over each map pixel, scikit-image's anti-aliased ``resize``; a map
pixel belongs to the cell when half of it does). Holes are filled
(``scipy.ndimage.binary_fill_holes``). Row 0 of the mask is row 0 of the map (image axes).

One :class:`~optocell.InputError` line for: an unreadable file, an empty mask, a mask whose
aspect ratio does not match the map's grid (it cannot cover the same field of view), a mask that
covers no map pixel with data (outside the map).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy import ndimage

from ..errors import InputError
from ..imagefiles import read_mask, skimage_module
from ..tractionmaps import TractionMaps

__all__ = ["read_mask_file", "mask_on_grid", "apply_mask"]


def read_mask_file(path, field: str = "mask") -> np.ndarray:
    """A mask file (PNG/TIFF image or .npy array) as a 2-D bool array (non-zero = cell)."""
    p = Path(path)
    if p.suffix.lower() != ".npy":
        return read_mask(p, field=field)
    if not p.is_file():
        raise InputError(f"{field}: file {str(p)!r} does not exist")
    try:
        a = np.load(p, allow_pickle=False)
    except (ValueError, OSError) as exc:
        raise InputError(f"{field}: cannot read {str(p)!r} as a .npy array ({exc.__class__.__name__})") from None
    a = np.squeeze(np.asarray(a))
    if a.ndim != 2 or a.dtype.kind not in "biuf":
        raise InputError(f"{field}: {str(p)!r} must hold a 2-D numeric array, got shape {a.shape}")
    m = np.nan_to_num(a.astype(float)) != 0
    if not m.any():
        raise InputError(f"{field}: mask {str(p)!r} is empty (no non-zero pixel)")
    return m


def mask_on_grid(mask: np.ndarray, shape: tuple, *, field: str = "mask", name: str = "the mask") -> tuple:
    """``mask`` resampled to the grid ``shape`` (ny, nx), holes filled → (bool array, note)."""
    mask = np.asarray(mask, bool)
    ny, nx = shape
    H, W = mask.shape
    note = {"file_shape": [H, W], "grid_shape": [ny, nx]}
    if (H, W) != (ny, nx):
        scale = W / nx  # mask pixels per map pixel, from x; y must agree within one map pixel
        if abs(H / scale - ny) > 1.0:
            raise InputError(f"{field}: {name} is {H}x{W} pixels, the map grid {ny}x{nx}; the aspect ratios differ, "
                             "so the mask cannot cover the map's field of view (give a mask at the map's resolution or "
                             "drawn on the whole image)")
        resize = skimage_module("transform").resize
        frac = resize(mask.astype(float), (ny, nx), order=1, anti_aliasing=True, mode="edge")
        mask = frac >= 0.5
        note["resampled"] = f"area fraction >= 0.5 on the {ny}x{nx} grid ({W / nx:.4g} mask pixels per map pixel)"
    filled = ndimage.binary_fill_holes(mask)
    note["holes_filled_px"] = int(filled.sum() - mask.sum())
    if not filled.any():
        raise InputError(f"{field}: {name} covers no pixel of the {ny}x{nx} map grid")
    return filled, note


def apply_mask(maps: TractionMaps, path, field: str = "mask") -> TractionMaps:
    """``maps`` with the mask of file ``path`` on its grid (recorded under ``record['mask']``)."""
    import hashlib

    p = Path(path)
    raw = read_mask_file(p, field)
    grid, note = mask_on_grid(raw, maps.shape, field=field, name=f"mask {str(p)!r}")
    if not (grid & maps.valid.any(axis=0)).any():
        raise InputError(f"{field}: mask {str(p)!r} lies outside the map's data (it covers no pixel with a finite "
                         "traction)")
    note.update(path=str(p), sha256=hashlib.sha256(p.read_bytes()).hexdigest(),
                area_um2=float(grid.sum() * maps.pixel_um**2))
    return maps.with_mask(grid, note)
