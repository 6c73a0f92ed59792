"""``optocell analyze ...`` end to end: JSON keys, files in --out, one-line errors."""

import json
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("skimage")

from optocell.cli import main


@pytest.fixture(scope="module")
def samples(tmp_path_factory):
    d = tmp_path_factory.mktemp("samples")
    assert main(["analyze", "samples", "--out", str(d)]) == 0
    return d


def _json(capsys, argv):
    capsys.readouterr()
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_samples_written(samples):
    names = {p.name for p in samples.iterdir() if p.name != ".optocell-manifest.json"}
    assert {"displacement.csv", "cells.csv", "actin.tif", "actin_mask.png", "vinculin.tif", "cell_mask.png", "disc_mask.png", "truth.json", "README.txt"} <= names
    assert not [n for n in names if n.startswith(".")]  # no temporary leftovers


def test_decay_cli(samples, capsys, tmp_path):
    truth = json.loads((samples / "truth.json").read_text())["displacement"]
    out = _json(capsys, ["analyze", "decay", str(samples / "displacement.csv"), "--pattern", "disc", "--area", "1000", "--json", "--out", str(tmp_path)])
    assert out["decay_length_um"] == pytest.approx(truth["decay_length_um"], rel=0.02)
    assert out["half_max_um"] == pytest.approx(truth["half_max_um"], rel=0.03)
    assert {p.name for p in tmp_path.iterdir() if p.name != ".optocell-manifest.json"} == {"decay_profile.csv", "decay_measures.csv", "decay.json", "decay.png"}
    assert (tmp_path / "decay_profile.csv").read_text().startswith("distance_um,displacement_um,")
    out2 = _json(capsys, ["analyze", "decay", str(samples / "displacement.csv"), "--mask", str(samples / "disc_mask.png"), "--pixel-size", "0.5", "--json"])
    assert out2["decay_length_um"] == pytest.approx(out["decay_length_um"], rel=0.02)
    out3 = _json(capsys, ["analyze", "decay", str(samples / "displacement.csv"), "--area", "1000", "--center=0.5,-0.5", "--json"])
    assert out3["decay_length_um"] == pytest.approx(truth["decay_length_um"], rel=0.05)


def test_energy_cli(samples, capsys, tmp_path):
    out = _json(capsys, ["analyze", "energy", str(samples / "cells.csv"), "--pa-time", "0", "--json", "--out", str(tmp_path)])
    assert len(out["cells"]) == 24
    assert {"cell_id", "condition", "baseline_pJ", "increase_pJ", "relative_increase"} <= set(out["cells"][0])
    assert set(out["anova"]) >= {"F", "p"}
    assert len(out["tukey"]) == 3
    assert {p.name for p in tmp_path.iterdir() if p.name != ".optocell-manifest.json"} == {"energy_cells.csv", "energy_curves.csv", "energy.json", "energy_increase.png", "energy_curves.png"}


def test_actin_cli(samples, capsys, tmp_path):
    truth = json.loads((samples / "truth.json").read_text())["actin"]
    out = _json(capsys, ["analyze", "actin", str(samples / "actin.tif"), "--mask", str(samples / "actin_mask.png"), "--json", "--out", str(tmp_path)])
    assert 0 <= out["order_parameter"] <= 1
    assert out["order_parameter"] == pytest.approx(truth["nominal_order"], abs=0.08)
    assert abs(out["mean_angle_deg"] - truth["angle_deg"]) < 3.0
    assert {p.name for p in tmp_path.iterdir() if p.name != ".optocell-manifest.json"} == {"actin.json", "actin_overlay.png"}


