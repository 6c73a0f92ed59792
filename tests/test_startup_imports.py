"""What stands on the critical path of a warm command (issue 22.3): scipy is imported without
numpy's tool modules (numpy unchanged afterwards), a warm `simulate` from the disk cache never
imports scipy.linalg, scipy.sparse.linalg or matplotlib (figure from the figure cache), and a
BLAS loaded inside `blas_threads(1)` still runs on one thread."""

from __future__ import annotations

import json
import os
import subprocess
import sys

SIM = ["simulate", "--pattern", "disc", "--area", "300", "--lp", "3.75", "--sigma-back", "3.9", "--motor", "isotropic",
       "--model", "kelvin-voigt", "--t-start", "-20", "--t-end", "200", "--dt", "2", "--mesh-size", "2"]
HEAVY = ("scipy.linalg", "scipy.sparse.linalg", "scipy.optimize", "matplotlib", "numpy.f2py", "numpy.testing")


def _py(code: str, env_extra=None) -> dict:
    env = {**os.environ, "MPLBACKEND": "Agg", **(env_extra or {})}
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_prime_scipy_skips_numpys_tools_and_restores_numpy():
    d = _py("import json, sys, numpy\n"
            "a0, d0 = list(numpy.__all__), dir(numpy)\n"
            "import optocell.operators, scipy.sparse\n"
            "import scipy._lib._array_api as api\n"
            "print(json.dumps({'tools': [m for m in ('numpy.f2py', 'numpy.testing') if m in sys.modules],\n"
            "  'all': numpy.__all__ == a0, 'dir': dir(numpy) == d0, 'linalg': hasattr(api.np_compat, 'linalg'),\n"
            "  'f2py_later': numpy.f2py.__name__}))")
    assert d == {"tools": [], "all": True, "dir": True, "linalg": True, "f2py_later": "numpy.f2py"}


def test_warm_simulate_imports_no_heavy_module(tmp_path):
    code = ("import contextlib, io, json, sys\n"
            "from optocell.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            f"    rc = main({SIM + ['--out', str(tmp_path / 'o'), '--json', '--overwrite']!r})\n"
            f"print(json.dumps({{'rc': rc, 'heavy': [m for m in {HEAVY!r} if m in sys.modules]}}))")
    env = {"OPTOCELL_CACHE_DIR": str(tmp_path / "cache")}
    cold = _py(code, env)
    warm = _py(code, env)
    assert cold["rc"] == 0 and "matplotlib" in cold["heavy"]  # the first run draws and builds
    assert warm == {"rc": 0, "heavy": []}


def test_blas_loaded_inside_the_block_runs_on_one_thread():
    d = _py("import json, numpy\n"
            "from optocell.blas import blas_threads\n"
            "from threadpoolctl import threadpool_info\n"
            "with blas_threads(1):\n"
            "    import scipy.linalg\n"
            "    inside = {i['filepath']: i['num_threads'] for i in threadpool_info() if i['user_api'] == 'blas'}\n"
            "with blas_threads(1):\n"
            "    again = {i['filepath']: i['num_threads'] for i in threadpool_info() if i['user_api'] == 'blas'}\n"
            "print(json.dumps({'inside': sorted(set(inside.values())), 'again': sorted(set(again.values())),\n"
            "                  'n': len(inside)}))", {"OPENBLAS_NUM_THREADS": "", "OMP_NUM_THREADS": ""})
    assert d["inside"] == [1] and d["again"] == [1] and d["n"] >= 1


def test_a_library_import_leaves_scipys_docstrings_alone():
    d = _py("import json\n"
            "import optocell.linalg\n"
            "import scipy.special, scipy._lib._array_api as api\n"
            "print(json.dumps({'doc': api.FunctionDoc.__name__}))")
    assert d == {"doc": "FunctionDoc"}


