"""Static equilibrium under a constant motor stress (Eqs. 1, 27): (K + M_Y) u = -T f."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import observables as obs
from .errors import require_finite
from .system import System

__all__ = ["StaticResult", "unit_displacement", "solve_static"]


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
        xy = np.asarray(xy, dtype=float)
        P = self.system.ops.basis.probes(xy)  # (2n, ndofs): x components of all points, then y
        return (P @ self.u).reshape(2, xy.shape[1])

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


def unit_displacement(system: System) -> np.ndarray:
    """Static displacement for a motor tension of 1 nN/µm (cached)."""
    return system.cached("u_unit", lambda: -system.static_solver.solve(system.ops.f_motor))


def solve_static(system: System, sigma_kPa: float) -> StaticResult:
    """Equilibrium displacement for motor stress σ [kPa] (tension σ h_c) and its observables.

    Parameters
    ----------
    system : System
    sigma_kPa : float
        Background motor stress σ_back [kPa].

    Returns
    -------
    StaticResult
        Fields, probes and ``strain_energy_pJ``, ``total_force_nN``, ``summary()``.

    Examples
    --------
    >>> from optocell import Model, analytic, build_system, disc, solve_static
    >>> r = solve_static(build_system(disc(300.0), Model(lp=4.0), "isotropic", mesh_size_um=3.0), 4.0)
    >>> exact = analytic.strain_energy_pJ(analytic.radius_from_area(300.0), 4.0, 4.0)  # Eq. 11
    >>> abs(r.strain_energy_pJ / exact - 1) < 0.02
    True
    """
    s = require_finite(sigma_kPa, "sigma_back")
    u = s * system.tension_per_kPa * unit_displacement(system)
    U = float(obs.strain_energy_pJ(system.ops, system.energy_coeff, u))
    F = float(obs.total_force_nN(system.ops, system.Y, u))
    return StaticResult(system, s, u, U, F)
