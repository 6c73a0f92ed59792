"""The layer model as a traction map (issue 18): unit-stress traction maps at any l_p.

A :class:`MapModel` ties one pattern's system to one (cropped) map grid and registration:
its probes (:func:`optocell.gridmaps.grid_probes`) and its reduced basis in Y
(:func:`optocell.gridmaps.y_basis`) are built once, so :meth:`MapModel.unit_maps` at a new
l_p costs two small dense products (no mesh, no assembly, no factorization).

Motor modes (the linear coefficients of a fit, stress in kPa):

=============  ==========================================  =============================
mode           loads (columns of the unit maps)            coefficients β
=============  ==========================================  =============================
isotropic      N = I                                       σ
aic:free       N = e_x⊗e_x, e_y⊗e_y                        (σ, σ r), r = (1 - A)/(1 + A)
tensor:free    e_x⊗e_x, e_y⊗e_y, e_x⊗e_y + e_y⊗e_x          (σ Nxx, σ Nyy, σ Nxy)
fixed          the motor field of the system (any spec)     σ
=============  ==========================================  =============================
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from .. import gridmaps as gm

log = logging.getLogger(__name__)

__all__ = ["MOTOR_MODES", "MapModel", "unit_tensors", "motor_mode"]

MOTOR_MODES = ("isotropic", "aic:free", "tensor:free")


def motor_mode(motor: str) -> str:
    """'isotropic', 'aic:free', 'tensor:free' or 'fixed' (any other motor spec)."""
    s = str(motor).strip().lower()
    return s if s in MOTOR_MODES else "fixed"


def unit_tensors(mode: str, system=None) -> np.ndarray:
    """(k, 2, 2) orientation tensors of the coefficients of ``mode`` (fixed: the system's, if constant)."""
    xx, yy, xy = np.diag([1.0, 0.0]), np.diag([0.0, 1.0]), np.array([[0.0, 1.0], [1.0, 0.0]])
    if mode == "isotropic":
        return np.eye(2)[None]
    if mode == "aic:free":
        return np.stack([xx, yy])
    if mode == "tensor:free":
        return np.stack([xx, yy, xy])
    T = system.ops.motor.region_tensors if system is not None else None
    if T is not None and all(np.array_equal(T[0], t) for t in T):
        return np.asarray(T[0], float)[None]
    return np.full((1, 2, 2), np.nan)  # region-dependent field: no single tensor


def _loads(system, mode: str) -> np.ndarray:
    if mode == "fixed":
        return system.ops.f_motor[:, None]
    F = gm.unit_tensor_loads(system.ops)
    if mode == "isotropic":
        return (F[:, 0] + F[:, 1])[:, None]
    return F[:, :2] if mode == "aic:free" else F


@dataclass(eq=False)
class MapModel:
    """Unit-stress traction maps of ``system`` on ``grid`` placed by ``registration``."""

    system: object
    grid: gm.Grid
    registration: gm.Registration
    mode: str
    lp_range_um: tuple
    supersample: int = 3  #: sub-points per pixel side: the model traction is a pixel average

    def __post_init__(self):
        self.loads = _loads(self.system, self.mode)
        self.basis = gm.y_basis(self.system, self.loads, self.lp_range_um)
        self.set_registration(self.registration)

    def set_registration(self, registration: gm.Registration) -> None:
        self.registration = registration
        self.probes = gm.grid_probes(self.system.ops, self.grid, registration, self.supersample)
        self.PV = self.probes.P_traction @ self.basis.V  # (2 n_in, m): pixel-mean traction rows
        self._cache = {}

    @property
    def k(self) -> int:
        return self.loads.shape[1]

    def unit_nodal(self, lp_um: float) -> np.ndarray:
        """(n_dofs, k) layer displacement [µm] per 1 kPa of each coefficient: u = -h_c U(Y)."""
        Y = float(gm.y_of_lp(self.system.model.cell, lp_um))
        self.basis.ensure(Y)
        return -self.system.tension_per_kPa * self.basis.unit(Y)

    def unit_maps(self, lp_um: float) -> np.ndarray:
        """(k, 2, ny, nx) traction [kPa] of 1 kPa per coefficient (zero off the adhesive region)."""
        key = round(float(lp_um), 12)
        if key not in self._cache:
            Y = float(gm.y_of_lp(self.system.model.cell, lp_um))
            self.basis.ensure(Y)
            c = self.basis.coefficients(Y)  # (m, k)
            v = (-self.system.tension_per_kPa * Y) * (self.PV @ c)  # (2 n_in, k), pattern frame
            n = self.probes.n_in
            v = np.einsum("ab,bnk->ank", self.probes.rotation, v.reshape(2, n, -1))
            maps = self.probes.to_maps(v, adhesive_only=True)  # (2, ny, nx, k)
            if len(self._cache) > 256:
                self._cache.clear()
            self._cache[key] = np.moveaxis(maps, -1, 0)
        return self._cache[key]
