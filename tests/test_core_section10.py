"""Section 10 (effect of the adhesion geometry on the baseline strain energy) and the hazard
pattern's 3-fold symmetry, with the dummy parameters σ_back = 4 kPa, l_p = 4 µm, area 1000 µm².

The supplement withholds its U_s values; they are printed here (``-s``) and recorded as
junit properties (``record_property``), and the physics is asserted: the hazard/disc energy
ratio is close to the paper's effective-boundary ratio B_hazard/(2π r0) = (3π/2 + 3)/(2π).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from optocell import analytic, patterns
from optocell.params import Model
from optocell.static import solve_static
from optocell.system import build_system

AREA, LP, SIGMA = 1000.0, 4.0, 4.0
MODEL = Model(lp=LP)
B_RATIO = (1.5 * math.pi + 3.0) / (2.0 * math.pi)


@pytest.fixture(scope="module")
def energies():
    hz, dc = patterns.hazard(AREA), patterns.disc(AREA)
    out = {}
    for h in (2.0, None):  # None: the library's default mesh
        out[h] = {
            "hazard": solve_static(build_system(hz, MODEL, "default", h), SIGMA),
            "disc_y": solve_static(build_system(dc, MODEL, "default", h), SIGMA),
            "disc_iso": solve_static(build_system(dc, MODEL, "isotropic", h), SIGMA),
        }
    return out


def test_effective_boundary_ratio_exact():
    # B_hazard = (3π/2 + 3) r0 (three 90° arcs + three arms of length r0), vs 2π r0
    assert B_RATIO == 0.75 + 3.0 / (2.0 * math.pi)
    assert B_RATIO == pytest.approx(1.2274648, abs=1e-7)
    assert round(B_RATIO, 2) == 1.23  # the printed value


def test_section10_energies(energies, record_property):
    e = energies[None]
    Uh, Ud, Ui = (e[k].strain_energy_pJ for k in ("hazard", "disc_y", "disc_iso"))
    ratio = Uh / Ud
    for name, val in (("U_s_hazard_pJ", Uh), ("U_s_disc_y_pJ", Ud), ("U_s_disc_isotropic_pJ", Ui),
                      ("U_hazard_over_U_disc", ratio), ("B_hazard_over_2pi_r0", B_RATIO)):
        record_property(name, val)
    print(f"\nSection 10 (default mesh): U_s hazard = {Uh:.5f} pJ, disc (motor y) = {Ud:.5f} pJ, "
          f"disc (isotropic) = {Ui:.5f} pJ, hazard/disc = {ratio:.4f}, B/(2π r0) = {B_RATIO:.4f}")
    # sub-pJ baselines, the order of Eq. 37
    for U in (Uh, Ud, Ui):
        assert 0.1 < U < 1.0
    # the isotropic disc is the analytic one
    r0 = math.sqrt(AREA / math.pi)
    assert Ui == pytest.approx(analytic.strain_energy_pJ(r0, LP, SIGMA), rel=1e-3)
    # a uniaxial motor stores less than the isotropic one on the same disc
    assert Ud < Ui
    # hazard/disc: more strain energy on the hazard despite 54 % adhesive area, and close to the
    # effective-boundary estimate of Section 10 (measured 1.2498 vs 1.2275; mesh-converged:
    # 1.24984 at h = 0.5 µm)
    assert 1.0 < ratio < 1.6
    assert ratio == pytest.approx(B_RATIO, rel=0.05), (ratio, B_RATIO)
    assert Uh < Ui


def test_section10_mesh_independent(energies):
    r2 = energies[2.0]["hazard"].strain_energy_pJ / energies[2.0]["disc_y"].strain_energy_pJ
    r1 = energies[None]["hazard"].strain_energy_pJ / energies[None]["disc_y"].strain_energy_pJ
    assert r2 == pytest.approx(r1, rel=1e-3)
    for k in ("hazard", "disc_y", "disc_iso"):
        assert energies[2.0][k].strain_energy_pJ == pytest.approx(energies[None][k].strain_energy_pJ, rel=2e-3)


def test_hazard_energy_scales_with_sigma_and_lp():
    hz = patterns.hazard(AREA)
    s = build_system(hz, MODEL, "default", 2.0)
    assert solve_static(s, 2.0).strain_energy_pJ / solve_static(s, 4.0).strain_energy_pJ == pytest.approx(0.25, rel=1e-12)
    # stiffer foundation (smaller l_p) localises the traction: U_s rises (∝ r0/l_p for the disc)
    U3 = solve_static(build_system(hz, Model(lp=3.0), "default", 2.0), 4.0).strain_energy_pJ
    assert U3 > solve_static(s, 4.0).strain_energy_pJ


def test_hazard_three_fold_symmetry(energies):
    res = energies[None]["hazard"]
    U = res.displacement_vertices()
    umax = float(np.max(np.linalg.norm(U, axis=1)))
    assert np.isfinite(res.strain_energy_pJ) and res.strain_energy_pJ > 0
    R = math.sqrt(AREA / math.pi)
    rng = np.random.default_rng(7)
    rr = R * np.sqrt(rng.uniform(0.0, 0.97**2, 25))
    th = rng.uniform(0, 2 * math.pi, 25)
    base = np.stack([rr * np.cos(th), rr * np.sin(th)])
    c, s = math.cos(2 * math.pi / 3), math.sin(2 * math.pi / 3)
    Rm = np.array([[c, -s], [s, c]])
    u0 = res.displacement_at(base)
    u1 = res.displacement_at(Rm @ base)
    u2 = res.displacement_at(Rm @ Rm @ base)
    # |u| (and |T| = Y|u| on the adhesive set) is 3-fold symmetric ...
    n0, n1, n2 = (np.linalg.norm(u, axis=0) for u in (u0, u1, u2))
    assert np.max(np.abs(n1 - n0)) < 1e-3 * umax and np.max(np.abs(n2 - n0)) < 1e-3 * umax
    # ... and the field itself is equivariant: u(R x) = R u(x)
    assert np.max(np.abs(u1 - Rm @ u0)) < 1e-3 * umax
    assert np.max(np.abs(u2 - Rm @ Rm @ u0)) < 1e-3 * umax
    # mirror about the y axis: u_x odd, u_y even
    um = res.displacement_at(base * np.array([[-1.0], [1.0]]))
    assert np.max(np.abs(um[0] + u0[0])) < 1e-3 * umax and np.max(np.abs(um[1] - u0[1])) < 1e-3 * umax
    # traction magnitude at the three arc centres (on the adhesive set)
    tips = np.array([[R * math.cos(math.radians(a)) * 0.93, R * math.sin(math.radians(a)) * 0.93] for a in (90, 210, 330)]).T
    Tm = MODEL.Y * np.linalg.norm(res.displacement_at(tips), axis=0)
    assert np.all(Tm > 0) and np.ptp(Tm) < 1e-3 * Tm.max()
