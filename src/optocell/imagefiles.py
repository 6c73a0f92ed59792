"""Image files: reading TIFF/PNG images and binary masks, writing sample images.

Images are read as 2-D float64 arrays of raw intensities (an 8-bit image gives 0..255, 16-bit
0..65535); RGB(A) images are converted to grey by averaging the colour channels. A mask is every
non-zero pixel. They need the optional extra ``optocell[image]`` (scikit-image, tifffile),
imported lazily (:func:`skimage_module`). Pixel coordinates in µm: :mod:`optocell.pixelgrid`.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

import numpy as np

from .errors import InputError

__all__ = ["skimage_module", "read_image", "read_mask", "check_mask", "write_image"]

log = logging.getLogger(__name__)

_IMAGE_SUFFIXES = (".tif", ".tiff", ".png", ".jpg", ".jpeg", ".bmp", ".gif")


def skimage_module(submodule: str):
    """Import ``skimage.<submodule>`` (the optional extra ``optocell[image]``) or raise a
    one-line :class:`InputError` saying how to install it."""
    import importlib

    try:
        return importlib.import_module(f"skimage.{submodule}")
    except ImportError:  # pragma: no cover - depends on the installation
        raise InputError("scikit-image: not installed; image analyses need it (install optocell[image])") from None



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
