"""Geometry that used to answer wrong or crash (issue 20 items 6, 13, 17, 19).

Far-off coordinates are moved to the origin (offset recorded), sub-tolerance features are
removed with a note or refused, deep nesting is one line, an exported hazard pattern reads
back without a motor error, and unusable pattern files get precise messages.
"""

from __future__ import annotations

import json
import logging
import os

import pytest

from optocell import InputError
from optocell.cli import main
from optocell.io.geojson import read_pattern_file


def _square(c, h):
    return [[c - h, c - h], [c + h, c - h], [c + h, c + h], [c - h, c + h], [c - h, c - h]]


def _file(path, polys, props=None):
    d = {"type": "FeatureCollection",
         "features": [{"type": "Feature", "properties": {"role": "adhesive"},
                       "geometry": {"type": "Polygon", "coordinates": p}} for p in polys]}
    if props:
        d["properties"] = props
    path.write_text(json.dumps(d))
    return path


def _static_json(capsys, *argv):
    capsys.readouterr()
    assert main(["static", "--mesh-size", "3", "--no-plots", "--json", *argv]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("c", [1e7, 1e9])
def test_far_off_square_gives_the_area_and_energy_of_the_centred_one(tmp_path, capsys, c):
    near = _static_json(capsys, "--pattern-file", str(_file(tmp_path / "a.geojson", [[_square(0.0, 15.0)]])))
    far_file = _file(tmp_path / "b.geojson", [[_square(c, 15.0)]])
    p = read_pattern_file(far_file)
    assert p.cell_area_um2 == pytest.approx(900.0, rel=1e-12)
    assert p.param("offset_x_um") == pytest.approx(c) and p.param("offset_y_um") == pytest.approx(c)
    far = _static_json(capsys, "--pattern-file", str(far_file))
    assert far["strain_energy_pJ"] == pytest.approx(near["strain_energy_pJ"], rel=1e-9)


def test_local_pa_region_moves_with_a_far_off_pattern():
    from optocell.specs.build import build_pa_region
    from optocell.shapes import Circle
    from optocell.geometry import from_geometry
    from shapely.geometry import box

    p = from_geometry(box(1e7 - 15, 1e7 - 15, 1e7 + 15, 1e7 + 15))
    r = build_pa_region({"pa_region": f"disc:{1e7 + 5},{1e7},3"}, p)
    assert isinstance(r, Circle) and (r.cx, r.cy, r.r) == (pytest.approx(5.0), pytest.approx(0.0), 3.0)


@pytest.mark.parametrize("kind", ["hole", "island"])
def test_sub_tolerance_hole_or_island_is_removed_with_a_note(tmp_path, caplog, kind):
    if kind == "hole":
        polys = [[_square(0.0, 15.0), _square(3.0, 1e-7)[::-1]]]
    else:
        polys = [[_square(0.0, 15.0)], [_square(40.0, 1e-7)]]
    with caplog.at_level(logging.WARNING):
        p = read_pattern_file(_file(tmp_path / "t.geojson", polys))
    assert p.param("adhesive_area_um2") == pytest.approx(900.0, rel=1e-9)
    assert "removed 1 feature(s)" in caplog.text


def test_a_pattern_smaller_than_the_tolerance_is_refused_in_one_line(tmp_path, capsys):
    f = _file(tmp_path / "tiny.geojson", [[_square(0.0, 1e-7)]])
    assert main(["static", "--pattern-file", str(f)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "narrower than 1e-06 µm" in err[0] and "GEOS" not in err[0]


def test_deeply_nested_arrays_are_one_line(tmp_path, capsys):
    f = tmp_path / "nest.geojson"
    f.write_text('{"type":"FeatureCollection","features":' + "[" * 100000 + "]" * 100000 + "}")
    assert main(["static", "--pattern-file", str(f)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nested too deeply" in err[0]


def test_exported_hazard_reads_back_without_a_motor_error(tmp_path, capsys):
    f = tmp_path / "h.geojson"
    assert main(["pattern", "export", "hazard", "--out", str(f)]) == 0
    d = _static_json(capsys, "--pattern-file", str(f))
    assert d["strain_energy_pJ"] > 0
    # a file of an earlier version that says default_motor "hazard": read with a note, not refused
    doc = json.loads(f.read_text())
    doc["properties"]["default_motor"] = "hazard"
    f.write_text(json.dumps(doc))
    assert read_pattern_file(f).default_motor == "isotropic"


@pytest.mark.parametrize("what, expected", [("folder", "is a folder, not a pattern file"),
                                            ("fifo", "is a FIFO (named pipe), not a pattern file"),
                                            ("devnull", "is a device, not a pattern file")])
def test_pattern_file_that_is_not_a_file(tmp_path, capsys, what, expected):
    if what == "folder":
        path = tmp_path
    elif what == "fifo":
        path = tmp_path / "pipe.geojson"
        os.mkfifo(path)
    else:
        path = "/dev/null"
    assert main(["static", "--pattern-file", str(path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0] and "not found" not in err[0]


def test_three_d_positions_and_a_bad_default_motor_are_named(tmp_path):
    f = _file(tmp_path / "d3.geojson", [[[[0, 0, 1], [10, 0, 1], [10, 10, 1], [0, 0, 1]]]])
    with pytest.raises(InputError, match=r"positions must be \[x, y\] in µm \(2-D\), got 3 numbers"):
        read_pattern_file(f)
    g = _file(tmp_path / "m.geojson", [[_square(0.0, 15.0)]], {"default_motor": "bogus"})
    with pytest.raises(InputError, match=r"^pattern_file: m.geojson: properties.default_motor: .*'bogus'"):
        read_pattern_file(g)


def test_unreadable_pattern_file_is_an_input_error(tmp_path, monkeypatch):
    from optocell import inputfiles

    f = _file(tmp_path / "a.geojson", [[_square(0.0, 15.0)]])
    monkeypatch.setattr(inputfiles.os, "access", lambda *a, **k: False)  # as chmod 000 for a non-root user
    with pytest.raises(InputError, match=r"cannot read .* \(permission denied\)"):
        read_pattern_file(f)


def test_far_off_field_files_are_in_the_pattern_files_coordinates(tmp_path):
    """fields.xdmf and radial.csv of a pattern meshed at the origin carry its recorded offset back."""
    import csv

    import meshio
    import numpy as np

    c = 1e7
    f = _file(tmp_path / "b.geojson", [[_square(c, 15.0)]])
    out = tmp_path / "far"
    assert main(["static", "--pattern-file", str(f), "--mesh-size", "3", "--no-plots", "--out", str(out)]) == 0
    with meshio.xdmf.TimeSeriesReader(str(out / "fields.xdmf")) as r:
        points, _ = r.read_points_cells()
    lo, hi = points[:, :2].min(axis=0), points[:, :2].max(axis=0)
    np.testing.assert_allclose(lo, [c - 15.0, c - 15.0], rtol=0, atol=1e-6)
    np.testing.assert_allclose(hi, [c + 15.0, c + 15.0], rtol=0, atol=1e-6)
    rows = list(csv.DictReader(open(out / "radial.csv")))
    assert float(rows[0]["x_um"]) == pytest.approx(c, abs=1e-6) and float(rows[0]["y_um"]) == pytest.approx(c, abs=1e-6)
