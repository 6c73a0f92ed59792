"""Persistent disk cache (optocell.cache): hits across processes, verification, rebuilds."""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import optocell
from optocell import cache

SRC = str(Path(__file__).resolve().parents[1] / "src")


@pytest.fixture
def cdir(tmp_path, monkeypatch):
    d = tmp_path / "cache"
    monkeypatch.setenv("OPTOCELL_CACHE_DIR", str(d))
    return d


class Builder:
    def __init__(self, value=1.0):
        self.calls = 0
        self.value = value

    def __call__(self):
        self.calls += 1
        return {"x": np.arange(5.0) * self.value, "i": np.array([3, 1, 2])}


def _only_entry(cdir, kind):
    files = sorted((cdir / kind).glob("*.npz"))
    assert len(files) == 1, files
    return files[0]


def test_hit_returns_stored_arrays_without_building(cdir):
    b = Builder()
    a1 = cache.load_or_build("demo", ["p", 1.5], b)
    a2 = cache.load_or_build("demo", ["p", 1.5], b)
    assert b.calls == 1
    np.testing.assert_array_equal(a1["x"], a2["x"])
    np.testing.assert_array_equal(a2["i"], [3, 1, 2])
    assert not list((cdir / "demo").glob(".*")), "temporary files left behind"


def test_key_depends_on_every_part_and_the_version(cdir, monkeypatch):
    b = Builder()
    cache.load_or_build("demo", ["p", 1.5], b)
    cache.load_or_build("demo", ["p", 1.5000001], b)  # another input: a miss
    cache.load_or_build("demo", ["p", np.array([1.0, 2.0])], b)
    cache.load_or_build("demo", ["p", np.array([1.0, 2.5])], b)
    assert b.calls == 4
    monkeypatch.setattr(optocell, "__version__", optocell.__version__ + ".post1")
    cache.load_or_build("demo", ["p", 1.5], b)  # same inputs, new optocell version: a miss
    assert b.calls == 5
    assert len(list((cdir / "demo").glob("*.npz"))) == 5


def test_entry_of_another_version_is_never_trusted(cdir, monkeypatch, caplog):
    """Even under the right file name, an entry whose header names another version is rebuilt."""
    b = Builder()
    cache.load_or_build("demo", ["p"], b)
    f = _only_entry(cdir, "demo")
    key = f.stem
    arrays = cache.read_entry(f, "demo", key)
    monkeypatch.setattr(optocell, "__version__", "0.0.1")
    cache.write_entry(f, "demo", key, arrays)  # written by "0.0.1" under the current key
    monkeypatch.undo()
    os.environ["OPTOCELL_CACHE_DIR"] = str(cdir)
    with caplog.at_level(logging.WARNING, logger="optocell.cache"):
        cache.load_or_build("demo", ["p"], b)
    assert b.calls == 2 and "cache problem" in caplog.text and "0.0.1" in caplog.text


def _corrupt(f: Path):
    f.write_bytes(os.urandom(f.stat().st_size))