def test_scipy_docstrings_keep_their_capability_note():
    d = _py("import json\n"
            "import optocell.scipy_import as si\n"
            "si.LIGHT_DOCS = True  # as optocell.cli.main sets it for a command line\n"
            "import optocell.linalg\n"
            "import scipy.special, scipy._lib._array_api as api\n"
            "doc = scipy.special.logsumexp.__doc__\n"
            "print(json.dumps({'light': api.FunctionDoc.__name__, 'note': 'Array API Standard Support' in doc,\n"
            "  'params': 'Parameters' in doc, 'registered': scipy.special.logsumexp in api.xp_capabilities_table}))")
    assert d == {"light": "_AppendNote", "note": True, "params": True, "registered": True}


def test_dist_version_is_importlib_metadatas_answer(tmp_path, monkeypatch):
    from importlib import metadata

    from optocell import versions

    for name in ("numpy", "scipy", "scikit-fem", "scikit_fem", "gmsh", "meshio", "matplotlib", "no-such-dist-xyz"):
        try:
            expected = metadata.version(name)
        except metadata.PackageNotFoundError:
            expected = None
        assert versions.dist_version(name) == expected, name
    # a dist-info folder earlier on the path wins, as in importlib.metadata; an egg-info is left to it
    (tmp_path / "Fake_Pkg-9.8.7.dist-info").mkdir()
    (tmp_path / "Fake_Pkg-9.8.7.dist-info" / "METADATA").write_text("Metadata-Version: 2.1\nName: fake-pkg\n"
                                                                   "Version: 9.8.7\n\nbody\n")
    (tmp_path / "eggy-1.0.egg-info").mkdir()
    (tmp_path / "eggy-1.0.egg-info" / "PKG-INFO").write_text("Metadata-Version: 1.1\nName: eggy\nVersion: 1.0\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(versions, "_LISTINGS", {})
    assert versions.dist_version("fake.pkg") == metadata.version("fake-pkg") == "9.8.7"
    assert versions._fast("eggy") is ... and versions.dist_version("eggy") == metadata.version("eggy") == "1.0"


def test_a_warm_simulate_imports_neither_importlib_metadata_nor_email(tmp_path):
    code = ("import contextlib, io, json, sys\n"
            "from optocell.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            f"    rc = main({SIM + ['--out', str(tmp_path / 'o'), '--json', '--overwrite']!r})\n"
            "print(json.dumps({'rc': rc, 'heavy': [m for m in ('importlib.metadata', 'email') if m in sys.modules]}))")
    env = {"OPTOCELL_CACHE_DIR": str(tmp_path / "cache")}
    _py(code, env)
    assert _py(code, env) == {"rc": 0, "heavy": []}
    versions = json.loads((tmp_path / "o" / "summary.json").read_text())
    found = json.dumps(versions)
    assert '"gmsh"' in found and '"numpy"' in found


def test_scipy_imported_first_by_anyone_is_primed():
    d = _py("import json, sys, numpy\n"
            "a0, d0 = list(numpy.__all__), dir(numpy)\n"
            "import optocell.system, optocell.timecourse\n"
            "before = 'scipy' in sys.modules\n"
            "from scipy.optimize import least_squares  # as a fit imports it, after the core\n"
            "import scipy._lib._array_api as api\n"
            "print(json.dumps({'before': before, 'tools': [m for m in ('numpy.f2py', 'numpy.testing') if m in sys.modules],\n"
            "  'all': numpy.__all__ == a0, 'dir': dir(numpy) == d0, 'linalg': hasattr(api.np_compat, 'linalg')}))")
    assert d == {"before": False, "tools": [], "all": True, "dir": True, "linalg": True}


def test_linalg_batch_notes_stay_in_the_docstrings_on_the_command_line():
    code = ("import json, sys\n"
            "import optocell.scipy_import as si\n"
            "si.LIGHT_DOCS = {light}\n"
            "import optocell.system\n"
            "import scipy.linalg, scipy._lib._util as u\n"
            "note = 'batch\" dimensions prepended'\n"
            "print(json.dumps({{'doc': u.FunctionDoc.__name__,\n"
            "  'notes': [note in f.__doc__ for f in (scipy.linalg.inv, scipy.linalg.solve, scipy.linalg.eigh)]}}))")
    assert _py(code.format(light=True)) == {"doc": "_AppendNote", "notes": [True, True, True]}
    assert _py(code.format(light=False)) == {"doc": "FunctionDoc", "notes": [True, True, True]}
