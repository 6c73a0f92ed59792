"""Batch fits (issue 7): per-cell results, resume, failures, conditions map, CLI end to end.

Synthetic cells: simulated with optocell on a coarse 500 µm² disc (mesh 2 µm), Table 3 Disc
500 µm²-like parameters varied by 10 %, sampled every 10 s with 2 % noise.
"""

from __future__ import annotations

import csv
import json
import math

import pytest

from optocell.batch.celldata import read_cells
from optocell.batch.cells import run_batch
from optocell.batch.synthetic import synthetic_cells, write_synthetic_cells
from optocell.batch.tables import CELL_COLUMNS, read_cells_csv
from optocell.batch.task import PARAMETERS
from optocell.cli import main as _main
from optocell.errors import InputError
from optocell.io.jsoncsv import write_csv

OPTS = dict(pattern="disc", area_um2=500.0, lp_um=2.65, motor="y", mesh_size_um=2.0)
CLI_OPTS = ["--pattern", "disc", "--area", "500", "--lp", "2.65", "--motor", "y", "--model", "kelvin-voigt",
            "--profile", "double-sigmoid", "--pa-time", "0", "--mesh-size", "2"]


def main(argv) -> int:
    """optocell.cli.main, with argparse's exit (status 1 for bad options) as a return code."""
    try:
        return _main(argv)
    except SystemExit as exc:
        return int(exc.code)


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    """Long table: 3 good cells in two conditions + an all-NaN cell + a cell with negative energies."""
    d = tmp_path_factory.mktemp("cells")
    cols = synthetic_cells(n_cells=2, conditions=("ctrl", "drug"), seed=1)
    truth = cols.pop("truth")
    n = cols["time_s"].count(cols["time_s"][0])
    frames = len(cols["time_s"]) // n
    # cell003 becomes the negative-energy cell; add an all-NaN cell
    for i, (c, e) in enumerate(zip(cols["cell_id"], cols["strain_energy_pJ"])):
        if c == "cell003" and i % 7 == 3:
            cols["strain_energy_pJ"][i] = -abs(e)
    ts = cols["time_s"][:frames]
    cols["cell_id"] += ["allnan"] * frames
    cols["condition"] += ["drug"] * frames
    cols["time_s"] += ts
    cols["strain_energy_pJ"] += [float("nan")] * frames
    path = d / "cells.csv"
    write_csv(path, cols)
    return path, truth


def test_batch_results_failures_and_tables(data, tmp_path):
    path, truth = data
    res = run_batch(path, tmp_path, OPTS)
    assert (res.cells_ok, res.cells_failed) == (3, 2)
    rows = {r["cell_id"]: r for r in read_cells_csv(tmp_path / "cells.csv")}
    with open(tmp_path / "cells.csv", newline="") as f:
        header = next(csv.reader(f))
    assert tuple(header[:len(CELL_COLUMNS)]) == CELL_COLUMNS
    assert rows["allnan"]["status"] == "failed" and "no valid data rows" in rows["allnan"]["reason"]
    assert rows["cell003"]["status"] == "failed" and "≥ 0" in rows["cell003"]["reason"]
    assert math.isnan(rows["allnan"]["sigma0_kPa"])
    for cid in ("cell000", "cell001", "cell002"):
        r = rows[cid]
        assert r["status"] == "ok" and r["reason"] == ""
        t = truth[cid]
        for k in ("sigma_back_kPa", "sigma_max_kPa", "t_act_s", "t_rel_s"):
            assert abs(r[k] - t[k]) <= 5 * r[f"{k}_stderr"] + 0.02 * abs(t[k]), (cid, k, r[k], t[k])
        assert r["rss"] > 0 and r["reduced_chi2"] > 0 and math.isfinite(r["aic"]) and math.isfinite(r["bic"])
    cond = {r["condition"]: r for r in csv.DictReader(open(tmp_path / "conditions.csv"))}
    assert cond["ctrl"]["n_ok"] == "2" and cond["drug"]["n_ok"] == "1" and cond["drug"]["n_failed"] == "2"
    m = (rows["cell000"]["sigma0_kPa"] + rows["cell001"]["sigma0_kPa"]) / 2
    assert float(cond["ctrl"]["sigma0_kPa_mean"]) == pytest.approx(m, rel=1e-12)
    assert float(cond["drug"]["sigma0_kPa_mean"]) == pytest.approx(rows["cell002"]["sigma0_kPa"], rel=1e-12)
    assert math.isnan(float(cond["drug"]["sigma0_kPa_std"]))  # one ok cell: no std
    assert (tmp_path / "parameters.png").stat().st_size > 1000
    js = json.loads((tmp_path / "cells" / "cell000.json").read_text())
    assert js["n_fits"] == 1 and js["status"] == "ok" and len(js["options_sha256"]) == 64
    # same names as `optocell fit --json`
    assert all(k in js and f"{k}_stderr" in js for k in PARAMETERS)


