"""The pixel grid of an image: pixel indices ↔ µm coordinates.

Coordinate convention (used by every image function of optocell)
-----------------------------------------------------------------
Pixel ``(row i, column j)`` has its centre at

* ``origin="center"`` (default): ``x = (j - (W-1)/2) * p``, ``y = ((H-1)/2 - i) * p``,
  i.e. the image centre is (0, 0);
* ``origin="lower_left"``: ``x = (j + 1/2) * p``, ``y = (H - 1/2 - i) * p``, i.e. the outer
  lower-left corner of the image is (0, 0);
* ``origin=(x0, y0)``: like ``"center"`` but the image centre sits at ``(x0, y0)`` µm;

with ``p`` the pixel size in µm. **x points right (increasing column), y points up
(decreasing row).** Angles are measured counter-clockwise from +x in this frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence, Union

import numpy as np

from .errors import InputError

__all__ = ["Origin", "PixelGrid"]

Origin = Union[str, Sequence[float]]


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
