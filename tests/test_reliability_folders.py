"""Output folders never lose what optocell did not write (issue 20 items 2-5, issue 19 item 4).

--overwrite never replaces or deletes a user's file (a clash is refused, naming it), an earlier
run's folder is kept unless --overwrite (naming the command that wrote it), pattern export
refuses an existing file, publishing into the working folder is atomic under SIGKILL (checked at
every step with the OPTOCELL_FAULT hook), symlinks are written through and the lock is on the
resolved path.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from optocell.cli import main
from optocell.errors import InputError
from optocell.io import atomic, outdir
from optocell.io.outdir import MANIFEST

SRC = str(Path(__file__).resolve().parents[1] / "src")
ANALYTIC = ["analytic", "--area", "1000", "--lp", "4", "--sigma-back", "4"]


def files(folder: Path) -> set:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()}


def err_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def _write(out, names: dict, command="test", overwrite=True):
    with outdir.staged_dir(out, command, overwrite=overwrite) as tmp:
        for name, text in names.items():
            (tmp / name).parent.mkdir(parents=True, exist_ok=True)
            (tmp / name).write_text(text)


# ------------------------------------------------------------------------- item 2
def test_overwrite_never_replaces_a_users_file_of_the_same_name(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    (out / "summary.json").write_text('{"mine": true}')
    (out / "drafts").mkdir()  # an empty folder of the user's
    assert main([*ANALYTIC, "--out", str(out), "--overwrite"]) == 0  # analytic writes no summary.json
    assert (out / "summary.json").read_text() == '{"mine": true}' and (out / "drafts").is_dir()
    (out / "analytic.json").unlink()
    (out / "analytic.json").write_text("my own analytic.json")
    manifest = json.loads((out / MANIFEST).read_text())
    manifest["files"].remove("analytic.json")  # now it is not optocell's
    (out / MANIFEST).write_text(json.dumps(manifest))
    assert main([*ANALYTIC, "--out", str(out), "--overwrite"]) == 1
    line = err_line(capsys)
    assert "'analytic.json'" in line and "never replaced" in line
    assert (out / "analytic.json").read_text() == "my own analytic.json" and (out / "drafts").is_dir()


def test_empty_user_folder_survives_a_republish(tmp_path):
    out = tmp_path / "o"
    _write(out, {"a.txt": "1"})
    (out / "empty" / "deeper").mkdir(parents=True)
    _write(out, {"a.txt": "2"})
    assert (out / "empty" / "deeper").is_dir() and (out / "a.txt").read_text() == "2"


# ------------------------------------------------------------------- issue 19 item 4
def test_an_earlier_folder_of_another_command_is_kept(tmp_path, capsys):
    out = tmp_path / "pulses"
    assert main(["static", "--mesh-size", "4", "--no-plots", "--out", str(out)]) == 0
    before = {f: (out / f).read_bytes() for f in files(out)}
    capsys.readouterr()
    assert main([*ANALYTIC, "--out", str(out)]) == 1
    line = err_line(capsys)
    assert "earlier `optocell static` run" in line and "--overwrite" in line
    assert {f: (out / f).read_bytes() for f in files(out)} == before
    assert main([*ANALYTIC, "--out", str(out)]) == 1  # the same command again: also kept
    capsys.readouterr()
    assert main([*ANALYTIC, "--out", str(out), "--overwrite"]) == 0
    assert "analytic.json" in files(out) and "summary.json" not in files(out)


# ------------------------------------------------------------------------- item 3
def test_pattern_export_refuses_an_existing_file(tmp_path, capsys):
    f = tmp_path / "h.geojson"
    f.write_text("my file")
    assert main(["pattern", "export", "disc", "--out", str(f)]) == 1
    line = err_line(capsys)
    assert "--out" in line and "exists" in line and "--overwrite" in line
    assert f.read_text() == "my file"
    assert main(["pattern", "export", "disc", "--out", str(f), "--overwrite"]) == 0
    assert json.loads(f.read_text())["type"] == "FeatureCollection"


def test_pattern_export_through_a_symlink_keeps_the_link(tmp_path):
    target = tmp_path / "real.geojson"
    link = tmp_path / "link.geojson"
    link.symlink_to(target)  # dangling until written
    assert main(["pattern", "export", "disc", "--out", str(link)]) == 0
    assert link.is_symlink() and target.is_file()


# ------------------------------------------------------------------------- item 4
PUBLISH = textwrap.dedent("""
    import sys
    from optocell.io.outdir import staged_dir
    with staged_dir(".", "test", overwrite=True) as tmp:
        for name in ("energy.csv", "summary.json", "fields.xdmf"):
            (tmp / name).write_text(sys.argv[1])
