"""Section 8 and Table 1: the fixed parameters, Y_s, Y_a, τ and the l_p of every Table-2 column.

Unit conversion at this edge (recorded in the rows): 1 nN/µm³ = 1e9 N/m³ (optocell's Y is in
nN/µm³, the supplement prints N/m³).
"""

from __future__ import annotations

import math

from .. import presets
from ..params import Model
from .base import SectionResult
from .rows import Expect, judge

__all__ = ["section8", "N_PER_M3"]

#: 1 nN/µm³ in N/m³
N_PER_M3 = 1e9

# Table 1 as printed: (quantity, printed value, attribute path on Model)
_TABLE1 = (
    ("E_s, Young's modulus of the substrate [kPa]", "4.47", ("substrate", "E_s")),
    ("nu_s, Poisson ratio of the substrate", "0.5", ("substrate", "nu_s")),
    ("h_s, substrate thickness [µm]", "50", ("substrate", "h_s")),
    ("L_c, lateral cell size [µm]", "50", ("substrate", "L_c")),
    ("E_c, Young's modulus of the cell [kPa]", "10", ("cell", "E_c")),
    ("eta_c, viscosity of the cell [kPa·s]", "100", ("cell", "eta_c")),
    ("nu_c, Poisson ratio of the cell", "0.5", ("cell", "nu_c")),
    ("h_c, cell layer thickness [µm]", "1", ("cell", "h_c")),
)


def _table1_rows(m: Model) -> list:
    return [judge("8", f"Table 1: {q}", text, getattr(getattr(m, a), b), note="optocell's default (optocell.params)")
            for q, text, (a, b) in _TABLE1]


def _derived_rows(m: Model) -> list:
    Ys, Ya = m.Y_s * N_PER_M3, m.adhesion.Y_a * N_PER_M3
    Yser = 1.0 / (1.0 / m.Y_s + 1.0 / m.adhesion.Y_a)
    return [
        judge("8", "Y_s, substrate spring density, Eqs. 7-8 [N/m³]", "3e8", Ys,
              note=f"π E_s / h_eff with h_eff = {m.substrate.h_eff:.4g} µm; 1 nN/µm³ = 1e9 N/m³"),
        judge("8", "Y_a = k_a/d², adhesion layer [N/m³]", "2e9", Ya,
              note="k_a = 2.5 nN/µm, d = 1 µm give exactly 2.5e9; the printed '≈ 2·10⁹' is the lower rounding"),
        judge("8", "tau = eta_c/E_c, viscoelastic relaxation time [s]", "10", m.cell.tau_c),
        judge("8", "Y_a / Y_s (adhesion layer the stiffer element)", None, Ya / Ys,
              Expect(lower=1.0, bound_name="Section 8: 'the adhesion layer is the stiffer element'")),
        judge("8", "Y from Y_s and Y_a in series [N/m³]", None, Yser * N_PER_M3,
              note="1/Y = 1/Y_s + 1/Y_a (Section 3); its l_p is Section 9's Eq. 36 row"),
    ]


def _lp_rows(m: Model) -> list:
    """l_p of each Table-2 column from the foundation Y optocell builds for it (Eq. 6 both ways)."""
    out = []
    for key in ("disc500", "disc1000", "disc1500", "hazard"):
        p = presets.get(key)
        col = m.with_lp(p["lp_um"])
        Y = col.Y  # Eq. 6: Y = E_c h_c / (l_p² (1 - ν_c²))
        c = col.cell
        lp = math.sqrt(c.E_c * c.h_c / (Y * (1.0 - c.nu_c**2)))  # Eq. 6 inverted, from Table 1
        label = p["source"].split(", ")[-1]
        out.append(judge("8", f"l_p, Table 2 {label} [µm]", f"{p['lp_um']:.2f}", lp,
                         note=f"Eq. 6 round trip through the foundation optocell uses: Y = {Y * N_PER_M3:.4g} N/m³"))
    return out


def section8() -> SectionResult:
    m = Model()
    rows = _table1_rows(m) + _derived_rows(m) + _lp_rows(m)
    return SectionResult("8", "Table 1 and the constants of Section 8", tuple(rows),
                         inputs={"model": m.describe()})
