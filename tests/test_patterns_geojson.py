"""GeoJSON pattern files (issue 11): H equivalence, holes, merged overlaps, round trips, errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

import optocell as oc
from optocell import InputError, patterns
from optocell.io.geojson import read_pattern_file, write_pattern_file
from optocell.static import solve_static

H_RING = [[-22.5, -22.5], [-17.5, -22.5], [-17.5, -2.5], [17.5, -2.5], [17.5, -22.5], [22.5, -22.5],
          [22.5, 22.5], [17.5, 22.5], [17.5, 2.5], [-17.5, 2.5], [-17.5, 22.5], [-22.5, 22.5], [-22.5, -22.5]]
MODEL = oc.Model(oc.Cell(), oc.Substrate(E_s=20.0, h_s=1e9, L_c=50.0), lp=3.2574)


def feature(role, gtype, coords, where="properties"):
    f = {"type": "Feature", "geometry": {"type": gtype, "coordinates": coords}}
    if where == "properties":
        f["properties"] = {"role": role}
    else:
        f["role"], f["properties"] = role, {}
    return f


def box(x0, y0, x1, y1):
    return [[[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]]


def write(tmp_path, features, name="p.geojson", **extra):
    path = tmp_path / name
    path.write_text(json.dumps({"type": "FeatureCollection", "features": features, **extra}))
    return path


def test_h_from_file_equals_named_h(tmp_path):
    one = write(tmp_path, [feature("adhesive", "Polygon", [H_RING])], "h1.geojson", units="um")
    # the same H as three overlapping bars (merged) with the outline given explicitly
    three = write(tmp_path, [feature("adhesive", "Polygon", box(-22.5, -22.5, -17.5, 22.5)),
                             feature("adhesive", "Polygon", box(17.5, -22.5, 22.5, 22.5), where="feature"),
                             feature("adhesive", "Polygon", box(-20.0, -2.5, 20.0, 2.5)),
                             feature("outline", "Polygon", box(-22.5, -22.5, 22.5, 22.5))], "h3.geojson")
    named = patterns.h(size_um=45.0, arm_width_um=5.0)
    out = []
    for p in (named, read_pattern_file(one), read_pattern_file(three)):
        s = oc.build_system(p, MODEL, "aic:0.4", 1.2)
        out.append((s.mesh.cell_area_um2, s.mesh.adhesive_area_um2, solve_static(s, 6.5).strain_energy_pJ, s.n_dofs))
    for o in out[1:]:
        assert o[3] == out[0][3]
        np.testing.assert_allclose(o[:3], out[0][:3], rtol=1e-9, atol=0)
    assert out[0][1] == pytest.approx(625.0, abs=1e-9)


@pytest.mark.parametrize("name", ["h", "crossbow", "y", "l", "triangle", "disc", "donut", "hazard"])
def test_export_round_trip(tmp_path, name):
    p = patterns.make_pattern(name)
    f = write_pattern_file(p, tmp_path / f"{name}.geojson")
    data = json.loads(f.read_text())
    assert data["type"] == "FeatureCollection" and data["units"] == "um"
    assert [ft["properties"]["role"] for ft in data["features"]] == ["adhesive", "outline"]
    q = read_pattern_file(f)
    # the hazard motor (Eq. 31, per-arm angles) needs the named pattern: a file carries isotropic
    assert q.default_motor == ("isotropic" if name == "hazard" else p.default_motor)
    if p.kind == "polygons":  # polygon patterns round-trip exactly
        assert q.adhesive_shapes == p.adhesive_shapes and q.outline == p.outline
    else:  # arcs are written with a vertex every 1°: areas agree to the chord error
        assert q.cell_area_um2 == pytest.approx(p.cell_area_um2, rel=1e-4)
        assert q.param("adhesive_area_um2") == pytest.approx(p.adhesive_area_estimate(600), rel=1e-2)


def test_holes_are_kept(tmp_path):
    ring = box(-20, -20, 20, 20)[0]
    hole = box(-10, -10, 10, 10)[0][::-1]
    p = read_pattern_file(write(tmp_path, [feature("adhesive", "Polygon", [ring, hole])]))
    assert p.param("adhesive_area_um2") == pytest.approx(1600.0 - 400.0)
    assert p.cell_area_um2 == pytest.approx(1600.0)  # convex hull covers the hole
    m = oc.build_mesh(p, 1.5)
    assert m.adhesive_area_um2 == pytest.approx(1200.0, rel=1e-12)
    assert not p.is_adhesive(np.array([[0.0], [0.0]]))[0] and p.in_cell(np.array([[0.0], [0.0]]))[0]


def test_multipolygon_and_overlaps(tmp_path):
    mp = [box(-20, -5, 0, 5), box(-2, -5, 20, 5)]  # overlapping by 2 x 10 µm²
    p = read_pattern_file(write(tmp_path, [feature("adhesive", "MultiPolygon", mp)]))
    assert p.param("adhesive_area_um2") == pytest.approx(400.0)
    assert len(p.adhesive_shapes) == 1


@pytest.mark.parametrize("features, extra, word", [
    ([feature("adhesive", "Polygon", [[[0, 0], [10, 10], [10, 0], [0, 10], [0, 0]]])], {}, "invalid"),  # bow-tie
    ([feature("adhesive", "Polygon", [])], {}, "empty"),
    ([], {}, "no features"),
    ([feature("outline", "Polygon", box(0, 0, 10, 10))], {}, "adhesive"),
    ([feature("adhesive", "Polygon", box(0, 0, 30, 10)), feature("outline", "Polygon", box(0, 0, 20, 20))], {}, "outside the outline"),
    ([feature("adhesive", "Polygon", box(0, 0, 5, 5)), feature("outline", "Polygon", box(0, 0, 20, 20)),
      feature("outline", "Polygon", box(0, 0, 20, 20))], {}, "at most one"),
    ([feature("fibronectin", "Polygon", box(0, 0, 5, 5))], {}, "role"),
    ([feature("adhesive", "LineString", [[0, 0], [1, 1]])], {}, "Polygon or MultiPolygon"),
    ([feature("adhesive", "Polygon", [[[0, 0], [1, 0], [0, 1], [0, 0]]])], {"units": "mm"}, "µm"),
    ([feature("adhesive", "Polygon", [[[0, 0], [1, 0], [0, "a"], [0, 0]]])], {}, "malformed"),
])
def test_bad_files_are_one_input_error(tmp_path, features, extra, word):
    with pytest.raises(InputError) as e:
        read_pattern_file(write(tmp_path, features, **extra))
    msg = str(e.value)
    assert msg.startswith("pattern_file: p.geojson: ") and word in msg and "\n" not in msg


def test_not_json_and_missing(tmp_path):
    bad = tmp_path / "x.geojson"
    bad.write_text("{nope")
    with pytest.raises(InputError, match="not valid JSON"):
        read_pattern_file(bad)
    with pytest.raises(InputError, match="not found"):
        read_pattern_file(tmp_path / "missing.geojson")
    bad.write_text(json.dumps({"type": "Feature"}))
    with pytest.raises(InputError, match="FeatureCollection"):
        read_pattern_file(bad)
