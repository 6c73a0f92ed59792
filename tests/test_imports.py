"""Whole-process costs: nothing heavy is imported until used; figures never import pyplot."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

SRC = str(Path(__file__).resolve().parents[1] / "src")
HEAVY = ("matplotlib", "skfem", "gmsh", "meshio", "scipy", "shapely", "skimage", "dask", "tqdm", "h5py")


def _modules_after(code: str, tmp_path, env_extra=None) -> dict:
    """Run ``code`` in a fresh interpreter; return {"heavy": [...], "pyplot": bool}."""
    probe = code + (
        "\nimport json, sys\n"
        f"print(json.dumps({{'heavy': sorted(m for m in {HEAVY!r} if m in sys.modules),"
        " 'pyplot': 'matplotlib.pyplot' in sys.modules}))\n"
    )
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", ""),
           "OPTOCELL_CACHE_DIR": str(tmp_path / "cache")}
    env.pop("MPLBACKEND", None)  # pyplot-free figures must not need it
    env.update(env_extra or {})
    p = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads(p.stdout.strip().splitlines()[-1])


def test_cli_import_and_parser_are_light(tmp_path):
    r = _modules_after("import optocell.cli as c\nc.build_parser()", tmp_path)
    assert r["heavy"] == [], r


def test_help_of_every_command_is_light(tmp_path):
    code = (
        "import contextlib, io\nfrom optocell.cli import SUBCOMMANDS, main\n"
        "for name in SUBCOMMANDS:\n"
        "    with contextlib.redirect_stdout(io.StringIO()):\n"
        "        try:\n            main([name, '--help'])\n"
        "        except SystemExit:\n            pass\n"
    )
    r = _modules_after(code, tmp_path)
    assert r["heavy"] == [], r


def test_top_level_api_is_lazy(tmp_path):
    r = _modules_after("import optocell as oc\noc.Model(lp=3.75)\noc.disc", tmp_path)
    assert "matplotlib" not in r["heavy"] and "skfem" not in r["heavy"] and "gmsh" not in r["heavy"], r


def test_analytic_without_out_imports_no_plotting(tmp_path):
    r = _modules_after(
        "import contextlib, io\nfrom optocell.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    assert main(['analytic', '--area', '1000', '--lp', '4', '--sigma-back', '4', '--json']) == 0\n",
        tmp_path)
    assert "matplotlib" not in r["heavy"] and "skfem" not in r["heavy"], r


@pytest.mark.parametrize("argv", [
    ["analytic", "--area", "1000", "--lp", "4", "--sigma-back", "4"],
    ["static", "--pattern", "disc", "--area", "1000", "--lp", "4", "--sigma-back", "4", "--mesh-size", "1.5"],
    ["simulate", "--preset", "disc1000", "--mesh-size", "2.5", "--t-start", "-20", "--t-end", "100"],
])
def test_figures_are_drawn_without_pyplot(tmp_path, argv):
    out = tmp_path / "out"
    r = _modules_after(
        "import contextlib, io\nfrom optocell.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    assert main({argv + ['--out', str(out)]!r}) == 0\n",
        tmp_path)
    pngs = sorted(out.glob("*.png"))
    assert pngs and all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)
    assert "matplotlib" in r["heavy"] and not r["pyplot"], r


# -- --no-plots: scripted runs draw nothing and never import matplotlib -----------------------

@pytest.fixture(scope="module")
def cells_csv(tmp_path_factory):
    from optocell.batch.synthetic import write_synthetic_cells

    d = tmp_path_factory.mktemp("noplots")
    write_synthetic_cells(d / "cells.csv", n_cells=2, conditions=("ctrl",), seed=1, area_um2=500.0, lp_um=2.65,
                          mesh_size_um=2.0)
    return d / "cells.csv"


def _fit_opts():
    return ["--pattern", "disc", "--area", "500", "--lp", "2.65", "--motor", "y", "--mesh-size", "2"]


@pytest.mark.parametrize("cmd, flag", [("static", "--no-plots"), ("simulate", "--no-plots"), ("fit", "--no-plots"),
                                       ("fit", "--no-plot"), ("batch", "--no-plots"), ("sweep", "--no-plot")])
def test_no_plots_writes_no_figure_and_skips_matplotlib(tmp_path, cells_csv, cmd, flag):
    out = tmp_path / "out"
    if cmd == "static":
        argv = ["static", "--pattern", "disc", "--area", "500", "--lp", "2.65", "--mesh-size", "2"]
    elif cmd == "simulate":
        argv = ["simulate", "--preset", "disc1000", "--mesh-size", "2.5", "--t-start", "-20", "--t-end", "100"]
    elif cmd == "fit":  # the long table holds one condition; fit takes the mean curve of its cells
        argv = ["fit", str(cells_csv), *_fit_opts()]
    elif cmd == "batch":
        argv = ["batch", str(cells_csv), *_fit_opts(), "--workers", "1", "--no-progress"]
    else:
        toml = tmp_path / "sweep.toml"
        toml.write_text('[sweep]\nmode = "grid"\n[sweep.parameters]\nlp = [2, 4]\n'
                        '[base]\npattern = "disc"\narea = 500\nmesh_size = 2.5\nt_start = -20\nt_end = 100\n')
        argv = ["sweep", str(toml), "--workers", "1", "--no-progress"]
    r = _modules_after(
        "import contextlib, io\nfrom optocell.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    rc = main({argv + ['--out', str(out), flag]!r})\n"
        "assert rc == 0, rc\n",
        tmp_path)
    files = [p for p in out.rglob("*") if p.is_file()]
    assert files, "the command wrote nothing"
    assert not [p for p in files if p.suffix == ".png"], files
    assert "matplotlib" not in r["heavy"], r
    # every data file is still written (only the figures are left out), and the manifest lists them
    names = {p.relative_to(out).as_posix() for p in files} - {".optocell-manifest.json"}
    assert names == NO_PLOTS_FILES[cmd], sorted(names)
    assert set(json.loads((out / ".optocell-manifest.json").read_text())["files"]) == names


NO_PLOTS_FILES = {
    "static": {"fields.xdmf", "mesh.msh", "radial.csv", "summary.json"},
    "simulate": {"energy.csv", "summary.json"},
    "fit": {"fit.csv", "fit.json"},
    "batch": {"batch.json", "cells.csv", "conditions.csv", "cells/cell000.json", "cells/cell001.json",
              "curves/cell000.csv", "curves/cell001.csv"},
    "sweep": {"sweep.csv", "sweep.json"},
}
