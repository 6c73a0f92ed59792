"""Physical parameters: Table 1 defaults, Eqs. 3, 6-8, Section 3/8 numbers, input validation."""

from __future__ import annotations

import math

import pytest

from optocell import InputError
from optocell.params import Adhesion, Cell, Model, Substrate, tension


def test_table1_defaults():
    c, s = Cell(), Substrate()
    assert (c.E_c, c.eta_c, c.nu_c, c.h_c) == (10.0, 100.0, 0.5, 1.0)  # kPa, kPa·s, -, µm
    assert (s.E_s, s.nu_s, s.h_s, s.L_c) == (4.47, 0.5, 50.0, 50.0)  # kPa, -, µm, µm
    a = Adhesion()
    assert (a.k_a, a.d) == (2.5, 1.0)  # nN/µm (= 2.5 pN/nm), µm


def test_substrate_stiffness_eqs_7_8():
    s = Substrate()
    # Eq. 8 by hand: 1/h_eff = 1/(2π·50·1.5) + 1/50
    h_eff = 1.0 / (1.0 / (2.0 * math.pi * 50.0 * 1.5) + 1.0 / 50.0)
    assert s.h_eff == pytest.approx(h_eff, rel=1e-14)
    assert s.h_eff == pytest.approx(45.2037, abs=1e-4)
    # Eq. 7
    assert s.Y_s == pytest.approx(math.pi * 4.47 / h_eff, rel=1e-14)
    assert s.Y_s == pytest.approx(0.31066, abs=1e-5)  # nN/µm³
    # Section 8: "Y_s ≈ 3 × 10^8 N/m³" (1 nN/µm³ = 1e9 N/m³)
    assert s.Y_s * 1e9 == pytest.approx(3e8, rel=0.05)


def test_adhesion_and_series_stiffness():
    a = Adhesion()
    assert a.Y_a == 2.5  # k_a/d² nN/µm³ = 2.5e9 N/m³ (Section 8: "≈ 2 × 10^9")
    assert Adhesion(k_a=5.0, d=2.0).Y_a == pytest.approx(1.25)
    m = Model(lp=None)
    Ys = Substrate().Y_s
    assert m.Y == pytest.approx(1.0 / (1.0 / Ys + 1.0 / 2.5), rel=1e-14)
    assert m.Y == pytest.approx(Ys * 2.5 / (Ys + 2.5), rel=1e-14)
    assert m.Y < Ys < a.Y_a  # series: softer than either; adhesion layer is the stiffer element
    # the substrate dominates: Y within 12 % of Y_s
    assert m.Y / Ys == pytest.approx(0.8895, abs=1e-3)
    # the energy form always uses Y_s (Eq. 9)
    assert m.energy_density_coefficient == pytest.approx(m.Y**2 / Ys, rel=1e-14)


def test_lame_eq3():
    lam, mu = Cell().lame
    # E h = 10 nN/µm, ν = 0.5: λ = 10·0.5/0.75 = 20/3, μ = 10/3
    assert lam == pytest.approx(20.0 / 3.0, rel=1e-14)
    assert mu == pytest.approx(10.0 / 3.0, rel=1e-14)
    assert Cell().plane_modulus == pytest.approx(40.0 / 3.0, rel=1e-14)  # E h/(1-ν²)
    lam2, mu2 = Cell(E_c=7.0, nu_c=0.3, h_c=0.5).lame
    assert lam2 == pytest.approx(3.5 * 0.3 / (1 - 0.09), rel=1e-14)
    assert mu2 == pytest.approx(3.5 / 2.6, rel=1e-14)
    assert lam2 + 2 * mu2 == pytest.approx(3.5 / (1 - 0.09), rel=1e-14)
    # viscous analogues: η_c in place of E_c
    lv, mv = Cell().lame_viscous
    assert (lv, mv) == (pytest.approx(lam * 10.0), pytest.approx(mu * 10.0))


def test_tau_c():
    assert Cell().tau_c == pytest.approx(10.0, rel=1e-15)  # η_c/E_c = 100 kPa·s / 10 kPa
    assert Cell(E_c=20.0, eta_c=50.0).tau_c == pytest.approx(2.5)


@pytest.mark.parametrize("lp", [0.5, 2.97, 4.0, 12.0])
def test_lp_Y_round_trip_eq6(lp):
    m = Model(lp=lp)
    Y = 10.0 * 1.0 / (lp**2 * (1 - 0.25))  # E_c h_c / (l_p² (1-ν²))
    assert m.Y == pytest.approx(Y, rel=1e-14)
    assert m.penetration_length == pytest.approx(lp, rel=1e-14)
    # and back: a Y from substrate + adhesion implies an l_p that reproduces Y
    m2 = Model(lp=None)
    m3 = Model(lp=m2.penetration_length)
    assert m3.Y == pytest.approx(m2.Y, rel=1e-13)


def test_lp_from_substrate_is_micron_scale():
    # Eq. 36: l_p ≈ 1 µm ... here sqrt((40/3)/Y) with Y ≈ 0.276 nN/µm³ -> ≈ 6.9 µm
    lp = Model(lp=None).penetration_length
    Y = 1.0 / (1.0 / Substrate().Y_s + 1.0 / 2.5)
    assert lp == pytest.approx(math.sqrt((40.0 / 3.0) / Y), rel=1e-14)
    assert 1.0 < lp < 10.0


def test_tension():
    assert tension(4.0, Cell()) == 4.0
    assert tension(4.0, Cell(h_c=0.5)) == 2.0


@pytest.mark.parametrize(
    "factory, field",
    [
        (lambda: Cell(E_c=0.0), "E_c"),
        (lambda: Cell(E_c=-3.0), "E_c"),
        (lambda: Cell(nu_c=0.6), "nu_c"),
        (lambda: Cell(nu_c=-1.0), "nu_c"),
        (lambda: Cell(h_c=0.0), "h_c"),
        (lambda: Cell(eta_c=-1.0), "eta_c"),
        (lambda: Cell(E_c="stiff"), "E_c"),
        (lambda: Cell(nu_c="half"), "nu_c"),
        (lambda: Cell(E_c=float("nan")), "E_c"),
        (lambda: Cell(E_c=float("inf")), "E_c"),
        (lambda: Model(lp=-1.0), "lp"),
        (lambda: Model(lp=0.0), "lp"),
        (lambda: Model(lp="long"), "lp"),
        (lambda: Substrate(E_s=0.0), "E_s"),
        (lambda: Substrate(nu_s=0.6), "nu_s"),
        (lambda: Substrate(h_s=-50.0), "h_s"),
        (lambda: Substrate(L_c=0.0), "L_c"),
        (lambda: Adhesion(k_a=0.0), "k_a"),
        (lambda: Adhesion(d=-1.0), "d"),
    ],
)
def test_out_of_range_raises_input_error_naming_field(factory, field):
    with pytest.raises(InputError) as exc:
        factory()
    msg = str(exc.value)
    assert msg.startswith(f"{field}:"), msg
    assert "\n" not in msg


def test_valid_edge_values_accepted():
    assert Cell(nu_c=0.5).nu_c == 0.5  # incompressible limit is allowed
    assert Cell(nu_c=-0.99).nu_c == -0.99
    assert isinstance(InputError("x"), ValueError)
