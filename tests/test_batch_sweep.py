"""Parameter sweeps (issue 7): config validation, sweep.csv columns, FE vs analytic disc, CLI."""

from __future__ import annotations

import csv
import json

import pytest

from optocell import analytic
from optocell.batch.sweep import SUMMARY_COLUMNS, check_sweep_config, run_sweep
from optocell.cli import main as _main
from optocell.errors import InputError

GRID = """
[sweep]
mode = "grid"
[sweep.parameters]
area = [300, 600]
lp = [2, 4]
[base]
pattern = "disc"
sigma_back = 3.0
motor = "isotropic"
profile = "none"
mesh_size = 1.5
"""

LIST = """
[sweep]
mode = "list"
[base]
preset = "disc500"
mesh_size = 2.0
t_start = -60
t_end = 500
[[runs]]
area = 500
[[runs]]
sigma0_kPa = 2.0
model = "maxwell"
[[runs]]
pattern = "hazard"
area = 700
lp = 2.97
"""


def main(argv) -> int:
    try:
        return _main(argv)
    except SystemExit as exc:
        return int(exc.code)


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_grid_static_sweep_matches_analytic_disc(tmp_path):
    (tmp_path / "grid.toml").write_text(GRID)
    assert main(["sweep", str(tmp_path / "grid.toml"), "--out", str(tmp_path / "out"), "--workers", "1"]) == 0
    rows = _rows(tmp_path / "out" / "sweep.csv")
    assert len(rows) == 4
    cols = rows[0].keys()
    for c in ("run", "status", "reason", "pattern", "area_um2", "lp_um", "sigma_back_kPa", "model", "profile",
              "r0_over_lp", "zeta_fe", "beta_fe", "analytic_baseline_strain_energy_pJ") + SUMMARY_COLUMNS:
        assert c in cols, c
    assert [(float(r["area_um2"]), float(r["lp_um"])) for r in rows] == [(300, 2), (300, 4), (600, 2), (600, 4)]
    for r in rows:
        assert r["status"] == "ok" and r["backend_used"] == "static"
        U, F = float(r["baseline_strain_energy_pJ"]), float(r["baseline_total_force_nN"])
        assert float(r["peak_strain_energy_pJ"]) == U and float(r["relative_increase"]) == 0.0
        R, lp = float(r["radius_um"]), float(r["lp_um"])
        # isotropic disc: the FE baseline is on the closed forms (Eqs. 11-14) within the coarse-mesh error
        assert U == pytest.approx(analytic.strain_energy_pJ(R, lp, 3.0), rel=0.02)
        assert F == pytest.approx(analytic.total_force_nN(R, lp, 3.0), rel=0.02)
        assert float(r["zeta_fe"]) == pytest.approx(float(analytic.zeta(R / lp)), rel=0.02)
    for png in ("sweep.png", "sweep_fig1.png", "sweep_area.png"):
        assert (tmp_path / "out" / png).stat().st_size > 1000
    meta = json.loads((tmp_path / "out" / "sweep.json").read_text())
    assert meta["swept"] == ["area_um2", "lp_um"] and meta["runs_ok"] == 4


def test_list_sweep_time_courses(tmp_path):
    (tmp_path / "list.toml").write_text(LIST)
    res = run_sweep(tmp_path / "list.toml", tmp_path / "out", plot=False)
    r0, r1, r2 = res.rows
    assert all(r["status"] == "ok" for r in res.rows)
    assert r0["inputs"]["sigma0_kPa"] == 1.2 and r1["inputs"]["sigma0_kPa"] == 2.0  # preset, then override
    assert r1["inputs"]["model"] == "maxwell" and r2["inputs"]["motor"] == "default"  # hazard: its own motor
    for r in res.rows:
        assert r["peak_strain_energy_pJ"] > r["baseline_strain_energy_pJ"] > 0
        assert r["relative_increase"] == pytest.approx(r["peak_strain_energy_pJ"] / r["baseline_strain_energy_pJ"] - 1)
        assert 0 < r["peak_time_s"] < 500 and r["peak_total_force_nN"] > r["baseline_total_force_nN"]
    assert r2["inputs"]["pattern"] == "hazard" and r2.get("zeta_fe") is None


