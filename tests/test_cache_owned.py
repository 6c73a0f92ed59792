"""The disk cache owns only what it wrote (issue 20 items 1 and 11).

A marker file with a per-cache secret at the root; a non-empty folder without it is refused
as OPTOCELL_CACHE_DIR; info/clear/eviction touch only entries (by name and header); every
entry carries an HMAC of its header under the secret, so an entry edited and re-signed with a
recomputed checksum, or an entry of another key with its header edited, is rebuilt.
"""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from optocell import InputError, cache

SRC = str(Path(__file__).resolve().parents[1] / "src")


def _build(v=1.0):
    return lambda: {"x": np.arange(5.0) * v}


@pytest.fixture
def cdir(tmp_path, monkeypatch):
    d = tmp_path / "cache"
    monkeypatch.setenv("OPTOCELL_CACHE_DIR", str(d))
    return d


def _cli(argv, env_dir):
    env = {**os.environ, "PYTHONPATH": SRC, "OPTOCELL_CACHE_DIR": str(env_dir)}
    return subprocess.run([sys.executable, "-m", "optocell", *argv], capture_output=True, text=True, env=env,
                          timeout=120)


def _user_folder(tmp_path):
    home = tmp_path / "home"
    (home / "Documents").mkdir(parents=True)
    (home / "Documents" / "thesis.tex").write_text("\\chapter{x}")
    (home / "t.tex").write_text("mine")
    return home


def test_new_folder_gets_a_private_marker_with_a_secret(cdir):
    cache.load_or_build("demo", ["p"], _build())
    doc = json.loads((cdir / cache.MARKER).read_text())
    assert len(bytes.fromhex(doc["secret"])) == 32
    assert (cdir / cache.MARKER).stat().st_mode & 0o077 == 0


def test_folder_with_user_files_is_refused_and_untouched(tmp_path, monkeypatch):
    home = _user_folder(tmp_path)
    monkeypatch.setenv("OPTOCELL_CACHE_DIR", str(home))
    with pytest.raises(InputError, match=r"^OPTOCELL_CACHE_DIR: .* is not empty and is not an optocell cache"):
        cache.load_or_build("demo", ["p"], _build())
    for argv in (["cache", "info"], ["cache", "clear"]):
        r = _cli(argv, home)
        assert r.returncode == 1, r
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and "OPTOCELL_CACHE_DIR" in lines[0] and "Traceback" not in r.stderr
    assert (home / "Documents" / "thesis.tex").read_text() == "\\chapter{x}" and (home / "t.tex").exists()
    assert not (home / cache.MARKER).exists()


def test_user_files_inside_a_cache_are_never_listed_cleared_or_evicted(cdir, monkeypatch):
    cache.load_or_build("mesh", ["a"], _build())
    (cdir / "Documents").mkdir()
    (cdir / "Documents" / "notes.txt").write_text("keep")
    (cdir / "mesh" / "t.tex").write_text("keep")
    np.savez(cdir / "mesh" / ("0" * 32 + ".npz"), x=np.ones(3))  # named like an entry, no optocell header
    kinds = {k.kind: k for k in cache.info(cdir)}
    assert set(kinds) == {"mesh"} and kinds["mesh"].entries == 1
    monkeypatch.setenv("OPTOCELL_CACHE_MAX_MB", "0.000001")  # evict everything that can go
    cache.load_or_build("mesh", ["b"], _build(2.0))
    cache.load_or_build("mesh", ["c"], _build(3.0))
    assert (cdir / "mesh" / "t.tex").exists() and (cdir / "mesh" / ("0" * 32 + ".npz")).exists()
    n, _ = cache.clear(root=cdir)
    assert n >= 1
    assert (cdir / "Documents" / "notes.txt").read_text() == "keep"
    assert (cdir / "mesh" / "t.tex").read_text() == "keep" and (cdir / "mesh" / ("0" * 32 + ".npz")).exists()
    assert not [f for f in (cdir / "mesh").iterdir() if cache._ENTRY.fullmatch(f.name) and cache._has_header(f)]


