"""Static equilibrium under a constant motor stress (Eqs. 1, 27): (K + M_Y) u = -T f."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import observables as obs
from .errors import require_finite
from .system import System


@dataclass(frozen=True, eq=False)
class StaticResult:
    system: System
    sigma_kPa: float
    u: np.ndarray  # nodal displacement vector [µm]
    strain_energy_pJ: float
    total_force_nN: float

    @property
    def adhesive_area_um2(self) -> float:
        return self.system.mesh.adhesive_area_um2

    def displacement_vertices(self) -> np.ndarray:
        """(N, 2) displacement at the mesh vertices [µm]."""
        return obs.nodal_displacement(self.system.ops, self.u)

    def traction_vertices_kPa(self) -> np.ndarray:
        return obs.traction_kPa(self.system.ops, self.system.Y, self.u)

    def stress_elements_nN_per_um(self) -> np.ndarray:
        lam, mu = self.system.lame
        return obs.stress_per_element(self.system.ops, lam, mu, self.u, self.sigma_kPa * self.system.tension_per_kPa)

    def displacement_at(self, xy: np.ndarray) -> np.ndarray:
        """Displacement (2, n) at arbitrary points (2, n) inside the cell [µm]."""
        P = self.system.ops.basis.probes(np.asarray(xy, dtype=float))
        return (P @ self.u).reshape(2, -1) if P.shape[0] == 2 * np.shape(xy)[1] else _probe_vector(self.system, xy, self.u)

    def summary(self) -> dict:
        d = {
            "strain_energy_pJ": self.strain_energy_pJ,
            "total_force_nN": self.total_force_nN,
            "sigma_back_kPa": self.sigma_kPa,
            "max_displacement_um": float(np.max(np.linalg.norm(self.displacement_vertices(), axis=1))),
            "max_traction_kPa": float(np.max(np.linalg.norm(self.traction_vertices_kPa(), axis=1))),
        }
        d.update(self.system.describe())
        d.update(self.system.model.describe())
        return d


def _probe_vector(system, xy, u):
    from skfem import Basis, ElementTriP2

    # probe each component with the scalar P2 basis on the same mesh
    sb = system.cached("scalar_basis", lambda: Basis(system.mesh.skfem, ElementTriP2()))
    P = sb.probes(np.asarray(xy, dtype=float))
    nodal = system.ops.basis.nodal_dofs
    ux = u[system.ops.basis.element_dofs[0::2].T.ravel()] if False else None  # noqa: F841 (kept simple below)
    comp = _component_dofs(system)
    return np.stack([P @ u[comp[0]], P @ u[comp[1]]])


def _component_dofs(system):
    def build():
        b = system.ops.basis
        return b.split_indices()

    return system.cached("component_dofs", build)


def unit_displacement(system: System) -> np.ndarray:
    """Static displacement for a motor tension of 1 nN/µm (cached)."""
    return system.cached("u_unit", lambda: -system.static_solver.solve(system.ops.f_motor))


def solve_static(system: System, sigma_kPa: float) -> StaticResult:
    """Equilibrium displacement for motor stress σ [kPa] (tension σ h_c) and its observables."""
    s = require_finite(sigma_kPa, "sigma_back")
    u = s * system.tension_per_kPa * unit_displacement(system)
    U = float(obs.strain_energy_pJ(system.ops, system.energy_coeff, u))
    F = float(obs.total_force_nN(system.ops, system.Y, u))
    return StaticResult(system, s, u, U, F)
