"""Traction maps on a regular grid: the data class every map reader returns (issue 18).

A :class:`TractionMaps` holds one or more frames of a traction-force-microscopy result in the
internal units: traction kPa (= nN/µm²), displacement µm, grid spacing µm, time s.

Axis convention (kept everywhere in optocell's maps, docs/maps.md): arrays are indexed
``[frame, row, column]``; **x grows with the column index and y grows towards row 0** (row 0 is
the top row of the image; y points up, as in :mod:`optocell.pixelgrid` and in the model's pattern
coordinates), so pixel ``[i, j]``'s centre is ``(x0 + j p, y0 − i p)`` with ``origin_um`` =
``(x0, y0)`` pixel ``[0, 0]``'s centre and ``p`` the spacing. ``tx``/``ux`` are the components
along +x, ``ty``/``uy`` along +y (up). TFM software writes image arrays whose y component is
along increasing row (pyTFM, Easy-to-use TFM): :mod:`optocell.io.maps` negates it on reading and
back on writing. The readers' default origin puts the grid's centre at (0, 0) (pixelgrid's
``origin="center"``).

It lives in the core (a plain frozen dataclass between stages, like :mod:`optocell.shapes`) so
that both :mod:`optocell.io.maps` (readers/writers) and :mod:`optocell.maps` (measurements,
fits) use it without the workflow packages importing each other.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from .errors import InputError

__all__ = ["TractionMaps"]


def _stack(a, name: str) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.ndim == 2:
        a = a[None]
    if a.ndim != 3:
        raise InputError(f"{name}: expected an array (ny, nx) or (n_frames, ny, nx), got shape {a.shape}")
    return a


@dataclass(frozen=True, eq=False)
class TractionMaps:
    """Traction (and optionally displacement) maps of ``n_frames`` frames on one grid.

    ``tx_kPa, ty_kPa`` (n_frames, ny, nx) [kPa], NaN = no data; ``ux_um, uy_um`` the same shape
    [µm] or None; ``pixel_um`` the grid spacing [µm]; ``origin_um`` (x, y) of pixel [0, 0]'s
    centre [µm] (None: the grid's centre is (0, 0)); ``times_s`` (n_frames,) [s] or None; ``frames`` (n_frames,) ints; ``mask``
    (ny, nx) bool or None; ``record`` what was read: files, sha256, the format, every unit
    conversion. 2-D arrays are taken as one frame.
    """

    tx_kPa: np.ndarray
    ty_kPa: np.ndarray
    pixel_um: float
    ux_um: Optional[np.ndarray] = None
    uy_um: Optional[np.ndarray] = None
    origin_um: Optional[tuple] = None
    times_s: Optional[np.ndarray] = None
    frames: Optional[np.ndarray] = None
    mask: Optional[np.ndarray] = None
    record: dict = field(default_factory=dict)

    def __post_init__(self):
        tx, ty = _stack(self.tx_kPa, "tx_kPa"), _stack(self.ty_kPa, "ty_kPa")
        if tx.shape != ty.shape:
            raise InputError(f"ty_kPa: shape {ty.shape} differs from tx_kPa's {tx.shape}")
        put = lambda name, value: object.__setattr__(self, name, value)
        put("tx_kPa", tx)
        put("ty_kPa", ty)
        for name in ("ux_um", "uy_um"):
            v = getattr(self, name)
            if v is not None:
                v = _stack(v, name)
                if v.shape != tx.shape:
                    raise InputError(f"{name}: shape {v.shape} differs from the traction's {tx.shape}")
                put(name, v)
        if (self.ux_um is None) != (self.uy_um is None):
            raise InputError("ux_um: give both displacement components or neither")
        p = float(self.pixel_um)
        if not (p > 0 and np.isfinite(p)):
            raise InputError(f"pixel_um: must be a finite number > 0 µm, got {self.pixel_um!r}")
        put("pixel_um", p)
        if self.origin_um is None:  # the grid's centre at (0, 0), as pixelgrid's origin="center"
            ny, nx = tx.shape[1:]
            put("origin_um", (-(nx - 1) / 2 * p, (ny - 1) / 2 * p))
        ox, oy = (float(v) for v in self.origin_um)
        put("origin_um", (ox, oy))
        self._check_frames(tx.shape[0])
        if self.mask is not None:
            m = np.asarray(self.mask, dtype=bool)
            if m.shape != tx.shape[1:]:
                raise InputError(f"mask: shape {m.shape} differs from the map grid {tx.shape[1:]}")
            put("mask", m)
        put("record", dict(self.record))

    def _check_frames(self, n: int) -> None:
        put = lambda name, value: object.__setattr__(self, name, value)
        frames = np.arange(n) if self.frames is None else np.asarray(self.frames).astype(int).ravel()
        if frames.shape != (n,):
            raise InputError(f"frames: {frames.size} frame numbers for {n} frames")
        put("frames", frames)
        if self.times_s is not None:
            t = np.asarray(self.times_s, dtype=float).ravel()
            if t.shape != (n,) or not np.isfinite(t).all():
                raise InputError(f"times_s: expected {n} finite times [s], got {t.size}")
            put("times_s", t)

    # ------------------------------------------------------------------ views
    @property
    def n_frames(self) -> int:
        return int(self.tx_kPa.shape[0])

    @property
    def shape(self) -> tuple:
        """(ny, nx) of the grid."""
        return tuple(self.tx_kPa.shape[1:])

    @property
    def has_displacement(self) -> bool:
        return self.ux_um is not None

    @property
    def valid(self) -> np.ndarray:
        """(n_frames, ny, nx) bool: where both traction components are finite."""
        return np.isfinite(self.tx_kPa) & np.isfinite(self.ty_kPa)

    def xy_um(self):
        """(X, Y) [µm], each (ny, nx): the pixel centres (x grows with the column, y towards row 0)."""
        ny, nx = self.shape
        x = self.origin_um[0] + self.pixel_um * np.arange(nx)
        y = self.origin_um[1] - self.pixel_um * np.arange(ny)
        return np.meshgrid(x, y)

    def frame(self, i: int) -> "TractionMaps":
        """Frame ``i`` (an index 0..n_frames-1) as a one-frame :class:`TractionMaps`."""
        if not -self.n_frames <= int(i) < self.n_frames:
            raise InputError(f"frame: index {i} outside 0..{self.n_frames - 1}")
        s = slice(int(i) % self.n_frames, int(i) % self.n_frames + 1)
        pick = lambda a: None if a is None else a[s]
        return dataclasses.replace(self, tx_kPa=self.tx_kPa[s], ty_kPa=self.ty_kPa[s], ux_um=pick(self.ux_um),
                                   uy_um=pick(self.uy_um), times_s=pick(self.times_s), frames=self.frames[s])

    def with_mask(self, mask, note: Optional[dict] = None) -> "TractionMaps":
        """A copy with ``mask`` (ny, nx) bool; ``note`` is recorded under ``record['mask']``."""
        record = dict(self.record)
        if note is not None:
            record["mask"] = note
        return dataclasses.replace(self, mask=mask, record=record)
