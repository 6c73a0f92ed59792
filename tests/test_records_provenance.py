"""Issue 19 item 1: every result file records exactly what ran. fit.json and the ``--json``
printout of the same run agree on the pattern, its file and sha256, size, arm width, cell and
adhesive areas, motor and PA orientation, l_p with its source, and the command line, for every
way of giving a pattern (named, size options, GeoJSON file, mask image); the batch and sweep
tables give the areas of the fitted/simulated system (2025 µm² for the 45-µm H)."""

from __future__ import annotations

import csv
import hashlib
import json

import numpy as np
import pytest

from optocell.cli import main

T = np.arange(-60.0, 400.0, 10.0)
H_AREA, H_ADH = 45.0 ** 2, 625.0


def _curve(path):
    u = 0.3 + 0.2 * np.exp(-((T - 120) / 90) ** 2) * (T > 0)
    path.write_text("time_s,strain_energy_pJ\n" + "\n".join(f"{t:g},{e:.10g}" for t, e in zip(T, u)))
    return path


def _h_mask(path, px=1.0):
    """The 45-µm H (arm width 5 µm) as a mask of 1-µm pixels, framed by an empty border."""
    import tifffile

    m = np.zeros((55, 55), np.uint8)
    m[5:50, 5:10] = m[5:50, 45:50] = 255  # the bars (rows = y, columns = x)
    m[25:30, 10:45] = 255  # the cross-bar
    tifffile.imwrite(path, m)
    return path


KEYS = ("pattern", "pattern_source", "pattern_file", "pattern_file_sha256", "pattern_image", "pattern_image_sha256",
        "area_um2", "cell_area_um2", "adhesive_area_um2", "size_um", "arm_width_um", "motor", "motor_used",
        "pa_motor", "pa_motor_option", "lp_um", "lp_source", "command_line", "working_directory",
        "sigma_back_kPa", "sigma0_kPa")


def _ways(tmp_path):
    geo = tmp_path / "H45.geojson"
    assert main(["pattern", "export", "h", "--size", "45", "--arm-width", "5", "--out", str(geo)]) == 0
    return {"named": ["--pattern", "h", "--size", "45", "--pa-motor", "isotropic"],
            "size_options": ["--pattern", "H", "--size", "45", "--arm-width", "5"],
            "geojson": ["--pattern-file", str(geo)],
            "mask": ["--pattern-image", str(_h_mask(tmp_path / "h.tif")), "--pixel-size", "1"]}


