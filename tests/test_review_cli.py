"""Review of the command-line contracts (rev-a): the options of optocell 0.1 (git 314b6c4) are
all still accepted, and bad values of the rows added since give one line naming the option,
exit 1, and write nothing."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import pytest

from optocell.cli import build_parser, main
from optocell.specs import table as T

#: every option string of every (sub)command of 314b6c4's parser (walked with build_parser)
OLD_FLAGS = {
    'demo': '--help --json --mesh-size --out --seed -h',
    'analytic': '--E-c --E-s --area --h-c --help --json --lp --nu-c --out --radius --sigma-back -h',
    'static': '--E-c --E-s --L-c --actin --area --arm-width --bond-spacing --eta-c --h-c --h-s --hazard-outline --help --inner-radius --json --k-a --lp --mesh-grading --mesh-size --motor --nu-c --nu-s --out --outline-image --pattern --pattern-image --pixel-size --sigma-back -h',
    'simulate': '--E-c --E-s --L-c --actin --area --arm-width --backend --bond-spacing --dt --eta-c --fields --fields-every --h-c --h-s --hazard-outline --help --inner-radius --json --k-a --lp --mesh-grading --mesh-size --model --motor --no-progress --nu-c --nu-s --out --outline-image --pa-region --pattern --pattern-image --pixel-size --preset --profile --pulse-onsets --run-in --sigma-back --sigma0 --t-act --t-end --t-rel --t-start --t0 --tau-act --tau-rel -h',
    'init': '--for --force --help -h',
    'validate-config': '--for --help -h',
    'fit': '--absolute-sigma --area --condition --decay --dt --free-background --help --json --lp --mesh-size --model --motor --no-plot --out --pa-time --pattern --preset --profile --select -h',
    'analyze decay': '--area --bin --center --help --json --mask --max-distance --model --origin --out --pattern --pixel-size --polygon -h',
    'analyze energy': '--help --json --metric --out --pa-time -h',
    'analyze actin': '--help --json --mask --out --sigma --weighting -h',
    'analyze adhesion': '--background --help --json --mask --out --pixel-size --threshold -h',
    'analyze images': '--background --help --json --kind --metric --out --pixel-size --sigma --threshold --weighting -h',
    'analyze samples': '--help --json --out -h',
    'analyze': '--help -h',
    'batch': '--absolute-sigma --area --condition --conditions --decay --dt --free-background --help --json --lp --mesh-size --model --motor --no-plot --no-progress --out --pa-time --pattern --preset --profile --retry-failed --scheduler --workers -h',
    'sweep': '--help --json --no-plot --no-progress --out --scheduler --workers -h',
    'cache': '--help --json --kind --verify -h',
    '<top>': '--help --verbose --version -h -v',}

#: the argparse choices of 314b6c4 (now checked by the option table instead of argparse)
OLD_CHOICES = [
    ('static', '--hazard-outline', 'disc hull'),
    ('static', '--pattern', 'disc donut hazard'),
    ('simulate', '--backend', 'auto full reduced'),
    ('simulate', '--hazard-outline', 'disc hull'),
    ('simulate', '--model', 'elastic kelvin-voigt maxwell viscous'),
    ('simulate', '--pattern', 'disc donut hazard'),
    ('simulate', '--profile', 'double-sigmoid exponential none rectangular'),
    ('init', '--for', 'simulate static'),
    ('validate-config', '--for', 'simulate static'),
    ('fit', '--pattern', 'disc donut hazard'),
    ('analyze decay', '--model', 'auto disc none'),
    ('analyze decay', '--pattern', 'disc square'),
    ('analyze energy', '--metric', 'baseline_pJ increase_pJ peak_pJ relative_increase'),
    ('analyze actin', '--weighting', 'coherence none'),
    ('analyze images', '--kind', 'actin adhesion'),
    ('analyze images', '--weighting', 'coherence none'),
    ('batch', '--pattern', 'disc donut hazard'),]


def _walk(parser, prefix=""):
    out = {}
    opts = set()
    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction):
            for name, sp in a.choices.items():
                out.update(_walk(sp, f"{prefix} {name}".strip()))
        else:
            opts.update(a.option_strings)
    out[prefix or "<top>"] = opts
    return out


def test_every_old_flag_is_still_accepted():
    new = _walk(build_parser())
    missing = {cmd: sorted(set(flags.split()) - new.get(cmd, set())) for cmd, flags in OLD_FLAGS.items()}
    assert {c: m for c, m in missing.items() if m} == {}
    assert sum(len(f.split()) for f in OLD_FLAGS.values()) == 214  # option strings of 18 (sub)commands


@pytest.mark.parametrize("command, flag, values", OLD_CHOICES)
def test_every_old_choice_is_still_accepted(command, flag, values):
    row = next(o for o in T.options_for(command) if flag in (o.flag, *o.aliases))
    for v in values.split():
        assert row.check(v, text=True) is not None


def test_cache_kinds_cover_every_kind_the_library_stores():
    src = Path(__file__).resolve().parents[1] / "src" / "optocell"
    stored = {m for f in src.rglob("*.py") for m in re.findall(r'load_or_build\(\s*"([a-z]+)"', f.read_text())}
    assert stored and stored <= set(T.CACHE_KINDS)


BAD = [  # (argv, the one stderr line); each run with --out OUT where the command takes one
    (["simulate", "--pulse-onsets", "0,nan"],
     "optocell simulate: error: --pulse-onsets (pulse_onsets): onset times must be finite numbers [s], got '0,nan'"),
    (["simulate", "--pulse-onsets", "inf"],
     "optocell simulate: error: --pulse-onsets (pulse_onsets): onset times must be finite numbers [s], got 'inf'"),
    (["simulate", "--pulse-onsets", ","],
     "optocell simulate: error: --pulse-onsets (pulse_onsets): give at least one onset time [s], got ','"),
    (["simulate", "--integrator", "exact", "--backend", "full"],
     "optocell simulate: error: --integrator: 'exact' integrates the modal equations of the reduced model; use "
     "--backend auto or reduced, or --integrator backward-euler with --backend full"),
    (["simulate", "--integrator", "rk4"], "optocell simulate: error: --integrator: must be one of backward-euler, "
     "exact, got 'rk4'"),
    (["simulate", "--pa-motor", "foo"], "optocell simulate: error: --pa-motor (pa_motor): must be y, x, isotropic, "
     "default, hazard, aic:A, tensor:Nxx,Nyy,Nxy or an angle in degrees, got 'foo'"),
    (["static", "--motor", "aic:1.5"], "optocell static: error: --motor: aic:A needs A in (-1, 1) "
     "(σ_yy/σ_xx = (1 - A)/(1 + A)), got '1.5'"),
    (["fit", "DATA", "--frame-interval", "0"], "optocell fit: error: --frame-interval (frame_interval): must be a "
     "finite number > 0 s, got '0'"),
    (["fit", "DATA", "--energy-col", "strain_energy_pJ", "--energy-unit", "kg"],
     "optocell fit: error: --energy-unit (energy_unit): unknown energy unit 'kg'; choose J, mJ, uJ, nJ, pJ, fJ or aJ"),
    (["fit", "DATA", "--pulse-onsets", "0,nan"],
     "optocell fit: error: --pulse-onsets (pulse_onsets): onset times must be finite numbers [s], got '0,nan'"),
]
CACHE_BAD = [
    (["cache", "info", "--kind", "meshes"], "optocell cache: error: --kind: must be one or more of mesh, ops, adhq, "
     "reduced, ybasis, legacy (the flag repeated or comma-separated), got ['meshes']"),
    (["cache", "clear", "--kind", "mesh,bogus"], "optocell cache: error: --kind: must be one or more of mesh, ops, "
     "adhq, reduced, ybasis, legacy (the flag repeated or comma-separated), got ['mesh,bogus']"),
]


@pytest.fixture
def data_csv(tmp_path):
    f = tmp_path / "data.csv"
    rows = [f"{t:.1f},{0.25 + (0.1 if t > 0 else 0.0):.4f}" for t in range(-100, 400, 10)]
    f.write_text("time_s,strain_energy_pJ\n" + "\n".join(rows) + "\n")
    return f


@pytest.mark.parametrize("argv, line", BAD)
def test_bad_values_of_new_rows_one_line_exit_1_nothing_written(argv, line, data_csv, tmp_path, capsys):
    out = tmp_path / "out"
    argv = [str(data_csv) if a == "DATA" else a for a in argv]
    assert main([*argv, "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert [ln for ln in err.splitlines() if ln.strip()] == [line]
    assert not out.exists()


@pytest.mark.parametrize("argv, line", CACHE_BAD)
def test_cache_kind_refuses_unknown_kinds(argv, line, tmp_path, monkeypatch, capsys):
    cache = tmp_path / "cache"
    (cache / "mesh").mkdir(parents=True)
    (cache / "mesh" / ("0" * 32 + ".npz")).write_bytes(b"entry")  # named like an entry
    monkeypatch.setenv("OPTOCELL_CACHE_DIR", str(cache))
    assert main(argv) == 1
    assert capsys.readouterr().err.strip().splitlines() == [line]
    assert (cache / "mesh" / ("0" * 32 + ".npz")).read_bytes() == b"entry"  # clear removed nothing


def test_cache_kind_list_forms(tmp_path, monkeypatch, capsys):
    cache = tmp_path / "cache"
    for k in ("mesh", "ops", "reduced"):
        (cache / k).mkdir(parents=True)
        (cache / k / ("0" * 32 + ".npz")).write_bytes(b"12345")  # named like entries (damaged ones)
    monkeypatch.setenv("OPTOCELL_CACHE_DIR", str(cache))
    import json

    assert main(["cache", "info", "--kind", "mesh,reduced", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [k["kind"] for k in d["kinds"]] == ["mesh", "reduced"] and d["total_bytes"] == 10
    assert main(["cache", "clear", "--kind", "ops", "--kind", "mesh"]) == 0
    assert sorted(p.name for p in cache.iterdir() if p.is_dir() and any(p.iterdir())) == ["reduced"]


@pytest.mark.filterwarnings("error")  # numpy's "input contained no data" warning was a second stderr line
@pytest.mark.parametrize("content", ["", "1,2\n3,4\n"])
def test_pa_region_polygon_file_without_a_polygon(content, data_csv, tmp_path, capsys):
    poly = tmp_path / "poly.csv"
    poly.write_text(content)
    out = tmp_path / "out"
    assert main(["fit", str(data_csv), "--lp", "4", "--pa-region", f"polygon:{poly}", "--out", str(out)]) == 1
    assert capsys.readouterr().err.splitlines() == [
        "optocell fit: error: --pa-region (pa_region): expected disc:CX,CY,R (R > 0) | half:ANGLE_DEG,OFFSET | "
        f"polygon:FILE.csv with finite numbers [µm, degrees], got 'polygon:{poly}'"]
    assert not out.exists()


def test_pattern_export_to_an_impossible_path_is_an_input_error(tmp_path, capsys):
    blocker = tmp_path / "afile"
    blocker.write_text("keep")
    assert main(["pattern", "export", "disc", "--out", str(blocker / "x.geojson")]) == 1  # was exit 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith(f"optocell pattern: error: --out: cannot write {blocker / 'x.geojson'} (")
    assert blocker.read_text() == "keep"