def _truncate(f: Path):
    data = f.read_bytes()
    f.write_bytes(data[: len(data) // 2])


def _tamper(f: Path):
    """Rewrite a well-formed entry with x × 1.05, keeping its header."""
    with np.load(f) as z:
        d = {n: z[n] for n in z.files}
    d["x"] = d["x"] * 1.05
    with open(f, "wb") as fh:
        np.savez(fh, **d)


def _headerless(f: Path):
    with np.load(f) as z:
        d = {n: z[n] for n in z.files if n != "__meta__"}
    with open(f, "wb") as fh:
        np.savez(fh, **d)


def _empty(f: Path):
    f.write_bytes(b"")


@pytest.mark.parametrize("damage", [_corrupt, _truncate, _tamper, _headerless, _empty])
def test_damaged_entry_is_reported_and_rebuilt(cdir, caplog, damage):
    b = Builder()
    cache.load_or_build("demo", ["p"], b)
    f = _only_entry(cdir, "demo")
    damage(f)
    with caplog.at_level(logging.WARNING, logger="optocell.cache"):
        a = cache.load_or_build("demo", ["p"], b)
    assert b.calls == 2
    np.testing.assert_array_equal(a["x"], np.arange(5.0))  # the rebuilt value, not the damaged one
    assert "cache problem" in caplog.text and str(f) in caplog.text
    cache.read_entry(_only_entry(cdir, "demo"), "demo")  # and the entry on disk is good again


def test_decode_failure_is_a_cache_problem(cdir, caplog):
    b = Builder()
    cache.load_or_build("demo", ["p"], b)

    def bad_decode(z):
        raise ValueError("points must be finite")

    with caplog.at_level(logging.WARNING, logger="optocell.cache"):
        a = cache.load_or_build("demo", ["p"], b, decode=bad_decode)
    assert b.calls == 2 and isinstance(a, dict) and "cache problem" in caplog.text


def test_cache_off_and_unwritable_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("OPTOCELL_CACHE_DIR", "off")
    assert cache.cache_dir() is None
    b = Builder()
    cache.load_or_build("demo", ["p"], b)
    cache.load_or_build("demo", ["p"], b)
    assert b.calls == 2
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("OPTOCELL_CACHE_DIR", str(blocker / "sub"))  # cannot be created
    a = cache.load_or_build("demo", ["p"], b)
    assert b.calls == 3 and a["x"][1] == 1.0


def test_info_and_clear(cdir):
    cache.load_or_build("alpha", ["p"], Builder())
    cache.load_or_build("alpha", ["q"], Builder())
    cache.load_or_build("beta", ["p"], Builder())
    info = {k.kind: k for k in cache.info()}
    assert info["alpha"].entries == 2 and info["beta"].entries == 1 and info["alpha"].bytes > 0
    n, size = cache.clear(["alpha"])
    assert n == 2 and size == info["alpha"].bytes
    assert [k.kind for k in cache.info()] == ["beta"]
    assert cache.clear()[0] == 1 and cache.info() == []


# -- the pipeline, in fresh processes -------------------------------------------------------

_RUN = r"""
import json, logging, sys
logging.basicConfig(level=logging.DEBUG, stream=sys.stderr, format="%(name)s: %(message)s")
import optocell as oc
s = oc.build_system(oc.disc(1000), oc.Model(lp=4.0), motor="y", mesh_size_um=1.0)
U = oc.solve_static(s, 4.0).strain_energy_pJ
print(json.dumps({"U": U, "n": int(s.n_dofs), "gmsh": "gmsh" in sys.modules, "skfem": "skfem" in sys.modules}))
"""


def _run(cdir, env_extra=None):
    env = {**os.environ, "PYTHONPATH": SRC, "OPTOCELL_CACHE_DIR": str(cdir), **(env_extra or {})}
    p = subprocess.run([sys.executable, "-c", _RUN], capture_output=True, text=True, env=env, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads(p.stdout.strip().splitlines()[-1]), p.stderr


def test_second_process_hits_mesh_and_operators(cdir):
    r1, log1 = _run(cdir)
    assert "cache stored mesh/" in log1 and "cache stored ops/" in log1
    r2, log2 = _run(cdir)
    assert "cache hit mesh/" in log2 and "cache hit ops/" in log2 and "meshed disc" not in log2
    assert not r2["gmsh"] and not r2["skfem"], "a warm run needs neither gmsh nor scikit-fem"
    assert r2["U"] == r1["U"] and r2["n"] == r1["n"]


@pytest.mark.parametrize("damage", [_corrupt, _truncate, "points x 1.05"])
def test_damaged_mesh_entry_gives_the_same_U_s(cdir, damage):
    """Issue 14 item 4: a mesh entry rewritten with points × 1.05 must not change U_s."""
    r1, _ = _run(cdir)
    f = _only_entry(cdir, "mesh")
    if damage == "points x 1.05":
        with np.load(f) as z:
            d = {n: z[n] for n in z.files}
        d["points"] = d["points"] * 1.05
        with open(f, "wb") as fh:
            np.savez(fh, **d)
    else:
        damage(f)
    r2, log2 = _run(cdir)
    assert "cache problem: mesh entry" in log2 and "meshed disc" in log2
    assert r2["U"] == pytest.approx(r1["U"], rel=1e-12)
    r3, log3 = _run(cdir)  # rebuilt entry is good again
    assert "cache hit mesh/" in log3 and r3["U"] == pytest.approx(r1["U"], rel=1e-12)


def test_tampered_operator_entry_is_rebuilt(cdir):
    r1, _ = _run(cdir)
    f = _only_entry(cdir, "ops")
    with np.load(f) as z:
        d = {n: z[n] for n in z.files}
    d["K_mu.data"] = d["K_mu.data"] * 1.05
    with open(f, "wb") as fh:
        np.savez(fh, **d)
    r2, log2 = _run(cdir)
    assert "cache problem: ops entry" in log2 and "assembled" in log2
    assert r2["U"] == pytest.approx(r1["U"], rel=1e-12)


def test_version_change_misses_in_a_fresh_process(cdir, tmp_path):
    _run(cdir)
    shim = tmp_path / "shim"
    shim.mkdir()
    (shim / "sitecustomize.py").write_text("import optocell\noptocell.__version__ = '99.0'\n")
    r, log = _run(cdir, {"PYTHONPATH": f"{shim}{os.pathsep}{SRC}"})
    assert "cache hit" not in log and "cache stored mesh/" in log and "cache stored ops/" in log
    assert len(list((cdir / "mesh").glob("*.npz"))) == 2


# -- optocell cache info|clear ---------------------------------------------------------------


def _cli(argv, capsys):
    from optocell.cli import main

    rc = main(argv)
    return rc, capsys.readouterr()


def test_cli_info_and_clear(cdir, capsys):
    cache.load_or_build("mesh", ["a"], Builder())
    cache.load_or_build("mesh", ["b"], Builder())
    cache.load_or_build("ops", ["a"], Builder())
    (cdir / "mesh-0123.npz").write_bytes(b"old layout")  # optocell 0.1 mesh cache file
    f = sorted((cdir / "mesh").glob("*.npz"))[0]
    _truncate(f)
    rc, out = _cli(["cache", "info", "--json", "--verify"], capsys)
    assert rc == 0
    d = json.loads(out.out)
    kinds = {k["kind"]: k for k in d["kinds"]}
    assert d["cache_dir"] == str(cdir) and d["total_entries"] == 4
    assert kinds["mesh"]["entries"] == 2 and kinds["mesh"]["bad_entries"] == 1 and kinds["ops"]["bad_entries"] == 0
    assert kinds["legacy"]["entries"] == 1
    assert d["total_bytes"] == sum(p.stat().st_size for p in cdir.rglob("*") if p.is_file() and p.name != cache.MARKER)
    rc, out = _cli(["cache", "info"], capsys)
    assert rc == 0 and "mesh" in out.out and "total" in out.out
    rc, out = _cli(["cache", "clear", "--kind", "ops", "--json"], capsys)
    assert rc == 0 and json.loads(out.out)["removed_entries"] == 1 and not (cdir / "ops").exists()
    rc, out = _cli(["cache", "clear"], capsys)
    assert rc == 0 and "removed 3 entries" in out.out
    assert [p.name for p in cdir.rglob("*")] == [cache.MARKER]  # only the marker is left
    rc, out = _cli(["cache", "info"], capsys)
    assert "empty" in out.out


def test_cli_cache_disabled_and_bad_action(monkeypatch, capsys):
    monkeypatch.setenv("OPTOCELL_CACHE_DIR", "off")
    rc, out = _cli(["cache", "info", "--json"], capsys)
    assert rc == 0 and json.loads(out.out)["enabled"] is False
    with pytest.raises(SystemExit) as e:
        _cli(["cache", "purge"], capsys)
    assert e.value.code == 1


def test_numpy_scalars_key_like_python_numbers():
    assert cache.make_key("k", [np.int32(3), np.float64(1.5), np.bool_(True)]) == cache.make_key("k", [3, 1.5, True])
    assert cache.make_key("k", [3]) == cache.make_key("k", [3.0])
    assert cache.make_key("k", [True]) != cache.make_key("k", [1])
    assert cache.make_key("k", ["3"]) != cache.make_key("k", [3])


def test_size_limit_evicts_least_recently_used(cdir, monkeypatch):
    big = lambda: {"x": np.zeros(50_000)}  # noqa: E731 - 400 kB each
    for k in ("a", "b", "c"):
        cache.load_or_build("demo", [k], big)
        time.sleep(0.02)
    cache.load_or_build("demo", ["a"], big)  # a hit: "a" is now the most recently used
    monkeypatch.setenv("OPTOCELL_CACHE_MAX_MB", "1.0")  # room for two entries
    stale = cdir / "demo" / ".dead.123.tmp.npz"
    stale.write_bytes(b"x")
    os.utime(stale, (time.time() - 7200, time.time() - 7200))
    b = Builder()
    cache.load_or_build("demo", ["d"], b)  # writing "d" evicts down to 80 % of 1 MB
    left = {cache.read_entry(f, "demo")["x"].size for f in (cdir / "demo").glob("*.npz")}
    names = sorted(f.name for f in (cdir / "demo").iterdir())
    assert not stale.exists()
    assert len(names) == 2 and 5 in left  # "d" (5 values) and the most recently used "a"
    assert cache.make_key("demo", ["a"]) + ".npz" in names