""")


def _state(out: Path) -> dict:
    return {f: (out / f).read_text() for f in files(out) if f != MANIFEST}


@pytest.mark.parametrize("point", ["journal", "invalidated", "moving", "moved"])
def test_sigkill_while_publishing_into_the_working_folder(tmp_path, point):
    out = tmp_path / "work"
    out.mkdir()
    env = {**os.environ, "PYTHONPATH": SRC}
    assert subprocess.run([sys.executable, "-c", PUBLISH, "old"], cwd=out, env=env).returncode == 0
    (out / "notes.txt").write_text("mine")
    old = _state(out)
    r = subprocess.run([sys.executable, "-c", PUBLISH, "new"], cwd=out, env={**env, "OPTOCELL_FAULT": point})
    assert r.returncode == -9
    man = json.loads((out / MANIFEST).read_text())
    state = _state(out)
    if man.get("complete"):  # a complete manifest always describes the files beside it
        assert state == old
    assert state["notes.txt"] == "mine"
    outdir.claim_output(out, "test", overwrite=True)  # the next run into the folder finishes the job
    atomic.release_all_outputs()
    man = json.loads((out / MANIFEST).read_text())
    assert man["complete"] and set(man["files"]) == set(files(out)) - {MANIFEST, "notes.txt"}
    assert _state(out) == {"energy.csv": "new", "summary.json": "new", "fields.xdmf": "new", "notes.txt": "mine"}
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


SWAP = textwrap.dedent("""
    import sys
    from optocell.io.outdir import staged_dir
    with staged_dir(sys.argv[2], "test", overwrite=True) as tmp:
        for name in ("energy.csv", "summary.json"):
            (tmp / name).write_text(sys.argv[1])
""")


@pytest.mark.parametrize("point", ["publish", "published"])
def test_sigkill_around_the_one_rename(tmp_path, point):
    out = tmp_path / "o"
    env = {**os.environ, "PYTHONPATH": SRC}
    assert subprocess.run([sys.executable, "-c", SWAP, "old", str(out)], env=env).returncode == 0
    r = subprocess.run([sys.executable, "-c", SWAP, "new", str(out)], env={**env, "OPTOCELL_FAULT": point})
    assert r.returncode == -9
    state = _state(out)
    assert state in ({"energy.csv": "old", "summary.json": "old"}, {"energy.csv": "new", "summary.json": "new"})
    man = json.loads((out / MANIFEST).read_text())
    assert man["complete"] and set(man["files"]) == set(state)
    outdir.claim_output(out, "test", overwrite=True)  # the dead run's staging folder goes
    atomic.release_all_outputs()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_out_dot_in_the_cli_is_published_whole(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main([*ANALYTIC, "--out", "."]) == 0
    assert main([*ANALYTIC, "--sigma-back", "5", "--out", ".", "--overwrite"]) == 0
    assert json.loads((tmp_path / "analytic.json").read_text())["sigma_back_kPa"] == 5.0
    man = json.loads((tmp_path / MANIFEST).read_text())
    assert man["complete"] and set(man["files"]) == files(tmp_path) - {MANIFEST}


# ------------------------------------------------------------------------- item 5
def test_out_through_a_symlink_writes_the_target_and_keeps_the_link(tmp_path):
    a = tmp_path / "A"
    link = tmp_path / "L"
    link.symlink_to(a, target_is_directory=True)
    assert main([*ANALYTIC, "--out", str(link)]) == 0
    assert link.is_symlink() and "analytic.json" in files(a)
    assert main([*ANALYTIC, "--out", str(link), "--overwrite"]) == 0
    assert link.is_symlink() and os.readlink(link) == str(a)
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_lock_is_on_the_resolved_folder(tmp_path):
    a = tmp_path / "A"
    link = tmp_path / "L"
    link.symlink_to(a, target_is_directory=True)
    holder = textwrap.dedent("""
        import sys, time
        from optocell.io.outdir import claim_output
        claim_output(sys.argv[1], "test")
        print("ready", flush=True)
        time.sleep(30)
    """)
    p = subprocess.Popen([sys.executable, "-c", holder, str(a)], stdout=subprocess.PIPE, text=True,
                         env={**os.environ, "PYTHONPATH": SRC})
    try:
        assert p.stdout.readline().strip() == "ready"
        with pytest.raises(InputError, match="in use by another optocell run"):
            outdir.claim_output(link, "test")
    finally:
        p.kill()
        p.wait()


def test_stale_staging_beside_a_link_is_removed(tmp_path):
    a = tmp_path / "A"
    link = tmp_path / "L"
    link.symlink_to(a, target_is_directory=True)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    for stale in (tmp_path / f".L.staging.{dead.pid}.abc", tmp_path / f".A.staging.{dead.pid}.abc"):
        stale.mkdir()
        (stale / "x").write_text("half")
    _write(link, {"a.txt": "1"})
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]


# ------------------------------------------------------------------------- item 14 (--out)
def test_out_with_a_300_character_name_is_an_input_error(tmp_path, capsys):
    assert main([*ANALYTIC, "--out", str(tmp_path / ("x" * 300))]) == 1
    line = err_line(capsys)
    assert "--out" in line and "bytes" in line
