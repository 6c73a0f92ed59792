"""One assembly step (issue 21): every command builds its System and fits its curve through
``optocell.specs.assemble``; l_p is resolved in one place, with the table's default."""

from __future__ import annotations

import ast
import contextlib
import io
import json
from pathlib import Path

import numpy as np
import pytest

from optocell.errors import InputError
from optocell.specs import table as T
from optocell.specs.assemble import FitProblem, fit_options_from, fit_problem, solve_static_run
from optocell.specs.fitting import FitOptions
from optocell.specs.spec import RunSpec

SRC = Path(__file__).resolve().parents[1] / "src" / "optocell"
GOLDEN = Path(__file__).parent / "data" / "contracts"
#: calls that build a System or fit a curve: only the assembly module and the fit layer make them
BUILDERS = {"build_system", "System", "build_simulation", "build_trace", "fit_curve", "select_models", "solve_static"}


def _calls(path: Path) -> set:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Call):
            f = node.func
            names.add(f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else "")
    return names


def test_no_cli_module_builds_a_system_or_fits_a_curve():
    bad = {p.name: sorted(_calls(p) & BUILDERS) for p in sorted((SRC / "cli").glob("*.py"))}
    assert not {k: v for k, v in bad.items() if v}, bad


def test_batch_tasks_use_the_assembly_too():
    """A batch cell and a sweep run build their System as fit and simulate do (a sweep's static run
    solves it, and its config check builds the objects without a mesh)."""
    for rel in ("batch/task.py", "batch/sweep.py"):
        assert not _calls(SRC / rel) & (BUILDERS - {"solve_static", "build_simulation"}), rel


def test_one_lp_resolver():
    """One function resolves l_p (specs/lp.py); nothing re-applies it with ``with_lp`` on the fit path."""
    found = []
    for p in SRC.rglob("*.py"):
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef) and ("lp" in node.name.split("_") and
                                                       any(w in node.name for w in ("resolve", "choose"))
                                                       or node.name == "_lp"):
                found.append(f"{p.relative_to(SRC).as_posix()}:{node.name}")
    assert found == ["specs/lp.py:resolve_lp"], found
    for rel in ("specs/fitting.py", "specs/assemble.py", "fit/photoactivation.py", "batch/task.py", "cli/fit.py"):
        assert "with_lp" not in _calls(SRC / rel), rel


def test_static_run_gives_todays_strain_energy():
    """RunSpec → System → U_s: the stored contract value (b4ecc97) and the closed form (Section 4)."""
    want = json.loads((GOLDEN / "static_disc.json").read_text())["json"]
    run = RunSpec.resolve("static", {"pattern": "disc", "area": 1000.0, "lp": 4.0, "sigma_back": 4.0,
                                     "motor": "isotropic", "mesh_size": 3.0})
    res, d = solve_static_run(run.values())
    assert d["strain_energy_pJ"] == pytest.approx(want["strain_energy_pJ"], rel=1e-9)
    assert res.system.model.penetration_length == 4.0
    assert abs(d["relative_error_vs_analytic"]) < 0.02  # the coarse mesh against Eq. 14


def test_fit_problem_lp_sources_and_the_table_default():
    assert T.BY_NAME["lp"].default == 4.0 and T.defaults("fit")["lp"] is None  # a fit needs l_p given
    none = fit_problem(RunSpec.resolve("fit", {}))
    assert none.lp.lp_um is None and none.lp.source == "given"
    with pytest.raises(InputError, match="^lp: required"):
        none.system()
    pre = fit_problem(RunSpec.resolve("fit", {"preset": "disc500"}))
    assert (pre.lp.lp_um, pre.lp.source) == (2.65, "preset disc500") and pre.start is not None
    given = fit_problem(RunSpec.resolve("fit", {"preset": "disc500", "lp": 3.0}))
    assert (given.lp.lp_um, given.lp.source) == (3.0, "given")
    series = fit_problem(RunSpec.resolve("fit", {"lp": "series", "E_s": 10.0, "mesh_size": 4.0, "area": 300.0}))
    assert series.lp.source.startswith("series")
    assert series.system().model.penetration_length == pytest.approx(series.lp.lp_um, rel=1e-12)


def test_fit_options_defaults_are_the_table_rows():
    o = FitOptions()
    assert o.motor == T.BY_NAME["motor"].default == "default"
    assert (o.model, o.profile, o.dt_max_s, o.area_um2) == (T.BY_NAME["model"].default, T.BY_NAME["profile"].default,
                                                            T.BY_NAME["dt"].default, T.BY_NAME["area"].default)


def test_batch_and_fit_give_the_same_fit(tmp_path):
    """The same curve through ``optocell fit`` (a CSV file) and a batch cell task (arrays)."""
    from optocell.batch.task import cell_task
    from optocell.cli import main

    rows = [ln.split(",") for ln in (SRC.parents[1] / "examples/data/cells_long.csv").read_text().splitlines()[1:]]
    t = np.array([float(r[2]) for r in rows if r[0] == "c1"])
    u = np.array([float(r[3]) for r in rows if r[0] == "c1"])
    (tmp_path / "c1.csv").write_text("time_s,strain_energy_pJ\n" + "".join(f"{a!r},{b!r}\n" for a, b in zip(t.tolist(), u.tolist())))
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["fit", str(tmp_path / "c1.csv"), "--lp", "3.75", "--mesh-size", "3", "--dt", "10",
                     "--pa-time", "1200", "--profile", "rectangular", "--json"]) == 0
    cli = json.loads(buf.getvalue())
    opts = fit_options_from({"lp": 3.75, "mesh_size": 3.0, "dt": 10.0, "pa_time": 1200.0, "profile": "rectangular"})
    cell = {"cell_id": "c1", "condition": "control", "time_s": list(t), "strain_energy_pJ": list(u), "pa_time_s": 1200.0}
    res = cell_task({"cell": cell, "options": opts.to_dict()})
    for k in ("sigma_back_kPa", "sigma0_kPa", "t_act_s"):
        assert res[k] == pytest.approx(cli[k], rel=1e-9), k
    assert res["lp_um"] == cli["lp_um"] == 3.75 and res["lp_source"] == cli["lp_source"] == "given"
    assert FitProblem.from_options(opts).lp.lp_um == 3.75
