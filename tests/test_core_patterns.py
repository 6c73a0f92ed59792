"""Micropatterns (Section 6, Eq. 28, Fig. S1c): predicates, meshed areas, motor regions (Eq. 31)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from optocell import InputError, patterns
from optocell.mesh import build_mesh
from optocell.motor import motor_field

AREA = 1000.0
R = math.sqrt(AREA / math.pi)
W = 5.0
R_IN = R - W


def polar(r, deg):
    t = math.radians(deg)
    return np.array([[r * math.cos(t)], [r * math.sin(t)]])


def pts(*rd):
    return np.concatenate([polar(r, d) for r, d in rd], axis=1)


@pytest.fixture(scope="module")
def hz():
    return patterns.hazard(AREA)


@pytest.fixture(scope="module")
def hz_mesh(hz):
    return build_mesh(hz, 1.0)


# --------------------------------------------------------------------------- Eq. 28


def test_hazard_parameters(hz):
    assert hz.param("R_um") == pytest.approx(R, rel=1e-15)
    assert hz.param("arm_width_um") == W
    assert hz.param("alpha_out_rad") == pytest.approx(math.pi / 2)
    assert hz.cell_area_um2 == pytest.approx(AREA, rel=1e-12)
    # Eq. 28: α_overhang = 5π/6 + α_out/2 - π = π/12 > 0
    assert 5 * math.pi / 6 + math.pi / 4 - math.pi == pytest.approx(math.pi / 12)


def test_hazard_arm_centres_adhesive(hz):
    # arm k along 90°, 210° (= -150°), 330° (= -30°), at several radii inside R_in
    for ang in (90.0, 210.0, 330.0):
        p = pts(*[(f * R_IN, ang) for f in (0.05, 0.3, 0.5, 0.8, 0.99)])
        assert np.all(hz.is_adhesive(p)), ang
        # and across the arm width (|x_k| < w/2)
        t = math.radians(ang)
        n = np.array([-math.sin(t), math.cos(t)])
        c = 0.5 * R_IN * np.array([math.cos(t), math.sin(t)])
        side = np.stack([c + 2.4 * n, c - 2.4 * n]).T
        assert np.all(hz.is_adhesive(side))
        out = np.stack([c + 2.6 * n, c - 2.6 * n]).T
        assert not np.any(hz.is_adhesive(out))
    assert hz.is_adhesive(np.zeros((2, 1)))[0]  # the arms meet at the centre


def test_hazard_sector_centres_not_adhesive(hz):
    # between the arms: 30°, 150°, 270°, inside R_in (distance to the arm lines r sin 60° > w/2)
    p = pts(*[(f * R_IN, a) for a in (30.0, 150.0, 270.0) for f in (0.4, 0.6, 0.9)])
    assert not np.any(hz.is_adhesive(p))


def test_hazard_arcs_adhesive(hz):
    # 90°-wide arcs R_in ≤ r ≤ R centred on 90°, -30°, -150°
    rr = (R_IN + 0.01, R - 2.5, R - 0.01)
    for centre in (90.0, -30.0, -150.0):
        for d in (-44.0, -20.0, 0.0, 20.0, 44.0):
            p = pts(*[(r, centre + d) for r in rr])
            assert np.all(hz.is_adhesive(p)), (centre, d)
        # just inside the arc but not on an arm: not adhesive
        assert not hz.is_adhesive(polar(R_IN - 0.3, centre + 30.0))[0]


def test_hazard_rim_gaps_not_adhesive(hz):
    # the three 30° gaps between the arcs are centred at 30°, 150°, 270°
    for centre in (30.0, 150.0, 270.0):
        for d in (-14.0, 0.0, 14.0):
            p = pts((R - 0.5, centre + d), (R - 2.5, centre + d), (R_IN + 0.1, centre + d))
            assert not np.any(hz.is_adhesive(p)), (centre, d)
    # gap edges at 15°/45°, 135°/165°, 255°/285°
    assert hz.is_adhesive(polar(R - 1, 14.5))[0] and not hz.is_adhesive(polar(R - 1, 15.5))[0]
    assert hz.is_adhesive(polar(R - 1, 45.5))[0] and not hz.is_adhesive(polar(R - 1, 44.5))[0]


def test_hazard_overhang_window(hz):
    # Eq. 28's last window [π - π/12, π] (the arc at -5π/6 reaching below -π)
    for deg in (165.5, 170.0, 175.0, 179.9, 180.0):
        assert hz.is_adhesive(polar(R - 1.0, deg))[0], deg
    assert hz.is_adhesive(polar(R - 1.0, -179.9))[0]
    assert not hz.is_adhesive(polar(R - 1.0, 164.0))[0]
    # the predicate is exactly 3-fold symmetric
    rng = np.random.default_rng(0)
    rr = R * np.sqrt(rng.uniform(0, 1, 4000))
    th = rng.uniform(-math.pi, math.pi, 4000)
    p = np.stack([rr * np.cos(th), rr * np.sin(th)])
    c, s = math.cos(2 * math.pi / 3), math.sin(2 * math.pi / 3)
    rot = np.array([[c, -s], [s, c]]) @ p
    a, b = hz.is_adhesive(p), hz.is_adhesive(rot)
    # points within 1e-6 of an interface may round either way
    assert np.mean(a != b) < 1e-3
    # mirror symmetric about the y axis
    assert np.mean(hz.is_adhesive(p) != hz.is_adhesive(p * np.array([[-1.0], [1.0]]))) < 1e-3


def test_hazard_mesh_adhesive_area(hz, hz_mesh, record_property):
    grid400 = hz.adhesive_area_estimate()
    grid1000 = hz.adhesive_area_estimate(1000)
    A = hz_mesh.adhesive_area_um2
    record_property("hazard_adhesive_area_mesh_um2", A)
    assert A == pytest.approx(grid400, rel=0.01)
    assert A == pytest.approx(grid1000, rel=0.003)
    # arcs: 3 quarter rings; arms add ~3 w R_in minus the central overlap
    arcs = 0.75 * math.pi * (R**2 - R_IN**2)
    assert arcs < A < arcs + 3 * W * R_IN
    assert hz_mesh.cell_area_um2 == pytest.approx(AREA, rel=1e-3)
    # the mesh conforms: every triangle is entirely adhesive or not (vertices agree with centroid
    # up to the interface tolerance)
    p = hz_mesh.points[hz_mesh.triangles]  # (M, 3, 2)
    inner = 0.9 * p + 0.1 * p.mean(axis=1, keepdims=True)  # vertices pulled slightly inwards
    flags = np.stack([hz.is_adhesive(inner[:, k].T) for k in range(3)], axis=1)
    assert np.all(flags == hz_mesh.adhesive[:, None])


def test_hazard_motor_regions_eq31(hz, hz_mesh):
    assert hz.motor_regions == ("Omega1", "Omega2", "Omega3")
    probe = pts((5.0, 270.0), (5.0, 150.0), (5.0, 30.0), (10.0, 215.0), (10.0, 325.0), (10.0, 95.0), (10.0, 85.0))
    assert hz.motor_region(probe).tolist() == [0, 1, 2, 0, 0, 1, 2]  # Ω1 bottom, Ω2 upper-left, Ω3 upper-right
    mf = motor_field("default", hz)
    T = np.asarray(mf.region_tensors)
    c, s = math.cos(math.pi / 3), math.sin(math.pi / 3)
    np.testing.assert_allclose(T[0], [[1, 0], [0, 0]], atol=1e-15)
    np.testing.assert_allclose(T[1], [[c**2, 0.5 * math.sin(2 * math.pi / 3)], [0.5 * math.sin(2 * math.pi / 3), s**2]], atol=1e-15)
    np.testing.assert_allclose(T[2], [[c**2, -0.5 * math.sin(2 * math.pi / 3)], [-0.5 * math.sin(2 * math.pi / 3), s**2]], atol=1e-15)
    # every tensor is a unit uniaxial n⊗n (trace 1, det 0)
    assert np.allclose(np.trace(T, axis1=1, axis2=2), 1.0) and np.allclose(np.linalg.det(T), 0.0, atol=1e-15)
    # mesh tags: the three regions have equal area (3-fold symmetry), ≈ 1000/3 each
    areas = [hz_mesh.areas[hz_mesh.motor_region == k].sum() for k in range(3)]
    assert np.allclose(areas, AREA / 3, rtol=3e-3), areas


def test_disc_pattern():
    d = patterns.disc(AREA)
    assert d.param("R_um") == pytest.approx(R)
    assert d.default_motor == "y"
    assert np.all(d.is_adhesive(pts((0.0, 0.0), (R - 1e-3, 10.0), (0.5 * R, 200.0))))
    assert not np.any(d.is_adhesive(pts((R + 0.01, 0.0))))
    m = build_mesh(d, 2.0)
    assert np.all(m.adhesive)
    assert m.cell_area_um2 == pytest.approx(AREA, rel=5e-3)
    assert m.adhesive_area_um2 == m.cell_area_um2


def test_donut_ring_area():
    d = patterns.donut(AREA)
    r_in = d.param("inner_radius_um")
    assert r_in == pytest.approx(R - 5.0)
    m = build_mesh(d, 1.0)
    ring = math.pi * (R**2 - r_in**2)
    assert m.adhesive_area_um2 == pytest.approx(ring, rel=5e-3)
    assert m.cell_area_um2 == pytest.approx(AREA, rel=5e-3)
    assert d.is_adhesive(polar(R - 2.5, 77.0))[0] and not d.is_adhesive(polar(r_in - 0.5, 77.0))[0]
    d2 = patterns.donut(AREA, inner_radius_um=8.0)
    m2 = build_mesh(d2, 2.0)
    assert m2.adhesive_area_um2 == pytest.approx(math.pi * (R**2 - 64.0), rel=5e-3)


def test_from_polygons_convex_hull_outline():
    tri = [(0, 0), (4, 0), (0, 4)]
    sq = [(3, 3), (4, 3), (4, 4), (3, 4)]
    p = patterns.from_polygons([tri, sq])
    # hull of all vertices is the square [0, 4]²
    assert p.cell_area_um2 == pytest.approx(16.0, rel=1e-12)
    assert p.is_adhesive(np.array([[1.0], [1.0]]))[0]
    assert p.is_adhesive(np.array([[3.5], [3.5]]))[0]
    assert not p.is_adhesive(np.array([[3.5], [1.0]]))[0]
    assert p.in_cell(np.array([[3.5], [1.0]]))[0]
    m = build_mesh(p, 0.5)
    assert m.cell_area_um2 == pytest.approx(16.0, rel=1e-12)
    assert m.adhesive_area_um2 == pytest.approx(8.0 + 1.0, rel=1e-12)
    # two separate squares: the hull is the bounding rectangle
    p2 = patterns.from_polygons([[(0, 0), (2, 0), (2, 2), (0, 2)], [(5, 0), (7, 0), (7, 2), (5, 2)]])
    assert p2.cell_area_um2 == pytest.approx(14.0, rel=1e-12)
    # clockwise input is accepted (re-oriented)
    p3 = patterns.from_polygons([[(0, 0), (0, 3), (3, 3), (3, 0)]])
    assert p3.cell_area_um2 == pytest.approx(9.0)


@pytest.mark.parametrize(
    "call, field",
    [
        (lambda: patterns.disc(-5.0), "area"),
        (lambda: patterns.disc(0.0), "area"),
        (lambda: patterns.hazard(-5.0), "area"),
        (lambda: patterns.donut(-5.0), "area"),
        (lambda: patterns.make_pattern("star", 1000.0), "pattern"),
        (lambda: patterns.donut(AREA, inner_radius_um=R), "inner_radius"),
        (lambda: patterns.donut(AREA, inner_radius_um=R + 3.0), "inner_radius"),
        (lambda: patterns.donut(AREA, inner_radius_um=0.0), "inner_radius"),
        (lambda: patterns.hazard(AREA, arm_width_um=R + 1.0), "arm_width"),
        (lambda: patterns.hazard(AREA, arm_width_um=-1.0), "arm_width"),
        (lambda: patterns.from_polygons([]), "adhesive"),
        (lambda: patterns.from_polygons([[(0, 0), (1, 1)]]), "adhesive polygon 0"),
        (lambda: build_mesh(patterns.disc(AREA), 50.0), "mesh_size"),
        (lambda: build_mesh(patterns.disc(AREA), -1.0), "mesh_size"),
    ],
)
def test_bad_pattern_input(call, field):
    with pytest.raises(InputError) as exc:
        call()
    assert str(exc.value).startswith(f"{field}:"), str(exc.value)


def test_empty_adhesive_region_raises():
    # an adhesive square entirely outside the given cell outline: Y = 0 everywhere
    outline = [(0, 0), (10, 0), (10, 10), (0, 10)]
    p = patterns.from_polygons([[(20, 0), (22, 0), (22, 2), (20, 2)]], outline=outline)
    assert not np.any(p.is_adhesive(np.array([[5.0, 21.0], [5.0, 1.0]])))
    with pytest.raises(InputError) as exc:
        build_mesh(p, 2.0)
    msg = str(exc.value)
    assert msg.startswith("pattern:") and "adhesive" in msg, msg


def test_hazard_hull_outline():
    p = patterns.hazard(AREA, outline="hull")
    # the disc minus three 30° circular segments R²/2 (θ - sin θ), θ = π/6 (-1.13 %)
    seg = 0.5 * R**2 * (math.pi / 6 - math.sin(math.pi / 6))
    assert p.cell_area_um2 == pytest.approx(AREA - 3 * seg, rel=1e-3)
    assert p.cell_area_um2 < AREA
    # the adhesive set is unchanged
    q = pts((R - 1.0, 90.0), (R - 1.0, 30.0), (0.5 * R_IN, 210.0))
    assert p.is_adhesive(q).tolist() == patterns.hazard(AREA).is_adhesive(q).tolist() == [True, False, True]
    with pytest.raises(InputError, match=r"^hazard outline:"):
        patterns.hazard(AREA, outline="square")


def test_hazard_mesh_conforms_to_motor_region_cuts(hz, hz_mesh):
    """Triangles never straddle the Ω1/Ω2/Ω3 cut lines (rays at 90°, 210°, 330°)."""
    p = hz_mesh.points[hz_mesh.triangles]
    inner = 0.9 * p + 0.1 * p.mean(axis=1, keepdims=True)
    regs = np.stack([hz.motor_region(inner[:, k].T) for k in range(3)], axis=1)
    assert np.all(regs == hz_mesh.motor_region[:, None])


def test_pa_region_embedded_in_mesh():
    from optocell.mesh import HalfPlane
    from optocell.shapes import Circle

    d = patterns.disc(AREA)
    m = build_mesh(d, 1.0, pa_region=Circle(5.0))
    # inscribed-polygon deficit (2π/N)²/6 with N ≈ 2π·5/h sides: -0.67 % at h = 1
    assert m.areas[m.pa].sum() == pytest.approx(25 * math.pi, rel=1e-2)
    c = m.points[m.triangles].mean(axis=1)
    assert np.all(np.hypot(c[m.pa, 0], c[m.pa, 1]) < 5.0)
    hp = build_mesh(d, 1.0, pa_region=HalfPlane(0.0, 0.0))
    assert hp.areas[hp.pa].sum() == pytest.approx(0.5 * hp.cell_area_um2, rel=2e-3)
    assert np.all(hp.points[hp.triangles][hp.pa][:, :, 0] <= 1e-9)  # conforming along x = 0
    with pytest.raises(InputError, match=r"^pa_region:"):
        build_mesh(d, 1.0, pa_region=Circle(2.0, 100.0, 100.0))
    with pytest.raises(InputError, match=r"^grading:"):
        build_mesh(d, 1.0, grading=0.5)


@pytest.mark.parametrize("spec, angle", [("x", 0.0), ("y", 90.0), (30.0, 30.0), ("120", 120.0), (-60, -60.0)])
def test_motor_specs_eq29(spec, angle):
    mf = motor_field(spec, patterns.disc(AREA))
    T = np.asarray(mf.region_tensors)[0]
    p = math.radians(angle)
    np.testing.assert_allclose(T, [[math.cos(p) ** 2, 0.5 * math.sin(2 * p)], [0.5 * math.sin(2 * p), math.sin(p) ** 2]], atol=1e-15)


def test_motor_spec_errors():
    with pytest.raises(InputError, match=r"^motor:"):
        motor_field("diagonal", patterns.disc(AREA))
    with pytest.raises(InputError, match=r"^motor:"):
        motor_field("hazard", patterns.disc(AREA))
    with pytest.raises(InputError, match=r"^motor:"):
        motor_field("nan", patterns.disc(AREA))
    np.testing.assert_array_equal(np.asarray(motor_field("isotropic", patterns.disc(AREA)).region_tensors)[0], np.eye(2))
    assert motor_field(None, patterns.donut(AREA)).label == "y"  # Eq. 30 default for disc and donut
