"""Model → maps (issue 18, item 4): the model's traction and substrate displacement on a grid.

:func:`model_maps` samples the static solution of a system (T = Y u on the adhesive region, zero
elsewhere) at the pixel centres of a regular grid covering the cell plus a margin, and maps it
to the substrate displacement with the finite-thickness forward
(:func:`optocell.tfm.forward_displacement`). Grids follow the maps' convention (x with the
column, y up towards row 0; ``origin_um`` the centre of pixel [0, 0], the top-left one).

:func:`tfm_like` turns model maps into what a TFM pipeline would measure (used by the tests and
the example): the displacement averaged over a PIV interrogation window (a box of
``window_um``), sampled every ``step`` pixels, Gaussian noise of ``noise`` × max |u|, then the
FTTC inverse (:func:`optocell.tfm.fttc_traction`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .. import gridmaps as gm
from ..errors import InputError

__all__ = ["ModelMaps", "model_maps", "tfm_like", "forward_y_up", "fttc_y_up"]


@dataclass(frozen=True, eq=False)
class ModelMaps:
    """One frame of model maps: traction [kPa] and substrate displacement [µm] (ny, nx)."""

    tx_kPa: np.ndarray
    ty_kPa: np.ndarray
    ux_um: np.ndarray
    uy_um: np.ndarray
    pixel_um: float
    origin_um: tuple
    mask: np.ndarray  #: grid points inside the cell
    adhesive: np.ndarray  #: grid points on the adhesive region

    @property
    def grid(self) -> gm.Grid:
        ny, nx = self.tx_kPa.shape
        return gm.Grid(self.origin_um[0], self.pixel_um, nx, self.origin_um[1], -self.pixel_um, ny)


def _h(h_s_um):
    return None if h_s_um is None or not math.isfinite(float(h_s_um)) else float(h_s_um)


def forward_y_up(tx, ty, pixel_um, E_s_kPa, nu_s, h_s_um):
    """:func:`optocell.tfm.forward_displacement` of maps in the maps' axes (y up, towards row 0;
    ``y_up=True``: the y components are negated on the way in and out, since the kernel's
    cross term G_xy changes sign under y → -y); ``h_s_um`` None or inf: a half-space."""
    from ..tfm import forward_displacement

    return forward_displacement(tx, ty, pixel_um, E_s_kPa, nu_s, _h(h_s_um), y_up=True)


def fttc_y_up(ux, uy, pixel_um, E_s_kPa, nu_s, h_s_um, tikhonov: float = 0.0):
    """:func:`optocell.tfm.fttc_traction` of maps in the maps' axes (y up), see :func:`forward_y_up`."""
    from ..tfm import fttc_traction

    return fttc_traction(ux, uy, pixel_um, E_s_kPa, nu_s, _h(h_s_um), tikhonov=tikhonov, y_up=True)


_forward = forward_y_up


def model_maps(system, u: np.ndarray, pixel_um: float, *, margin_um: float = 20.0, E_s_kPa: float = 4.47,
               nu_s: float = 0.5, h_s_um: Optional[float] = 50.0,
               registration: Optional[gm.Registration] = None, grid: Optional[gm.Grid] = None,
               supersample: int = 3) -> ModelMaps:
    """Traction Y u and its substrate displacement on a grid of ``pixel_um`` covering the cell
    (bounding box + ``margin_um``, pixel centres on multiples of ``pixel_um``) or on ``grid``;
    each pixel holds the mean over ``supersample``² points (:func:`optocell.gridmaps.grid_probes`).

    Examples
    --------
    >>> from optocell import Model, build_system, disc, solve_static
    >>> s = build_system(disc(300.0), Model(lp=4.0), "isotropic", mesh_size_um=3.0)
    >>> m = model_maps(s, solve_static(s, 4.0).u, 2.0, margin_um=6.0)
    >>> m.tx_kPa.shape == m.ux_um.shape and bool(m.mask.any())
    True
    """
    reg = registration or gm.Registration()
    if grid is None:
        pts = reg.rotation @ system.mesh.points.T + np.asarray(reg.offset_um)[:, None]
        lo = np.floor((pts.min(axis=1) - margin_um) / pixel_um) * pixel_um
        hi = np.ceil((pts.max(axis=1) + margin_um) / pixel_um) * pixel_um
        n = np.round((hi - lo) / pixel_um).astype(int) + 1
        grid = gm.Grid(lo[0], pixel_um, n[0], hi[1], -pixel_um, n[1])  # row 0 on top, y up
    gp = gm.grid_probes(system.ops, grid, reg, supersample)
    T = gp.to_maps(gp.traction(u, system.Y), adhesive_only=True)
    if grid.dy > 0:
        raise InputError("grid: maps run y up (dy < 0: row 0 on top), got dy > 0")
    ux, uy = _forward(T[0], T[1], grid.dx, E_s_kPa, nu_s, h_s_um)
    flat_in = np.zeros(grid.nx * grid.ny, bool)
    flat_in[gp.inside] = True
    flat_adh = np.zeros_like(flat_in)
    flat_adh[gp.inside[gp.adhesive]] = True
    return ModelMaps(T[0], T[1], ux, uy, float(grid.dx), (grid.x0, grid.y0), flat_in.reshape(grid.shape),
                     flat_adh.reshape(grid.shape))


