"""The spec layer: one option table, frozen specs, one resolution, errors naming the field."""

from __future__ import annotations

import pytest

from optocell.cli import main
from optocell.errors import InputError, InputErrors
from optocell.specs import OPTIONS, GeometrySpec, ModelSpec, RunSpec, cli_message, options_for
from optocell.specs import table as T
from optocell.specs.assemble import FitProblem, fit_problem


def fit_options(run):
    return fit_problem(run).options


def test_table_rows_are_consistent():
    names = [o.name for o in OPTIONS]
    assert len(names) == len(set(names))
    assert len({o.flag for o in OPTIONS}) == len(OPTIONS)
    assert len({o.key for o in OPTIONS}) == len(OPTIONS)
    for o in OPTIONS:
        assert o.flag.startswith("--") and o.help
        if o.type in ("float", "int", "lp"):
            lo, hi, _, _ = o.bounds  # every numeric row has a range
            assert lo < hi
        d = o.default
        if d is not None:
            assert o.check(d) == d, o.name  # defaults pass their own row
    # the keys with units are unchanged contracts
    assert T.BY_NAME["sigma_back"].key == "sigma_back_kPa" and T.BY_NAME["bond_spacing"].key == "d_um"
    assert T.BY_NAME["mesh_size"].unit == "µm" and T.BY_NAME["area"].unit == "µm²"


def test_lp_declared_once_and_series_everywhere():
    rows = [o for o in OPTIONS if o.flag == "--lp"]
    assert len(rows) == 1
    for cmd in ("static", "simulate", "fit", "batch", "analytic", "runs", "conditions"):
        assert rows[0] in options_for(cmd)
        assert rows[0].check("series", text=True) == "series"


def test_specs_are_frozen_hashable_and_content_keyed():
    a = RunSpec.from_preset("disc1000", "simulate")
    b = RunSpec.from_preset("disc1000", "simulate")
    assert a == b and hash(a.geometry) == hash(b.geometry) and a.sha256() == b.sha256()
    assert a.geometry.sha256() == GeometrySpec(area=1000.0).sha256()
    c = RunSpec.from_preset("disc1000", "simulate", sigma_back=2.0)
    assert c.sha256() != a.sha256() and c.geometry == a.geometry
    import dataclasses

    with pytest.raises(dataclasses.FrozenInstanceError):
        a.geometry.area = 5  # frozen
    assert a.geometry.area == 1000.0
    assert ModelSpec().replace(lp=3.0).lp == 3.0
    with pytest.raises(InputError, match=r"^lp: must be a finite number > 0 µm"):
        ModelSpec().replace(lp=-1.0)


def test_one_preset_rule():
    # the preset's area and motor belong to its pattern: another pattern drops them
    r = RunSpec.resolve("simulate", {"preset": "disc500", "pattern": "hazard"})
    assert r.geometry.area == 1000.0 and r.model.motor == "default" and r.model.lp == 2.65
    r = RunSpec.resolve("simulate", {"preset": "disc500"})
    assert r.geometry.area == 500.0 and r.model.motor == "y" and r.origin("area") == "preset"
    f = fit_options(RunSpec.resolve("fit", {"preset": "disc500", "pattern": "hazard"}))
    assert (f.pattern, f.area_um2, f.motor, f.lp_um, f.lp_source) == ("hazard", 1000.0, "default", 2.65, "preset disc500")
    f = fit_options(RunSpec.resolve("fit", {"preset": "disc500"}))
    assert f.motor == "y" and dict(f.start)["t_act_s"] == 46.0


def test_aliases_shared_by_every_command():
    for cmd in ("simulate", "fit", "batch", "runs"):
        assert T.BY_NAME["model"].check("solid") == "elastic"
        assert T.BY_NAME["model"].check("elastic-solid") == "elastic"
        assert T.BY_NAME["profile"].check("sigmoid") == "double-sigmoid"
        assert T.BY_NAME["model"] in options_for(cmd)
    f = fit_options(RunSpec.resolve("fit", {"model": "solid", "profile": "sigmoid", "lp": 3.0}))
    assert (f.model, f.profile) == ("elastic", "double-sigmoid")


