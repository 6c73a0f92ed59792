"""The option table serves every command: ``analyze``'s options are rows too, and a row a
command reads differently says so in one variant of that row."""

from __future__ import annotations

import argparse

import pytest

from optocell.cli import build_parser, main
from optocell.errors import InputError
from optocell.specs import table as T


def _subparsers(parser):
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices


def _flags(parser) -> set:
    return {s for a in parser._actions for s in a.option_strings if s.startswith("--") and s != "--help"}


def test_analyze_options_come_from_the_table():
    analyze = _subparsers(build_parser())["analyze"]
    subs = _subparsers(analyze)
    assert sorted(subs) == sorted(c.split()[1] for c in T.ANALYZE)
    for name, p in subs.items():
        rows = T.options_for(f"analyze {name}")
        assert _flags(p) == {f for o in rows for f in (o.flag, *o.aliases)}, name
        for o in rows:  # argparse keeps the raw text; the row checks it (no type= of its own)
            action = next(a for a in p._actions if o.flag in a.option_strings)
            assert action.dest == o.name and action.type is None and action.default is None
    # the contracts of the old hand-written parser: names, defaults, required options
    dec = {o.name: o for o in T.options_for(T.DECAY)}
    assert dec["pattern"].choices == ("disc", "square") and dec["pattern"].default == "disc"
    assert dec["model"].choices == ("auto", "disc", "none") and dec["model"].default == "auto"
    assert dec["center"].default == (0.0, 0.0) and dec["origin"].default == "center" and dec["area"].default_for(T.DECAY) is None
    assert T.ENERGY in T.BY_NAME["pa_time"].required and T.IMAGES in T.BY_NAME["kind"].required
    assert T.SAMPLES in T.BY_NAME["out"].required and T.ADHESION in T.BY_NAME["mask"].required
    assert [o.name for o in T.options_for(T.SAMPLES)] == ["out", "overwrite", "json"]


def test_variants_change_one_command_only():
    assert T.BY_NAME["model"].check("solid") == "elastic"  # simulate/fit: a constitutive law
    decay_model = T.lookup("model", T.DECAY)
    assert decay_model.check("disc", text=True) == "disc"
    with pytest.raises(InputError, match=r"^model: must be one of auto, disc, none, got 'kelvin-voigt'"):
        decay_model.check("kelvin-voigt", text=True)
    assert T.lookup("pattern", "static").check("hazard") == "hazard"
    with pytest.raises(InputError, match=r"^pattern: must be one of disc, square"):
        T.lookup("pattern", T.DECAY).check("hazard", text=True)
    for cmd in T.ANALYZE:  # every default a command sees passes its own row
        for o in T.options_for(cmd):
            d = o.default_for(cmd)
            assert d is None or o.check(d) == d, (cmd, o.name)
    with pytest.raises(ValueError):
        T.variant("x", flag="--other")


def test_xy_rows():
    o = T.lookup("center", T.DECAY)
    assert o.check("-3.5,2", text=True) == (-3.5, 2.0) and o.check([1, 2]) == (1.0, 2.0)
    assert T.lookup("origin", T.DECAY).check("lower_left", text=True) == "lower_left"
    with pytest.raises(InputError, match=r"^origin: expects center, lower_left or X,Y in µm"):
        T.lookup("origin", T.DECAY).check("middle", text=True)
    with pytest.raises(InputError, match="must be finite"):
        o.check("1,inf", text=True)


def test_analyze_errors_name_the_flag_all_at_once(tmp_path, capsys):
    assert main(["analyze", "decay", str(tmp_path / "d.csv"), "--area", "-5", "--center", "1;2"]) == 1
    err = capsys.readouterr().err.splitlines()
    assert err == ["optocell analyze: error: --area: must be a finite number > 0 µm², got '-5'",
                   "optocell analyze: error: --center: expects X,Y in µm (e.g. -3.5,2), got '1;2'"]
    assert main(["analyze", "images", str(tmp_path / "m.csv"), "--kind", "foo"]) == 1
    assert capsys.readouterr().err.strip() == "optocell analyze: error: --kind: must be one of actin, adhesion, got 'foo'"
    with pytest.raises(SystemExit) as exc:  # a required row is required by argparse (exit 1, one line)
        main(["analyze", "energy", str(tmp_path / "c.csv")])
    assert exc.value.code == 1 and "--pa-time" in capsys.readouterr().err


def test_every_table_command_declares_exactly_its_rows():
    """Every subcommand (static, simulate, fit, batch, analytic, sweep, demo, the six analyses,
    cache, init, validate-config, pattern show|export): every flag is a row of the table."""
    parser = build_parser()
    seen = set()
    todo = list(_subparsers(parser).values())
    while todo:
        p = todo.pop()
        subs = [a for a in p._actions if isinstance(a, argparse._SubParsersAction)]
        todo += [q for a in subs for q in a.choices.values()]
        cmd = p.get_default("table_command")
        if cmd is None:
            continue
        seen.add(cmd)
        assert _flags(p) == {f for o in T.options_for(cmd) for f in (o.flag, *o.aliases)}, cmd
    assert {"static", "simulate", "fit", "batch", "analytic", "sweep", "demo", "cache", "init", "validate-config",
            "pattern show", "pattern export"} | set(T.ANALYZE) <= seen


def test_utility_commands_check_their_rows(tmp_path, capsys, monkeypatch):
    """cache, init and pattern export: their switches are rows (checked, one line naming the flag)."""
    monkeypatch.setenv("OPTOCELL_CACHE_DIR", str(tmp_path / "cache"))
    assert main(["init", str(tmp_path / "a.toml"), "--for", "bogus"]) == 1
    assert capsys.readouterr().err.strip() == ("optocell init: error: --for (for_command): must be one of simulate, "
                                               "static, got 'bogus'")
    assert not (tmp_path / "a.toml").exists()
    assert main(["init", str(tmp_path / "a.toml"), "--for", "static"]) == 0
    assert "[static]" in (tmp_path / "a.toml").read_text()
    assert main(["validate-config", str(tmp_path / "a.toml"), "--for", "bogus"]) == 1
    assert "--for (for_command): must be one of simulate, static, sweep, conditions" in capsys.readouterr().err
    o = T.lookup("kind", "cache")
    assert o.check(["mesh", "ops,reduced"], text=True) == ("mesh", "ops", "reduced")  # repeated and comma-separated
    assert T.lookup("kind", T.IMAGES).check("actin", text=True) == "actin"  # analyze images keeps its choice
    capsys.readouterr()
    import json

    import numpy as np

    from optocell import cache

    for kind in ("mesh", "ops", "reduced"):  # one entry of each kind in this test's cache
        cache.load_or_build(kind, ["t"], lambda: {"x": np.zeros(3)})
    assert main(["cache", "info", "--kind", "mesh", "--kind", "ops", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)  # the repeated --kind: exactly those kinds
    assert [(k["kind"], k["entries"]) for k in info["kinds"]] == [("mesh", 1), ("ops", 1)]
    assert info["total_entries"] == 2
    assert main(["cache", "info", "--kind", "mesh,reduced", "--json"]) == 0  # comma-separated
    assert [k["kind"] for k in json.loads(capsys.readouterr().out)["kinds"]] == ["mesh", "reduced"]
    # pattern export --out is one file (not an output folder claimed up front)
    out = tmp_path / "h.geojson"
    assert main(["pattern", "export", "h", "--size", "40", "--out", str(out)]) == 0
    assert out.is_file() and not (tmp_path / ".h.geojson.optocell").exists()
