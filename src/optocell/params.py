"""Physical parameters (Table 1, Eqs. 3, 6-8 of the supplement) and the internal unit system.

Internal units
--------------
One consistent system is used everywhere inside the library:

=============================  ======================  ==========================
quantity                       unit                    note
=============================  ======================  ==========================
length                         µm
time                           s
force                          nN
3D stress, modulus             kPa = nN/µm²            E_s, E_c, sigma_back, ...
2D tension (stress × h_c)      nN/µm = mN/m            Lamé λ, μ of the layer
viscosity (3D)                 kPa·s
spring-constant density Y      nN/µm³ = kPa/µm         1 nN/µm³ = 1e9 N/m³
traction T = Y u               kPa
energy                         fJ = nN·µm              reported as pJ (× 1e-3)
=============================  ======================  ==========================

This is also the system of the command line and the files (µm, µm², kPa, s, nN, pJ), so the
only conversion at the edges is energy fJ → pJ (:data:`FJ_PER_PJ`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace, asdict
from typing import Optional

from .errors import InputError, require_positive

__all__ = ["Substrate", "Adhesion", "Cell", "Model", "tension", "FJ_PER_PJ", "DEFAULT_AREA_UM2"]

#: 1 pJ = 1000 fJ (internal energy unit nN·µm = fJ)
FJ_PER_PJ = 1000.0

#: the default cell (pattern) area [µm²]: the paper's 1000 µm² patterns (the ``--area`` default)
DEFAULT_AREA_UM2 = 1000.0


def _check_poisson(value: float, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a number in (-1, 0.5], got {value!r}") from None
    if not (-1.0 < v <= 0.5):
        raise InputError(f"{name}: Poisson ratio must lie in (-1, 0.5], got {value!r}")
    return v


@dataclass(frozen=True)
class Substrate:
    """Elastic substrate (Table 1) and its spring-constant density (Eqs. 7-8).

    Attributes are in lab units: ``E_s`` kPa, ``h_s`` and ``L_c`` µm.

    Examples
    --------
    >>> from optocell import Substrate
    >>> round(Substrate(E_s=4.47).Y_s, 4)  # Eq. 7, nN/µm³
    0.3107
    >>> Substrate(E_s=8.94).Y_s / Substrate(E_s=4.47).Y_s  # linear in E_s
    2.0
    """

    E_s: float = 4.47  #: Young's modulus of the substrate [kPa]
    nu_s: float = 0.5  #: Poisson ratio of the substrate [-]
    h_s: float = 50.0  #: substrate thickness [µm]
    L_c: float = 50.0  #: lateral cell size entering h_eff, Eq. 8 [µm]

    def __post_init__(self):
        object.__setattr__(self, "E_s", require_positive(self.E_s, "E_s", "kPa"))
        object.__setattr__(self, "nu_s", _check_poisson(self.nu_s, "nu_s"))
        object.__setattr__(self, "h_s", require_positive(self.h_s, "h_s", "µm"))
        object.__setattr__(self, "L_c", require_positive(self.L_c, "L_c", "µm"))

    @property
    def h_eff(self) -> float:
        """Effective substrate thickness [µm], Eq. 8: 1/h_eff = 1/(2π h_s (1+ν_s)) + 1/L_c."""
        return 1.0 / (1.0 / (self.h_s * 2.0 * math.pi * (1.0 + self.nu_s)) + 1.0 / self.L_c)

    @property
    def Y_s(self) -> float:
        """Substrate spring-constant density Y_s = π E_s / h_eff [nN/µm³], Eq. 7."""
        return math.pi * self.E_s / self.h_eff


@dataclass(frozen=True)
class Adhesion:
    """Adhesion layer: Y_a = k_a / d² (Section 3).

    Examples
    --------
    >>> from optocell import Adhesion
    >>> Adhesion(k_a=2.5, d=1.0).Y_a  # nN/µm³
    2.5
    """

    k_a: float = 2.5  #: molecular stiffness of the adhesion bonds [nN/µm] (= 2.5 pN/nm)
    d: float = 1.0  #: distance between bonds [µm]

    def __post_init__(self):
        object.__setattr__(self, "k_a", require_positive(self.k_a, "k_a", "nN/µm"))
        object.__setattr__(self, "d", require_positive(self.d, "d", "µm"))

    @property
    def Y_a(self) -> float:
        """Adhesion-layer spring-constant density k_a/d² [nN/µm³]."""
        return self.k_a / self.d**2


@dataclass(frozen=True)
class Cell:
    """Contractile layer (Table 1). Moduli in kPa, viscosity kPa·s, thickness µm.

    Examples
    --------
    >>> from optocell import Cell
    >>> Cell().tau_c  # η_c / E_c [s]
    10.0
    """

    E_c: float = 10.0  #: Young's modulus of the cell [kPa]
    eta_c: float = 100.0  #: viscosity of the cell [kPa·s]
    nu_c: float = 0.5  #: Poisson ratio of the cell [-]
    h_c: float = 1.0  #: effective thickness of the contractile layer [µm]

    def __post_init__(self):
        object.__setattr__(self, "E_c", require_positive(self.E_c, "E_c", "kPa"))
        object.__setattr__(self, "eta_c", require_positive(self.eta_c, "eta_c", "kPa·s"))
        object.__setattr__(self, "nu_c", _check_poisson(self.nu_c, "nu_c"))
        object.__setattr__(self, "h_c", require_positive(self.h_c, "h_c", "µm"))

    @property
    def lame(self) -> tuple[float, float]:
        """2D plane-stress Lamé coefficients (λ, μ) [nN/µm], Eq. 3."""
        Eh = self.E_c * self.h_c
        nu = self.nu_c
        return Eh * nu / (1.0 - nu**2), Eh / (2.0 * (1.0 + nu))

    @property
    def lame_viscous(self) -> tuple[float, float]:
        """Viscous analogues of Eq. 3 with η_c in place of E_c [nN·s/µm]."""
        lam, mu = self.lame
        return lam * self.tau_c, mu * self.tau_c

    @property
    def tau_c(self) -> float:
        """Viscoelastic relaxation time τ_c = η_c / E_c [s]."""
        return self.eta_c / self.E_c

    @property
    def plane_modulus(self) -> float:
        """λ + 2μ = E_c h_c / (1 - ν_c²) [nN/µm]."""
        lam, mu = self.lame
        return lam + 2.0 * mu


@dataclass(frozen=True)
class Model:
    """Everything the static mechanics needs: cell, substrate, adhesion and the foundation Y.

    The foundation stiffness follows one of two routes (Section 2-3):

    * ``lp`` given (the paper's route; l_p is a fit parameter of the baseline): Y from Eq. 6,
      ``Y = E_c h_c / (l_p² (1 - ν_c²))``;
    * ``lp=None``: Y from substrate and adhesion in series, ``1/Y = 1/Y_s + 1/Y_a``.

    The substrate strain energy (Eq. 9) always uses Y_s of the substrate (Eqs. 7-8).

    Parameters
    ----------
    cell, substrate, adhesion : Cell, Substrate, Adhesion
        Table 1 values by default.
    lp : float or None
        Force penetration length l_p [µm]; ``None``: Y from 1/Y = 1/Y_s + 1/Y_a (Eq. 8).

    Examples
    --------
    >>> from optocell import Model
    >>> Model(lp=3.75).penetration_length
    3.75
    >>> round(Model(lp=None).penetration_length, 2)  # series springs, Section 9
    6.95
    """

    cell: Cell = field(default_factory=Cell)
    substrate: Substrate = field(default_factory=Substrate)
    adhesion: Adhesion = field(default_factory=Adhesion)
    lp: Optional[float] = 4.0  #: force penetration length [µm] (None: Y from Y_s, Y_a)

    def __post_init__(self):
        if self.lp is not None:
            object.__setattr__(self, "lp", require_positive(self.lp, "lp", "µm"))

    @property
    def Y(self) -> float:
        """Foundation spring-constant density Y [nN/µm³] on the adhesive region."""
        if self.lp is not None:
            return self.cell.plane_modulus / self.lp**2
        return 1.0 / (1.0 / self.substrate.Y_s + 1.0 / self.adhesion.Y_a)

    @property
    def penetration_length(self) -> float:
        """l_p [µm], Eq. 6 (the given one, or the one implied by Y_s and Y_a)."""
        return math.sqrt(self.cell.plane_modulus / self.Y)

    @property
    def Y_s(self) -> float:
        return self.substrate.Y_s

    @property
    def energy_density_coefficient(self) -> float:
        """Y²/Y_s [nN/µm⁴]: U_s = ½ ∫ (Y²/Y_s) |u|² dA, Eq. 9."""
        return self.Y**2 / self.Y_s

    def with_lp(self, lp: Optional[float]) -> "Model":
        return replace(self, lp=lp)

    def describe(self) -> dict:
        """All inputs and derived quantities, with units in the keys (for summary files)."""
        lam, mu = self.cell.lame
        return {
            "E_c_kPa": self.cell.E_c,
            "eta_c_kPa_s": self.cell.eta_c,
            "nu_c": self.cell.nu_c,
            "h_c_um": self.cell.h_c,
            "E_s_kPa": self.substrate.E_s,
            "nu_s": self.substrate.nu_s,
            "h_s_um": self.substrate.h_s,
            "L_c_um": self.substrate.L_c,
            "k_a_nN_per_um": self.adhesion.k_a,
            "d_um": self.adhesion.d,
            "lp_um": self.penetration_length,
            "lp_given": self.lp is not None,
            "Y_nN_per_um3": self.Y,
            "Y_s_nN_per_um3": self.Y_s,
            "Y_a_nN_per_um3": self.adhesion.Y_a,
            "h_eff_um": self.substrate.h_eff,
            "lame_lambda_nN_per_um": lam,
            "lame_mu_nN_per_um": mu,
            "tau_c_s": self.cell.tau_c,
        }


def tension(stress_kPa: float, cell: Cell) -> float:
    """2D tension [nN/µm] from a 3D stress [kPa]: σ_2D = σ_3D × h_c."""
    return float(stress_kPa) * cell.h_c