def tfm_like(m: ModelMaps, step: int, window_um: float, noise: float, rng, *, E_s_kPa: float, nu_s: float,
             h_s_um: Optional[float], tikhonov: float = 0.0) -> dict:
    """What a PIV + FTTC pipeline measures from ``m`` (module docstring): arrays on the grid of
    ``step`` × ``m.pixel_um``; returns tx, ty [kPa], ux, uy [µm], pixel_um, origin_um, mask."""
    from scipy import ndimage

    win = max(int(round(window_um / m.pixel_um)), 1)
    ux = ndimage.uniform_filter(m.ux_um, win, mode="constant")[::step, ::step]
    uy = ndimage.uniform_filter(m.uy_um, win, mode="constant")[::step, ::step]
    amp = noise * float(np.max(np.hypot(ux, uy)))
    ux = ux + amp * rng.standard_normal(ux.shape)
    uy = uy + amp * rng.standard_normal(uy.shape)
    p = m.pixel_um * step
    tx, ty = fttc_y_up(ux, uy, p, E_s_kPa, nu_s, h_s_um, tikhonov=tikhonov)
    return {"tx": tx, "ty": ty, "ux": ux, "uy": uy, "pixel_um": p, "origin_um": m.origin_um,
            "mask": m.mask[::step, ::step]}


def write_model_maps(folder, system, frames: list, spacing_um: float, *, substrate, times_s=None, record=None) -> list:
    """``--map-grid`` of static/simulate: ``maps.npz`` (all frames) and the pyTFM prefix
    ``maps_pytfm/`` (``NNtx.npy`` ... in Pa and grid pixels; ``maps_pytfm/00`` for one frame), both
    read by ``optocell map``; ``maps.json`` records the grid, the substrate of the forward
    (E_s, ν_s, h_s of the run), the frames and ``record`` (the run's inputs).

    ``frames``: nodal displacement vectors u [µm], one per frame, on one grid covering the cell
    plus 20 µm.
    """
    from pathlib import Path

    from ..io.jsoncsv import write_json
    from ..io.maps import write_maps
    from ..tractionmaps import TractionMaps

    folder = Path(folder)
    E, nu, h = substrate.E_s, substrate.nu_s, substrate.h_s
    first = model_maps(system, frames[0], spacing_um, E_s_kPa=E, nu_s=nu, h_s_um=h)
    ms = [first] + [model_maps(system, u, spacing_um, E_s_kPa=E, nu_s=nu, h_s_um=h, grid=first.grid) for u in frames[1:]]
    stack = lambda name: np.stack([getattr(m, name) for m in ms])  # noqa: E731
    maps = TractionMaps(stack("tx_kPa"), stack("ty_kPa"), first.pixel_um, ux_um=stack("ux_um"), uy_um=stack("uy_um"),
                        origin_um=first.origin_um, times_s=times_s, mask=first.mask)
    written = write_maps(maps, folder / "maps.npz", "npz")
    pytfm = folder / "maps_pytfm" if len(frames) > 1 else folder / "maps_pytfm" / "00"
    written += write_maps(maps, pytfm, "pytfm")
    meta = {"grid_spacing_um": first.pixel_um, "grid_shape": list(first.tx_kPa.shape), "origin_um": list(first.origin_um),
            "axes": "x along columns, y up (row 0 on top)", "n_frames": len(frames),
            "times_s": None if times_s is None else [float(t) for t in times_s],
            "traction": "T = Y u on the adhesive region (pixel means of 3 x 3 points), zero elsewhere [kPa]",
            "displacement": "substrate surface displacement of T, finite-thickness forward (optocell.tfm) [um]",
            "substrate": {"E_s_kPa": E, "nu_s": nu, "h_s_um": h},
            "pytfm_bead_pixel_um": first.pixel_um,  # u, v of the pyTFM files are in grid pixels
            "files": {"npz": "maps.npz", "pytfm": str(pytfm.relative_to(folder)) + ("/NN" if len(frames) > 1 else "")},
            "record": record or {}}
    written.append(write_json(folder / "maps.json", meta))
    return written