def test_adhesion_cli(samples, capsys, tmp_path):
    truth = json.loads((samples / "truth.json").read_text())["adhesion"]
    out = _json(capsys, ["analyze", "adhesion", str(samples / "vinculin.tif"), "--mask", str(samples / "cell_mask.png"), "--pixel-size", "0.2", "--json", "--out", str(tmp_path)])
    assert out["area_um2"] == pytest.approx(truth["area_um2"], rel=0.03)
    assert out["integrated_signal"] > 0
    out_li = _json(capsys, ["analyze", "adhesion", str(samples / "vinculin.tif"), "--mask", str(samples / "cell_mask.png"), "--pixel-size", "0.2", "--threshold", "li", "--json"])
    assert out_li["threshold_method"] == "li"
    # documented default pixel size 1 µm
    out1 = _json(capsys, ["analyze", "adhesion", str(samples / "vinculin.tif"), "--mask", str(samples / "cell_mask.png"), "--json"])
    assert out1["pixel_size_um"] == 1.0 and out1["area_um2"] == pytest.approx(out["area_um2"] / 0.04)


def test_subprocess_json(samples):
    code = "import sys; from optocell.cli import main; sys.exit(main(sys.argv[1:]))"
    r = subprocess.run([sys.executable, "-c", code, "analyze", "energy", str(samples / "cells.csv"), "--pa-time", "0", "--json"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) >= {"cells", "anova", "tukey"}
    r = subprocess.run([sys.executable, "-c", code, "analyze", "actin", str(samples / "nope.tif"), "--json"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1
    assert len(r.stderr.strip().splitlines()) == 1 and "nope.tif" in r.stderr


def _bad_inputs(samples, tmp):
    junk = tmp / "junk.tif"
    junk.write_bytes(b"\x00\x01 this is not a tiff")
    from optocell.imagefiles import write_image

    write_image(tmp / "empty.png", np.zeros((200, 200), np.uint8))
    write_image(tmp / "small.png", np.ones((50, 50), np.uint8))
    bad = tmp / "irregular.csv"
    bad.write_text("x_um,y_um,ux_um,uy_um\n0,0,1,1\n1,0,1,1\n0,1,1,1\n3,1,1,1\n")
    cells = tmp / "cells_bad.csv"
    cells.write_text("cell_id,condition,time\n1,a,0\n")
    v, m = str(samples / "vinculin.tif"), str(samples / "cell_mask.png")
    return {
        "unreadable image": ["analyze", "actin", str(junk)],
        "missing image": ["analyze", "actin", str(tmp / "missing.png")],
        "empty mask": ["analyze", "adhesion", v, "--mask", str(tmp / "empty.png")],
        "mismatched sizes": ["analyze", "adhesion", v, "--mask", str(tmp / "small.png")],
        "mismatched actin mask": ["analyze", "actin", str(samples / "actin.tif"), "--mask", m],
        "irregular grid": ["analyze", "decay", str(bad), "--area", "1000"],
        "no area": ["analyze", "decay", str(samples / "displacement.csv")],
        "mask without pixel size": ["analyze", "decay", str(samples / "displacement.csv"), "--mask", str(samples / "disc_mask.png")],
        "bad threshold": ["analyze", "adhesion", v, "--mask", m, "--threshold", "median"],
        "bad center": ["analyze", "decay", str(samples / "displacement.csv"), "--area", "1000", "--center", "1;2"],
        "negative area": ["analyze", "decay", str(samples / "displacement.csv"), "--area", "-5"],
        "bad energy table": ["analyze", "energy", str(cells), "--pa-time", "0"],
        "missing pa time": ["analyze", "energy", str(samples / "cells.csv")],
    }


def test_bad_inputs_exit_1_one_line_no_files(samples, tmp_path, capsys):
    inputs = tmp_path / "in"
    inputs.mkdir()
    for name, argv in _bad_inputs(samples, inputs).items():
        out = tmp_path / ("out_" + name.replace(" ", "_"))
        capsys.readouterr()
        try:
            rc = main(argv + ["--json", "--out", str(out)])
        except SystemExit as exc:  # argparse option errors exit(1) from inside parse_args
            rc = exc.code
        cap = capsys.readouterr()
        lines = cap.err.strip().splitlines()
        assert rc == 1, (name, cap.err)
        assert len(lines) == 1, (name, cap.err)
        assert cap.out == "", name
        assert not out.exists() or not any(out.iterdir()), name