BAD = [
    ('[sweep]\nmode = "grid"\n[sweep.parameters]\narea = [500, -1]\n', r"^sweep\.parameters\.area\[1\]: must be a finite number > 0"),
    ('[sweep]\nmode = "grid"\n[sweep.parameters]\ncolour = [1]\n', r"^sweep\.parameters\.colour: unknown option"),
    ('[sweep]\nmode = "grid"\n[sweep.parameters]\narea = []\n', r"^sweep\.parameters\.area: expected a non-empty list"),
    ('[sweep]\nmode = "grid"\n[sweep.parameters]\narea = [500]\n[base]\narea = 600\n', r"^sweep\.parameters\.area: also fixed in \[base\]"),
    ('[sweep]\nmode = "cube"\n', r"^sweep\.mode: "),
    ('[sweep]\nmode = "grid"\nsize = 3\n', r"^sweep\.size: unknown key"),
    ('[sweep]\nmode = "grid"\n', r"^sweep\.parameters: "),
    ('[sweep]\nmode = "list"\n', r"^runs: "),
    ('[sweep]\nmode = "list"\n[[runs]]\nlp = "long"\n', r"^runs\[0\]\.lp: "),
    ('[sweep]\nmode = "list"\n[[runs]]\narea = 500\n[[runs]]\nmodel = "plastic"\n', r"^runs\[1\]\.model: "),
    ('[sweep]\nmode = "list"\n[[runs]]\npa_region = "circle:1"\n', r"^runs\[0\]\.pa_region: expected disc:CX,CY,R"),
    ('[sweep]\nmode = "list"\n[[runs]]\nsigma0_kPa = -1\n', r"^runs\[0\]\.sigma0_kPa: must be a finite number ≥ 0"),
    ('[sweep]\nmode = "list"\n[[runs]]\nfields = true\n', r"^runs\[0\]\.fields: unknown option"),
    ('[sweep]\nmode = "list"\n[base]\nprofile = "double-sigmoid"\nsigma0 = 1\nt_act = 50\ntau_act = 10\n'
     'tau_rel = 20\n[[runs]]\nt_rel = 10\n', r"^runs\[0\]\.t_rel: must be > t_act_s"),
    ('[sweep]\nmode = "list"\n[[runs]]\nmesh_size = 50\n', r"^runs\[0\]\.mesh_size: must lie in"),
    ('[sweep]\nmode = "list"\n[[runs]]\nnu_c = 0.7\n', r"^runs\[0\]\.nu_c: Poisson ratio must lie in"),
    ('[sweep]\nmode = "list"\n[[runs]]\nt_end = -500\n', r"^runs\[0\]\.t_end: must be later"),
    ('[base]\narea = 1\n', r"^sweep: missing \[sweep\]"),
    ('[sweep]\nmode = "list"\n[[runs]]\narea = 500\n[extra]\n', r"^extra: unknown top-level key"),
    ('[sweep\nmode = ', r"^CONFIG: not valid TOML"),
]


@pytest.mark.parametrize("text, pattern", BAD)
def test_config_validation_one_line_exit_1_nothing_written(tmp_path, capsys, text, pattern):
    import re
    import tomllib

    if not pattern.startswith("^CONFIG"):
        with pytest.raises(InputError, match=pattern):
            check_sweep_config(tomllib.loads(text))
    (tmp_path / "c.toml").write_text(text)
    out = tmp_path / "out"
    assert main(["sweep", str(tmp_path / "c.toml"), "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("optocell sweep: error: ")
    assert re.search(pattern, err.removeprefix("optocell sweep: error: "))
    assert not out.exists()


def test_unit_suffixed_keys_and_grid_size():
    runs = check_sweep_config({"sweep": {"mode": "grid", "parameters": {"area_um2": [500, 1000, 1500], "lp_um": [2, 4]}},
                               "base": {"sigma_back_kPa": 2.0}})
    assert len(runs) == 6 and runs[-1]["inputs"]["area_um2"] == 1500 and runs[-1]["inputs"]["sigma_back_kPa"] == 2.0
    assert runs[0]["label"] == "area=500, lp=2"
