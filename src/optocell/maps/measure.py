"""Measurements on traction maps, per frame (issue 18): strain energy, contractility, forces.

Every sum runs over the *region*: the mask when the maps carry one, else every pixel with a
finite traction; NaN pixels inside a mask are left out (holes, not errors). With dA = p² the
pixel area [µm²] and f = T dA the pixel force [nN]:

* ``strain_energy_pJ`` = ½ Σ T·u dA (kPa × µm × µm² = nN·µm = fJ, reported in pJ). It needs the
  displacement: the measured one when the maps hold it, else the displacement of the traction
  field on the substrate (:func:`optocell.tfm.forward_displacement` with ``E_s``, ``nu_s``,
  ``h_s``: the whole map's traction, NaN as 0), recorded as ``energy_from``; without either it
  is ``None`` (reported missing). pyTFM also sums ½ T·u dA over the mask (it subtracts a 20th
  percentile background first; optocell does not).
* ``contractility_nN``: pyTFM's definition (``contractillity`` in ``pyTFM/TFM_functions.py``,
  fabrylab/pyTFM): the force epicentre c solves A c = b with, in pixel indices (x = column,
  y = row) and SI units (T in Pa, f in N), A = [[Σ(|T|² + f_x²), Σ f_x f_y], [Σ f_x f_y,
  Σ(|T|² + f_y²)]], b = [Σ(x|T|² + f_x (T·f)), Σ(y|T|² + f_y (T·f))] (tractions outside the
  region set to 0; the f terms are ~dA² ≈ 1e-24 of the |T|² terms, so c is the |T|²-weighted
  centroid); the contractility is Σ f·(c − r)/|c − r| (the pixel at c left out), positive for
  a contractile cell. We evaluate exactly that, then report c in µm.
* ``total_abs_force_nN`` = Σ |f|; ``net_force_nN`` = |Σ f| and ``net_force_ratio`` = |Σ f| / Σ |f|
  (0 for a balanced map); ``torque_nN_um`` = Σ (r − r₀) × f (z component, counter-clockwise
  positive with optocell's y up) about the region's centroid r₀ and ``torque_ratio`` =
  |torque| / Σ |r − r₀||f|; ``area_um2`` the region's area; ``max_traction_kPa`` max |T|.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Optional

import numpy as np

from ..errors import InputError
from ..tfm import forward_displacement
from ..tractionmaps import TractionMaps

__all__ = ["FrameMeasures", "measure_maps", "measure_frame", "contractility_pytfm", "MEASURE_KEYS"]

#: the per-frame keys (units in the names), in the order of tables
MEASURE_KEYS = ("strain_energy_pJ", "contractility_nN", "total_abs_force_nN", "net_force_nN", "net_force_ratio",
                "torque_nN_um", "torque_ratio", "area_um2", "max_traction_kPa", "mean_traction_kPa",
                "force_center_x_um", "force_center_y_um", "n_pixels")


@dataclass(frozen=True)
class FrameMeasures:
    """The measures of one frame (module docstring for the definitions)."""

    frame: int
    time_s: Optional[float]
    strain_energy_pJ: Optional[float]
    contractility_nN: float
    total_abs_force_nN: float
    net_force_nN: float
    net_force_ratio: float
    torque_nN_um: float
    torque_ratio: float
    area_um2: float
    max_traction_kPa: float
    mean_traction_kPa: float
    force_center_x_um: float
    force_center_y_um: float
    n_pixels: int

    def to_dict(self) -> dict:
        return asdict(self)


def contractility_pytfm(tx_kPa, ty_kPa, region, pixel_um: float):
    """pyTFM's contractility [nN] and force epicentre (column, row) in pixel indices.

    ``tx_kPa, ty_kPa`` in **image axes** (y along increasing row, as pyTFM's arrays), region
    a bool array; computed in pyTFM's units (Pa, N, pixels) as the module docstring says.
    """
    tx = np.where(region, np.nan_to_num(tx_kPa) * 1e3, 0.0)  # Pa
    ty = np.where(region, np.nan_to_num(ty_kPa) * 1e3, 0.0)
    area = (pixel_um * 1e-6) ** 2  # m²
    fx, fy = tx * area, ty * area  # N
    t2 = tx**2 + ty**2
    rows, cols = np.indices(tx.shape, dtype=float)
    tf = tx * fx + ty * fy
    A = np.array([[np.sum(t2 + fx**2), np.sum(fx * fy)], [np.sum(fx * fy), np.sum(t2 + fy**2)]])
    b = np.array([np.sum(cols * t2 + fx * tf), np.sum(rows * t2 + fy * tf)])
    if not np.any(t2 > 0):
        return 0.0, (float("nan"), float("nan"))
    cx, cy = np.linalg.solve(A, b)
    dx, dy = cx - cols, cy - rows
    dist = np.hypot(dx, dy)
    with np.errstate(invalid="ignore", divide="ignore"):
        proj = (fx * dx + fy * dy) / dist
    return float(np.nansum(proj) * 1e9), (float(cx), float(cy))  # N → nN


def measure_frame(tx, ty, region, pixel_um: float, origin_um=(0.0, 0.0), ux=None, uy=None, *, frame: int = 0,
                  time_s: Optional[float] = None) -> FrameMeasures:
    """The measures of one frame: (ny, nx) arrays in optocell's axes (y up, [kPa], [µm])."""
    region = np.asarray(region, bool) & np.isfinite(tx) & np.isfinite(ty)
    if not region.any():
        raise InputError("mask: the region holds no pixel with a finite traction")
    dA = pixel_um**2
    ny, nx = tx.shape
    X = np.broadcast_to(origin_um[0] + pixel_um * np.arange(nx)[None, :], (ny, nx))
    Y = np.broadcast_to(origin_um[1] - pixel_um * np.arange(ny)[:, None], (ny, nx))
    t_x, t_y, x, y = tx[region], ty[region], X[region], Y[region]
    fx, fy = t_x * dA, t_y * dA  # nN
    mag = np.hypot(t_x, t_y)
    total = float(np.sum(mag) * dA)
    net = float(np.hypot(fx.sum(), fy.sum()))
    x0, y0 = x.mean(), y.mean()
    torque = float(np.sum((x - x0) * fy - (y - y0) * fx))
    lever = float(np.sum(np.hypot(x - x0, y - y0) * np.hypot(fx, fy)))
    energy = None
    if ux is not None:
        ok = np.isfinite(ux[region]) & np.isfinite(uy[region])
        energy = float(0.5 * np.sum((t_x * ux[region] + t_y * uy[region])[ok]) * dA * 1e-3)  # fJ → pJ
    c, (col, row) = contractility_pytfm(np.where(region, tx, 0.0), np.where(region, -ty, 0.0), region, pixel_um)
    return FrameMeasures(frame=int(frame), time_s=None if time_s is None else float(time_s), strain_energy_pJ=energy,
                         contractility_nN=c, total_abs_force_nN=total, net_force_nN=net,
                         net_force_ratio=net / total if total > 0 else 0.0, torque_nN_um=torque,
                         torque_ratio=abs(torque) / lever if lever > 0 else 0.0, area_um2=float(region.sum() * dA),
                         max_traction_kPa=float(mag.max()), mean_traction_kPa=float(mag.mean()),
                         force_center_x_um=float(origin_um[0] + pixel_um * col),
                         force_center_y_um=float(origin_um[1] - pixel_um * row), n_pixels=int(region.sum()))


def _displacement(maps: TractionMaps, i: int, E_kPa, nu, h_um):
    """(ux, uy, source) of frame i: measured, else forward from the traction, else (None, None, None)."""
    if maps.has_displacement:
        return maps.ux_um[i], maps.uy_um[i], "measured displacement"
    if E_kPa is None:
        return None, None, None
    if nu is None:
        raise InputError("nu_s: computing the displacement from the traction needs the substrate Poisson ratio")
    ux, uy = forward_displacement(maps.tx_kPa[i], maps.ty_kPa[i], maps.pixel_um, E_kPa, nu, h_um, y_up=True)
    where = "half-space" if h_um is None or not np.isfinite(h_um) else f"layer h_s = {float(h_um):g} µm"
    return ux, uy, f"forward displacement of the traction (E_s = {float(E_kPa):g} kPa, nu_s = {float(nu):g}, {where})"


def measure_maps(maps: TractionMaps, *, E_kPa: Optional[float] = None, nu: Optional[float] = None,
                 h_um: Optional[float] = None) -> tuple:
    """Measures of every frame → (list of :class:`FrameMeasures`, info dict).

    The region is ``maps.mask`` (else every finite pixel); the energy uses the measured
    displacement, else the forward displacement with ``E_kPa``, ``nu``, ``h_um`` (None =
    half-space), else it is None. ``info``: the region and where the energy came from.
    """
    region = maps.mask if maps.mask is not None else np.ones(maps.shape, bool)
    rows, source = [], None
    for i in range(maps.n_frames):
        ux, uy, source = _displacement(maps, i, E_kPa, nu, h_um)
        t = None if maps.times_s is None else maps.times_s[i]
        try:
            rows.append(measure_frame(maps.tx_kPa[i], maps.ty_kPa[i], region, maps.pixel_um, maps.origin_um, ux, uy,
                                      frame=maps.frames[i], time_s=t))
        except InputError as exc:
            where = "" if maps.n_frames == 1 else f" (frame {maps.frames[i]})"
            raise InputError(f"{exc}{where}") from None
    info = {"region": "mask" if maps.mask is not None else "all pixels with a finite traction",
            "energy_from": source or "missing: the maps hold no displacement and no substrate (`E_s`) was given",
            "pixel_area_um2": maps.pixel_um**2}
    return rows, info