def test_fit_json_equals_the_json_printout_for_every_way_of_giving_a_pattern(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    data = _curve(tmp_path / "c.csv")
    ways = _ways(tmp_path)
    capsys.readouterr()
    for name, extra in ways.items():
        out = tmp_path / name
        argv = ["fit", str(data), "--lp", "4", "--pa-time", "0", "--mesh-size", "3", "--profile", "rectangular",
                "--no-plots", "--out", str(out), "--json", *extra]
        assert main(argv) == 0, name
        printed = json.loads(capsys.readouterr().out)
        doc = json.loads((out / "fit.json").read_text())
        for k in KEYS:
            assert doc.get(k) == printed.get(k), (name, k, doc.get(k), printed.get(k))
        for k, v in printed.items():  # fit.json holds everything --json prints (its data record in full)
            if k == "data":
                assert all(doc["data"][j] == v[j] for j in v), name
            elif k != "out":
                assert doc[k] == v, (name, k)
        assert doc["command"] == "fit" and doc["command_line"] == ["optocell", *argv]
        assert doc["working_directory"] == str(tmp_path)
        assert doc["pattern"] == "h" and doc["lp_um"] == 4.0 and doc["lp_source"] == "given", name
        assert doc["area_um2"] == pytest.approx(H_AREA, rel=1e-9) and doc["cell_area_um2"] == pytest.approx(H_AREA)
        assert doc["adhesive_area_um2"] == pytest.approx(H_ADH, rel=1e-9), name
        assert doc["pa_motor"] == "isotropic" and doc["motor_used"] == "isotropic"
        if name in ("named", "size_options"):
            assert doc["size_um"] == 45.0 and doc["arm_width_um"] == 5.0 and doc["pattern_source"] == "named"
        if name == "named":
            assert doc["pa_motor_option"] == "isotropic"
        if name == "geojson":
            path = ways[name][1]
            assert doc["pattern_file"] == path and doc["pattern_source"] == "pattern_file"
            assert doc["pattern_file_sha256"] == hashlib.sha256(open(path, "rb").read()).hexdigest()
        if name == "mask":
            assert doc["pattern_image_sha256"] == hashlib.sha256(open(ways[name][1], "rb").read()).hexdigest()


def test_simulate_and_static_summaries_record_the_command_line_and_geometry(tmp_path, capsys):
    for cmd, extra in (("static", []), ("simulate", ["--t-start", "-10", "--t-end", "50", "--dt", "5"])):
        argv = [cmd, "--pattern", "h", "--size", "45", "--mesh-size", "3", "--no-plots", "--out",
                str(tmp_path / cmd), *extra]
        assert main(argv) == 0
        d = json.loads((tmp_path / cmd / "summary.json").read_text())
        assert d["command_line"] == ["optocell", *argv]
        g = d["geometry"]
        assert g["pattern"] == "h" and g["size_um"] == 45.0 and g["arm_width_um"] == 5.0
        assert g["area_um2"] == pytest.approx(H_AREA, rel=1e-9) and g["adhesive_area_um2"] == pytest.approx(H_ADH)


def test_batch_tables_give_the_fitted_systems_areas(tmp_path, capsys):
    u = 0.3 + 0.2 * np.exp(-((T - 120) / 90) ** 2) * (T > 0)
    rows = ["cell_id,condition,time_s,strain_energy_pJ"] + [f"{c},x,{t:g},{e * (1 + 0.01 * i):.10g}"
                                                            for i, c in enumerate(("a", "b")) for t, e in zip(T, u)]
    (tmp_path / "cells.csv").write_text("\n".join(rows))
    argv = ["batch", str(tmp_path / "cells.csv"), "--pattern", "h", "--size", "45", "--lp", "4", "--pa-time", "0",
            "--mesh-size", "3", "--profile", "rectangular", "--workers", "1", "--no-plots", "--no-progress",
            "--out", str(tmp_path / "b")]
    assert main(argv) == 0
    cells = list(csv.DictReader(open(tmp_path / "b" / "cells.csv")))
    assert len(cells) == 2 and all(r["status"] == "ok" for r in cells)
    for r in cells:
        assert r["pattern"] == "h" and float(r["area_um2"]) == pytest.approx(H_AREA)
        assert float(r["adhesive_area_um2"]) == pytest.approx(H_ADH) and float(r["size_um"]) == 45.0
        assert r["pa_motor"] == "isotropic" and r["lp_source"] == "given"
    cond = list(csv.DictReader(open(tmp_path / "b" / "conditions.csv")))
    assert float(cond[0]["area_um2"]) == pytest.approx(H_AREA) and float(cond[0]["adhesive_area_um2"]) == \
        pytest.approx(H_ADH)
    manifest = json.loads((tmp_path / "b" / "batch.json").read_text())
    assert manifest["command_line"] == ["optocell", *argv]


def test_sweep_csv_gives_the_simulated_area(tmp_path, capsys):
    cfg = tmp_path / "s.toml"
    cfg.write_text('[base]\npattern = "h"\nsize_um = 45\nmesh_size_um = 3\nprofile = "none"\n'
                   '[sweep]\nmode = "grid"\n[sweep.parameters]\nlp_um = [3, 4]\n')
    argv = ["sweep", str(cfg), "--workers", "1", "--no-plots", "--no-progress", "--out", str(tmp_path / "s")]
    assert main(argv) == 0
    rows = list(csv.DictReader(open(tmp_path / "s" / "sweep.csv")))
    assert len(rows) == 2
    for r in rows:
        assert float(r["area_um2"]) == pytest.approx(H_AREA) and float(r["cell_area_um2"]) == pytest.approx(H_AREA)
    meta = json.loads((tmp_path / "s" / "sweep.json").read_text())
    assert meta["command_line"] == ["optocell", *argv]
    assert meta["config_sha256"] == hashlib.sha256(cfg.read_bytes()).hexdigest()
