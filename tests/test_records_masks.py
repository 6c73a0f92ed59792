"""Issue 19 item 6: masks are traced along the pixel edges (docs/patterns.md): N pixels give
N·px² exactly, a rectangle stays a 4-corner rectangle, holes are kept, and U_s of a mask equals
U_s of the same pattern given as GeoJSON (to the mesh tolerance)."""

from __future__ import annotations

import numpy as np
import pytest

from optocell import maskgeometry


def _h(px_per_um=1):
    k = px_per_um
    m = np.zeros((55 * k, 55 * k), bool)
    m[5 * k:50 * k, 5 * k:10 * k] = m[5 * k:50 * k, 45 * k:50 * k] = True
    m[25 * k:30 * k, 10 * k:45 * k] = True
    return m


@pytest.mark.parametrize("px", [1.0, 0.3, 0.65])
def test_mask_area_is_pixel_count_times_pixel_area(px):
    g = maskgeometry.mask_geometry(_h(), px)
    assert g.area == pytest.approx(625 * px * px, rel=1e-12, abs=0)
    ring = np.zeros((60, 70), bool)
    ring[10:50, 12:60] = True
    ring[20:30, 20:40] = False  # a hole of 200 px (kept)
    g2 = maskgeometry.mask_geometry(ring, px)
    assert abs(g2.area - (40 * 48 - 200) * px * px) <= 1e-9 * g2.area and len(g2.interiors) == 1


def test_rectangle_stays_rectangle_and_h_has_its_twelve_corners():
    m = np.zeros((40, 60), bool)
    m[3:20, 5:50] = True
    g = maskgeometry.mask_geometry(m, 0.5)
    xy = np.asarray(g.exterior.coords)[:-1]
    assert len(xy) == 4 and g.area == pytest.approx(17 * 45 * 0.25, rel=1e-12)
    assert sorted(set(np.round(xy[:, 0], 12))) == pytest.approx([(5 - 29.5 - 0.5) * 0.5, (49 - 29.5 + 0.5) * 0.5])
    h = maskgeometry.mask_geometry(_h(), 1.0)
    assert len(h.exterior.coords) - 1 == 12 and h.bounds == pytest.approx((-22.5, -22.5, 22.5, 22.5))


def test_h_mask_energy_equals_the_geojson_h(tmp_path):
    from optocell.io.geojson import read_pattern_file
    from optocell.patterns import h
    from optocell.static import solve_static
    from optocell.system import build_system
    from optocell.io.geojson import write_pattern_file

    write_pattern_file(h(size_um=45.0, arm_width_um=5.0), tmp_path / "h.geojson")
    geo = read_pattern_file(tmp_path / "h.geojson")
    mask = maskgeometry.mask_pattern(_h(), 1.0)
    assert mask.cell_area_um2 == pytest.approx(2025.0, rel=1e-12)
    assert mask.param("adhesive_area_um2") == pytest.approx(625.0, rel=1e-12)
    u = [solve_static(build_system(p, None, "isotropic", 3.0), 4.0).strain_energy_pJ for p in (geo, mask)]
    assert u[1] == pytest.approx(u[0], rel=1e-6), u  # same polygons: the same mesh (measured: equal)