def test_an_older_cache_without_marker_is_adopted(tmp_path, monkeypatch):
    d = tmp_path / "old"
    (d / "mesh").mkdir(parents=True)
    (d / "mesh" / ("a" * 32 + ".npz")).write_bytes(b"entry of an old version")
    (d / "mesh-0123.npz").write_bytes(b"0.1 layout")
    monkeypatch.setenv("OPTOCELL_CACHE_DIR", str(d))
    assert cache.load_or_build("demo", ["p"], _build())["x"][1] == 1.0
    assert (d / cache.MARKER).is_file()


def _resign(f: Path, edit):
    """Edit an entry and recompute its checksum, as a careful forger would."""
    with np.load(f) as z:
        d = {n: z[n] for n in z.files}
    meta = json.loads(bytes(d.pop("__meta__")).decode())
    edit(d, meta)
    meta["checksum"] = cache.checksum(d)
    meta["arrays"] = sorted(d)
    with open(f, "wb") as fh:
        np.savez(fh, **d, __meta__=np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8))


def test_edited_and_resigned_entry_is_detected_and_rebuilt(cdir, caplog):
    cache.load_or_build("mesh", ["p"], _build())
    f = next((cdir / "mesh").glob("*.npz"))

    def scale(d, meta):
        d["x"] = d["x"] * 1.05

    _resign(f, scale)
    with caplog.at_level(logging.WARNING, logger="optocell.cache"):
        x = cache.load_or_build("mesh", ["p"], _build())["x"]
    np.testing.assert_array_equal(x, np.arange(5.0))
    assert caplog.text.count("cache problem") == 1 and "signature mismatch" in caplog.text
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="optocell.cache"):  # rebuilt: a clean hit now
        cache.load_or_build("mesh", ["p"], _build(9.0))
    assert "cache problem" not in caplog.text


def test_entry_of_another_key_with_edited_header_is_not_used(cdir, caplog):
    cache.load_or_build("ops", ["motor f=2"], _build(2.0))  # the entry of another key
    other = next((cdir / "ops").glob("*.npz"))
    key = cache.make_key("ops", ["motor f=1"])
    target = cdir / "ops" / f"{key}.npz"
    other.rename(target)
    _resign(target, lambda d, meta: meta.update(key=key))
    with caplog.at_level(logging.WARNING, logger="optocell.cache"):
        x = cache.load_or_build("ops", ["motor f=1"], _build(1.0))["x"]
    np.testing.assert_array_equal(x, np.arange(5.0))
    assert "signature mismatch" in caplog.text


def test_an_entry_copied_from_another_cache_is_not_trusted(tmp_path, monkeypatch):
    a, b = tmp_path / "a", tmp_path / "b"
    monkeypatch.setenv("OPTOCELL_CACHE_DIR", str(a))
    cache.load_or_build("demo", ["p"], _build(7.0))
    monkeypatch.setenv("OPTOCELL_CACHE_DIR", str(b))
    cache.load_or_build("demo", ["q"], _build())  # b becomes a cache with its own secret
    f = next((a / "demo").glob("*.npz"))
    (b / "demo" / f.name).write_bytes(f.read_bytes())
    with pytest.raises(cache.CacheEntryError, match="signature mismatch"):
        cache.read_entry(b / "demo" / f.name, "demo", f.stem)


def test_a_folder_another_process_is_making_a_cache_is_not_foreign(tmp_path, monkeypatch):
    """Two workers' first use of one empty cache folder: the second sees the first's marker temp
    file (``.optocell-cache.XXXX.tmp``, before the link) and must not call the folder foreign
    (the race of tests/test_reliability_sigterm.py on two workers)."""
    d = tmp_path / "shared"
    d.mkdir()
    (d / ".optocell-cache.q4woyu5j.tmp").write_text("{}")  # the other process, mid-way
    monkeypatch.setenv("OPTOCELL_CACHE_DIR", str(d))
    assert cache.load_or_build("demo", ["p"], _build())["x"][1] == 1.0
    assert (d / cache.MARKER).is_file()
    (d / "notes.txt").write_text("mine")  # a user's file is still refused in a folder without marker
    other = tmp_path / "user"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    (other / ".optocell-cache.abc.tmp").write_text("{}")
    with pytest.raises(InputError, match="notes.txt"):
        cache.check_root(other)