def test_resume_fits_nothing_new_and_options_change_refits(data, tmp_path):
    path, _ = data
    run_batch(path, tmp_path, OPTS, plot=False)
    files = sorted((tmp_path / "cells").glob("*.json"))
    assert len(files) == 5
    mtimes = {f.name: f.stat().st_mtime_ns for f in files}
    again = run_batch(path, tmp_path, OPTS, plot=False)
    assert (again.cells_fitted, again.cells_reused) == (0, 5)
    assert {f.name: f.stat().st_mtime_ns for f in files} == mtimes
    assert all(json.loads(f.read_text())["n_fits"] == 1 for f in files)
    # an unreadable per-cell file (e.g. written by something else than the atomic writer) is refitted, alone
    (tmp_path / "cells" / "cell001.json").write_text('{"cell_id": "cell0')
    again = run_batch(path, tmp_path, OPTS, plot=False)
    assert (again.cells_fitted, again.cells_reused) == (1, 4)
    assert json.loads((tmp_path / "cells" / "cell001.json").read_text())["status"] == "ok"
    mtimes = {f.name: f.stat().st_mtime_ns for f in files}
    # a torn/partial cells.csv is rebuilt from the JSON files
    (tmp_path / "cells.csv").write_text("cell_id,cond")
    run_batch(path, tmp_path, OPTS, plot=False)
    assert len(read_cells_csv(tmp_path / "cells.csv")) == 5
    # changed options: never silently reused
    changed = run_batch(path, tmp_path, {**OPTS, "lp_um": 2.8}, plot=False)
    assert changed.cells_fitted == 5 and changed.cells_reused == 0
    assert all(json.loads(f.read_text())["n_fits"] == 2 for f in files)
    # failed cells are kept unless retried
    retry = run_batch(path, tmp_path, {**OPTS, "lp_um": 2.8}, plot=False, retry_failed=True)
    assert (retry.cells_fitted, retry.cells_reused) == (2, 3)


def test_conditions_map_and_folder_input(tmp_path):
    folder = tmp_path / "data"
    for cond in ("discA", "discB"):
        cols = synthetic_cells(n_cells=1, conditions=(cond,), seed=3 if cond == "discA" else 4)
        cols.pop("truth")
        (folder / cond).mkdir(parents=True)
        write_csv(folder / cond / f"{cond}_1.csv", {"time_s": cols["time_s"], "strain_energy_pJ": cols["strain_energy_pJ"]})
    cmap = {"discB": {"lp": 2.5, "area": 500}}
    cells = read_cells(folder)
    assert sorted((c.condition, c.cell_id) for c in cells) == [("discA", "discA_1"), ("discB", "discB_1")]
    res = run_batch(folder, tmp_path / "out", OPTS, conditions_map=cmap, plot=False)
    rows = {r["condition"]: r for r in res.rows}
    assert rows["discA"]["lp_um"] == 2.65 and rows["discB"]["lp_um"] == 2.5
    assert res.cells_ok == 2
    with pytest.raises(InputError, match=r"^conditions\.discB\.lp: "):
        run_batch(folder, tmp_path / "bad", OPTS, conditions_map={"discB": {"lp": -1}})
    with pytest.raises(InputError, match=r"^conditions\.discB\.colour: unknown key"):
        run_batch(folder, tmp_path / "bad", OPTS, conditions_map={"discB": {"colour": "red"}})
    assert not (tmp_path / "bad").exists()


def test_cli_end_to_end(data, tmp_path, capsys):
    path, _ = data
    out = tmp_path / "out"
    (tmp_path / "map.toml").write_text('[conditions.drug]\npattern = "disc"\narea = 500\nlp = 2.65\n')
    argv = ["batch", str(path), *CLI_OPTS, "--out", str(out), "--conditions", str(tmp_path / "map.toml"),
            "--workers", "1", "--json"]
    assert main(argv) == 0
    js = json.loads(capsys.readouterr().out)
    assert js["cells_ok"] == 3 and js["cells_failed"] == 2 and js["out"] == str(out)
    assert {"cells.csv", "conditions.csv", "parameters.png", "batch.json", "cells"} <= {p.name for p in out.iterdir()}
    assert main(argv) == 0
    js = json.loads(capsys.readouterr().out)
    assert js["cells_fitted"] == 0 and js["cells_reused"] == 5


@pytest.mark.parametrize("extra, message", [
    (["--area", "-3"], "--area"),
    (["--model", "viscous"], "--model: viscous cannot be fitted"),
    (["--scheduler", "nowhere"], "--scheduler:"),
    (["--workers", "0"], "--workers"),
])
def test_cli_bad_options_exit_1_nothing_written(data, tmp_path, capsys, extra, message):
    path, _ = data
    out = tmp_path / "out"
    argv = ["batch", str(path), "--lp", "2.65", "--mesh-size", "2", "--out", str(out), *extra]
    assert main(argv) == 1
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_cli_missing_lp_and_bad_files(data, tmp_path, capsys):
    path, _ = data
    assert main(["batch", str(path), "--out", str(tmp_path / "o")]) == 1
    assert "--lp: required" in capsys.readouterr().err
    assert main(["batch", str(tmp_path / "missing.csv"), "--lp", "3", "--out", str(tmp_path / "o")]) == 1
    assert "CELLS: file or folder not found" in capsys.readouterr().err
    (tmp_path / "nocell.csv").write_text("time_s,strain_energy_pJ\n0,1\n")
    assert main(["batch", str(tmp_path / "nocell.csv"), "--lp", "3", "--out", str(tmp_path / "o")]) == 1
    assert "cell_id: required column missing" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_non_numeric_value_fails_only_that_cell(tmp_path):
    truth = write_synthetic_cells(tmp_path / "c.csv", n_cells=2, seed=5)
    lines = (tmp_path / "c.csv").read_text().splitlines()
    parts = lines[5].split(",")
    parts[3] = "oops"
    lines[5] = ",".join(parts)
    (tmp_path / "c.csv").write_text("\n".join(lines) + "\n")
    res = run_batch(tmp_path / "c.csv", tmp_path / "out", OPTS, plot=False)
    rows = {r["cell_id"]: r for r in res.rows}
    assert rows["cell000"]["status"] == "failed" and "'oops'" in rows["cell000"]["reason"]
    assert rows["cell001"]["status"] == "ok"
    assert set(truth) == {"cell000", "cell001"}