def test_fit_lp_series_is_the_systems_lp():
    from optocell.params import Model

    f = fit_options(RunSpec.resolve("fit", {"lp": "series"}))
    assert f.lp_um == pytest.approx(Model(lp=None).penetration_length) and f.lp_source.startswith("series")
    # with other substrate parameters the series l_p is that of the fit's own model (4.95 µm at
    # E_s = 10 kPa, not the default model's 6.95 µm), and its system uses exactly that l_p
    from optocell.params import Substrate

    f = fit_options(RunSpec.resolve("fit", {"lp": "series", "E_s": 10.0, "area": 300.0, "mesh_size": 4.0}))
    assert f.lp_um == pytest.approx(Model(substrate=Substrate(E_s=10.0), lp=None).penetration_length)
    assert FitProblem.from_options(f).system().model.penetration_length == pytest.approx(f.lp_um, rel=1e-12)


def test_cli_names_the_flag_library_names_the_field():
    assert cli_message("area: must be > 0", "static") == "--area: must be > 0"
    assert cli_message("nu_c: Poisson ratio must lie in (-1, 0.5]", "static").startswith("--nu-c (nu_c): ")
    assert cli_message("sigma0_kPa: must be ≥ 0", "simulate") == "--sigma0: must be ≥ 0"
    assert cli_message("DATA: file not found", "fit") == "DATA: file not found"
    assert cli_message("runs[0].lp: bad", "sweep") == "runs[0].lp: bad"


def test_validate_config_reports_every_error(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text('[simulate]\nsigma_back_kPa = "high"\nnu_c = 0.9\nfoo = 1\n')
    assert main(["validate-config", str(p)]) == 1
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 3 and "sigma_back_kPa" in err[0] and "nu_c" in err[1] and "unknown key 'foo'" in err[2]
    p.write_text('[sweep]\nmode = "list"\n[[runs]]\nlp = -1\n[[runs]]\nnu_c = 3\n')
    assert main(["validate-config", str(p)]) == 1
    err = capsys.readouterr().err.splitlines()
    assert [e.split(": ")[2] for e in err] == ["runs[0].lp", "runs[1].nu_c"]
    p.write_text('[conditions.a]\nlp = -1\ncolour = 1\n')
    assert main(["validate-config", str(p)]) == 1
    assert len(capsys.readouterr().err.splitlines()) == 2
    p.write_text('[conditions.a]\nlp = 3\npattern = "hazard"\n')
    assert main(["validate-config", str(p)]) == 0
    assert "conditions map (1 conditions)" in capsys.readouterr().out
    p.write_text('[sweep]\nmode = "grid"\n[sweep.parameters]\narea = [500, 1000]\n')
    assert main(["validate-config", str(p)]) == 0
    assert "sweep configuration (2 runs)" in capsys.readouterr().out


def test_input_errors_keep_each_line():
    e = InputErrors([InputError("a: x"), "b: y"])
    assert e.errors == ["a: x", "b: y"] and str(e) == "a: x\nb: y"


def test_one_row_is_one_option_everywhere(tmp_path, capsys):
    """The trial addition of the spec layer: the ``note`` row alone gives a flag, a config key,
    a template line and an input column."""
    import json

    from optocell.specs.config import template

    assert "# note =" in template("simulate") and "# note =" in template("static")
    assert T.BY_NAME["note"] in options_for("runs")
    cfg = tmp_path / "c.toml"
    cfg.write_text('[static]\nnote = "dish 3"\nmesh_size_um = 4\narea_um2 = 300\n')
    assert main(["static", str(cfg), "--json", "--out", str(tmp_path / "st")]) == 0
    st = json.loads(capsys.readouterr().out)
    assert st["inputs"]["note"] == "dish 3" and st["inputs"]["area_um2"] == 300.0  # the config's note, kept
    assert json.loads((tmp_path / "st" / "summary.json").read_text())["inputs"]["note"] == "dish 3"
    assert main(["simulate", "--note", "cell 7", "--mesh-size", "4", "--area", "300", "--t-end", "5", "--json"]) == 0
    out = capsys.readouterr().out
    assert json.loads(out)["inputs"]["note"] == "cell 7"
    r = RunSpec.resolve("simulate", {"note": "cell 7"})
    assert r.inputs()["note"] == "cell 7" and json.dumps(r.inputs())
