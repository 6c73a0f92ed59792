"""Converters and decay analysis against the FE core (skipped when the FE stack is absent)."""

import math

import numpy as np
import pytest

pytest.importorskip("skimage")
pytest.importorskip("gmsh")
pytest.importorskip("skfem")

from optocell import pixelgrid
from optocell import maskgeometry
from optocell import orientation
from optocell.analysis import decay as D
from optocell.analysis.samples import stripes_image

try:
    from optocell import patterns
    from optocell.motor import MotorField
    from optocell.params import Model
    from optocell.static import solve_static
    from optocell.system import build_system
except ImportError as exc:  # pragma: no cover - FE core not in this build
    pytest.skip(f"FE core not available: {exc}", allow_module_level=True)

R = math.sqrt(1000.0 / math.pi)


@pytest.mark.parametrize("lp", [3.0, 6.0])
def test_model_lp_recovered_from_fe_disc(lp):
    """Static isotropic FE disc sampled on a 1 µm grid: the disc-model fit returns its l_p."""
    r = solve_static(build_system(patterns.disc(1000.0), Model(lp=lp), "isotropic"), 1.0)
    xs = np.arange(-24.0, 24.01, 1.0)
    X, Y = np.meshgrid(xs, xs)
    inside = np.hypot(X, Y) < R - 1e-6
    U = np.zeros((2,) + X.shape)
    U[:, inside] = r.displacement_at(np.vstack([X[inside], Y[inside]]))
    res = D.analyze_decay(D.grid_from_points(X, Y, U[0], U[1]), D.disc_outline(1000.0))
    assert res.model_lp_um == pytest.approx(lp, rel=0.02)


def _mask_pattern():
    g = pixelgrid.PixelGrid((161, 161), 0.5)
    X, Y = g.pixel_centres()
    mask = X**2 + Y**2 <= R**2
    polys = maskgeometry.mask_to_polygons(mask, 0.5)
    return mask, patterns.from_polygons(polys, outline=polys[0], name="mask-disc")


def test_mask_pattern_energy_matches_disc():
    _, pat = _mask_pattern()
    m = Model()
    e_disc = solve_static(build_system(patterns.disc(1000.0), m, "y"), 1.0).strain_energy_pJ
    e_mask = solve_static(build_system(pat, m, "y"), 1.0).strain_energy_pJ
    assert e_mask == pytest.approx(e_disc, rel=0.01)


@pytest.mark.parametrize("angle,spec", [(90.0, "y"), (0.0, "x")])
def test_actin_image_motor_equals_uniaxial(angle, spec):
    mask, pat = _mask_pattern()
    f = orientation.orientation_field(stripes_image((161, 161), angle, 12.0), 0.5, mask=mask)
    m = Model()
    e_img = solve_static(build_system(pat, m, MotorField(f"actin {angle}", tensor_func=f)), 1.0).strain_energy_pJ
    e_ref = solve_static(build_system(pat, m, spec), 1.0).strain_energy_pJ
    assert e_img == pytest.approx(e_ref, rel=1e-6)
