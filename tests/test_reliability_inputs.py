"""Bad input reported as a crash or accepted as nonsense (issue 14, items 5, 6, 10, 11, 13-16):
each must be one line naming the option or file, exit status 1, nothing written."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

from optocell.cli import main

SIM = ["--mesh-size", "3", "--no-progress", "--json"]
ST = ["--mesh-size", "3", "--json"]


def one_line(capsys, *words):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    for w in words:
        assert w in err[0], err
    assert "Traceback" not in err[0] and "runtime error" not in err[0]
    return err[0]


# ------------------------------------------------------- item 10: input errors, not crashes
@pytest.mark.parametrize("argv, option", [
    (["static", "--motor", "inf", *ST], "--motor"),
    (["static", "--motor", "1e400", *ST], "--motor"),
    (["static", "--motor", "nan", *ST], "--motor"),
    (["simulate", "--pa-region", "disc:0,0,inf", *SIM], "--pa-region"),
    (["simulate", "--pa-region", "disc:nan,0,5", *SIM], "--pa-region"),
    (["static", "--sigma-back", "1e300", *ST], "--sigma-back"),
    (["analytic", "--radius", "1e200", "--json"], "--radius"),
    (["analytic", "--area", "1e308", "--json"], "--area"),
])
def test_extreme_values_are_input_errors(argv, option, capsys):
    assert main(argv) == 1
    one_line(capsys, option)


def test_huge_csv_field_and_special_files(tmp_path, capsys):
    f = tmp_path / "big.csv"
    f.write_text("time_s,strain_energy_pJ\n0," + "1" * 5_000_000 + "\n")
    assert main(["fit", str(f), "--lp", "4", "--json"]) == 1
    one_line(capsys, str(f))
    t0 = time.perf_counter()
    assert main(["fit", "/dev/zero", "--lp", "4", "--json"]) == 1  # used to read forever
    assert time.perf_counter() - t0 < 5
    one_line(capsys, "/dev/zero", "not a regular file")


def test_init_and_validate_config_on_a_folder(tmp_path, capsys):
    assert main(["init", str(tmp_path), "--force"]) == 1
    one_line(capsys, "is a folder")
    assert main(["validate-config", str(tmp_path)]) == 1
    one_line(capsys, "is a folder")  # not "file not found"


def test_unreadable_files(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"\xff\xfe[simulate\x00")
    assert main(["validate-config", str(bad)]) == 1
    one_line(capsys, "bad.toml")
    # a UTF-16 export reads as its UTF-8 twin (the trial said "has 1 fields")
    rows = "cell_id,condition,time_s,strain_energy_pJ\n" + "".join(
        f"{c}{k},{c},{t},{(1 + k) * (0.3 + (0.1 if t >= 0 else 0))}\n" for c in ("a", "b") for k in range(2)
        for t in range(-50, 200, 10))
    res = {}
    for enc in ("utf-8", "utf-16"):
        csv = tmp_path / f"{enc}.csv"
        csv.write_bytes(rows.encode(enc))
        code = main(["analyze", "energy", str(csv), "--pa-time", "0", "--json"])
        out, err = capsys.readouterr()
        assert code == 0 and "has 1 fields" not in err, (enc, err)
        res[enc] = json.loads(out)
    assert res["utf-16"]["cells"] == res["utf-8"]["cells"]
    cells = {c["cell_id"]: c for c in res["utf-16"]["cells"]}
    # baseline 0.3 (1 + k) pJ, increase 0.1 (1 + k) pJ: a relative increase of 1/3 for every cell
    assert cells["b1"]["baseline_pJ"] == pytest.approx(0.6) and cells["b1"]["increase_pJ"] == pytest.approx(0.2)
    assert all(c["relative_increase"] == pytest.approx(1 / 3) for c in cells.values())


# --------------------------------------------------------- item 11: non-finite results
@pytest.mark.parametrize("argv, option", [
    (["static", "--motor", "nan", *ST], "--motor"),
    (["analytic", "--sigma-back", "inf", "--json"], "--sigma-back"),
    (["static", "--sigma-back", "1e308", *ST], "--sigma-back"),
    (["static", "--E-c", "1e-300", *ST], "--E-c"),
    (["simulate", "--pa-region", "half:0,inf", *SIM], "--pa-region"),
])
def test_non_finite_results_never_exit_0(argv, option, capsys, tmp_path):
    out = tmp_path / "o"
    assert main([*argv, "--out", str(out)]) == 1
    line = one_line(capsys, option)
    assert line.startswith(f"optocell {argv[0]}: error: {option}"), line  # refused as input, naming the flag
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_every_json_is_strict(tmp_path, capsys):
    """Results with undefined values (a single cell per condition: no std) stay strict JSON."""
    assert main(["analyze", "samples", "--out", str(tmp_path / "s")]) == 0
    capsys.readouterr()
    assert main(["analyze", "energy", str(tmp_path / "s" / "cells.csv"), "--pa-time", "0", "--json",
                 "--out", str(tmp_path / "e")]) == 0
    out = capsys.readouterr().out

    def refuse(c):
        raise AssertionError(c)

    json.loads(out, parse_constant=refuse)
    for f in (tmp_path / "e").glob("*.json"):
        json.loads(f.read_text(), parse_constant=refuse)


# ------------------------------------------------------------------------ item 13
def test_static_actin_constant_image_refused(tmp_path, capsys):
    from optocell.imagefiles import write_image

    write_image(tmp_path / "flat.tif", np.full((64, 64), 1000, np.uint16))
    assert main(["static", "--actin", str(tmp_path / "flat.tif"), "--pixel-size", "0.5", *ST]) == 1
    one_line(capsys, "--actin", "constant")


def test_inf_in_data_and_duplicate_columns_refused(tmp_path, capsys):
    f = tmp_path / "c.csv"
    f.write_text("time_s,strain_energy_pJ\n-20,0.3\n-10,0.3\n0,inf\n10,0.4\n")
    assert main(["fit", str(f), "--lp", "4", "--json"]) == 1
    line = one_line(capsys, "c.csv")
    assert "NaN" not in line and ("line 4" in line or "row" in line)
    f.write_text("time_s,strain_energy_pJ,strain_energy_pJ\n-10,0.3,0.2\n0,0.3,0.2\n")
    assert main(["fit", str(f), "--lp", "4", "--json"]) == 1
    one_line(capsys, "appears twice")
    cells = tmp_path / "cells.csv"
    cells.write_text("cell_id,time_s,strain_energy_pJ,strain_energy_pJ\nc1,-10,0.3,0.2\n")
    assert main(["batch", str(cells), "--lp", "4", "--out", str(tmp_path / "b"), "--workers", "1"]) == 1
    one_line(capsys, "appears twice")


def test_batch_exit_1_when_every_cell_failed(tmp_path, capsys):
    f = tmp_path / "cells.csv"
    f.write_text("cell_id,time_s,strain_energy_pJ\n" + "".join(f"c{k},{t},-1\n" for k in range(3) for t in (-10, 0, 10)))
    out = tmp_path / "b"
    assert main(["batch", str(f), "--lp", "4", "--area", "500", "--mesh-size", "3", "--out", str(out),
                 "--workers", "1", "--no-progress"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("optocell batch: error: CELLS: all 3 cell(s) failed"), err
    assert (out / "cells.csv").exists()  # the failures are recorded


# ------------------------------------------------------ items 5, 6: batch input handling
def _cell_csv(path, cid="c", n=1):
    rows = "".join(f"{t},{0.3 + (0.1 if t > 0 else 0)}\n" for t in range(-100, 300, 10))
    path.write_text("time_s,strain_energy_pJ\n" + rows)


def test_long_ids_sharing_120_chars_do_not_hang():
    from optocell.batch.celldata import safe_name

    a, b = "x" * 130 + "A", "x" * 130 + "B"
    assert safe_name(a) != safe_name(b) and len(safe_name(a)) <= 120
    assert safe_name("cell1") == "cell1"  # unchanged for ordinary ids (resume keys stay)


def test_read_cells_terminates_for_colliding_ids(tmp_path):
    from optocell.batch.celldata import read_cells

    f = tmp_path / "cells.csv"
    ids = ["x" * 130 + "A", "x" * 130 + "B", "a/b", "a_b", "a?b"]
    f.write_text("cell_id,time_s,strain_energy_pJ\n" + "".join(f"{i},{t},0.3\n" for i in ids for t in (-10, 0, 10)))
    t0 = time.perf_counter()
    cells = read_cells(f)
    assert time.perf_counter() - t0 < 5
    keys = [c.key for c in cells]
    assert len(set(keys)) == len(ids) and all(len(k) <= 120 for k in keys)


def test_resume_does_not_read_its_own_output(tmp_path):
    from optocell.batch.celldata import read_cells
    from optocell.io.atomic import write_text
    from optocell.io.outdir import staged_dir

    data = tmp_path / "data"
    data.mkdir()
    _cell_csv(data / "c1.csv")
    _cell_csv(data / "c2.csv")
    with staged_dir(data / "results", "batch") as tmp:  # a batch output inside the input folder
        write_text(tmp / "cells.csv", "cell_id,time_s,strain_energy_pJ\nbogus,0,1\n")
        write_text(tmp / "conditions.csv", "condition,n\nx,1\n")
    assert sorted(c.cell_id for c in read_cells(data)) == ["c1", "c2"]


def test_out_must_not_be_or_hold_the_input(tmp_path, capsys):
    data = tmp_path / "data"
    data.mkdir()
    _cell_csv(data / "c1.csv")
    for out in (data, tmp_path):
        assert main(["batch", str(data), "--lp", "4", "--out", str(out), "--overwrite", "--workers", "1"]) == 1
        one_line(capsys, "--out", "input")


# ------------------------------------------------------------------- item 15: conflicts
@pytest.mark.parametrize("argv, option", [
    (["analytic", "--area", "500", "--radius", "10", "--json"], "--radius"),
    (["simulate", "--profile", "none", "--sigma0", "5", *SIM], "--sigma0"),
    (["simulate", "--fields-every", "3", *SIM], "--fields-every"),
    (["sweep", "x.toml", "--scheduler", "serial", "--workers", "3", "--out", "sw"], "--workers"),
])
def test_conflicting_or_ignored_options_refused(argv, option, capsys):
    assert main(argv) == 1
    one_line(capsys, option)


# ---------------------------------------------------------------- item 14: validate-config
@pytest.mark.parametrize("body, field", [
    ('motor = "sideways"', "motor"),
    ('pa_region = "foo"', "pa_region"),
    ("mesh_size_um = 0", "mesh_size"),
    ("fields_every = 0", "fields_every"),
    ("fields_every = 2.7", "fields_every"),
    ("area_um2 = 1e-2", "mesh_size"),  # an area that breaks the mesh bound (h ≤ R/2)
    ("sigma_back_kPa = 1e300", "sigma_back"),
])
def test_validate_config_agrees_with_simulate(tmp_path, capsys, body, field):
    f = tmp_path / "c.toml"
    f.write_text(f"[simulate]\n{body}\n")
    assert main(["validate-config", str(f)]) == 1
    err = capsys.readouterr().err
    assert field in err and "Traceback" not in err
    assert main(["simulate", str(f), "--no-progress", "--json"]) == 1
    assert field in capsys.readouterr().err


@pytest.mark.parametrize("argv, option", [
    (["analyze", "decay", "/dev/zero", "--pattern", "disc", "--area", "1000", "--json"], "displacement"),
    (["analyze", "images", "/dev/zero", "--kind", "actin", "--json"], "manifest"),
    (["simulate", "--pa-region", "polygon:/dev/zero", *SIM], "--pa-region"),
    (["batch", "cells.csv", "--lp", "4", "--conditions", "/dev/zero", "--out", "b"], "--conditions"),
])
def test_special_files_named_not_read(argv, option, capsys, tmp_path, monkeypatch):
    """The same class as fit /dev/zero: refused at once, with a message that says what it is."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "cells.csv").write_text("cell_id,time_s,strain_energy_pJ\nc,0,1\n")
    t0 = time.perf_counter()
    assert main(argv) == 1
    assert time.perf_counter() - t0 < 10
    line = one_line(capsys, option)
    assert "does not exist" not in line
