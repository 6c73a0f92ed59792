"""Issue 19 item 8: every command in README.md and docs/*.md runs as written.

Every ```bash block of README.md, then of docs/*.md (sorted), is split into commands
(continuation lines joined, ``&&`` chains split, comments dropped) and run in order in ONE
temporary folder holding the example files of ``examples/data/`` (so a later command sees
what an earlier one wrote, as a reader following the text would). ``optocell`` runs as
``python -m optocell`` of this interpreter; the whole set shares one cache folder.

Skipped, by the explicit rules of :data:`SKIP` only (each names why): set-up commands that
install (pip, venv) and commands that need a running Dask cluster. Every other command must
exit 0. New sections that other work adds are picked up by themselves; a command that needs
a new example file needs that file in ``examples/data/``.

Run alone: ``python -m pytest -q tests/test_docs_commands.py`` (marked ``slow``: it runs the
documented commands at their documented, full-size options; see the module's timing note in
the report of issue 19).
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "examples" / "data"

#: (regex on the command, reason): the only commands not run
SKIP = (
    (r"^(python3? -m venv|pip |\.venv/bin/pip |.*\bpip install\b)", "installs software (set-up)"),
    (r"^\.venv/bin/(python -m pytest|optocell demo)", "set-up of a fresh clone (runs the suite / demo there)"),
    (r"^dask ", "starts a Dask scheduler or worker"),
    (r"--scheduler tcp://", "needs a running Dask scheduler"),
)


def doc_files() -> list:
    return [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))


def bash_blocks(text: str) -> list:
    """The bodies of the ```bash fenced blocks of a Markdown text."""
    return re.findall(r"^```(?:bash|sh|shell|console)[ \t]*\n(.*?)^```", text, flags=re.S | re.M)


def commands(block: str) -> list:
    """Commands of a block: continuation lines joined, comments dropped, ``&&`` split."""
    joined = re.sub(r"\\\n\s*", " ", block)
    out = []
    for line in joined.splitlines():
        words = shlex.split(line, comments=True)
        cmd = []
        for w in words + ["&&"]:
            if w == "&&":
                if cmd:
                    out.append(cmd)
                cmd = []
            else:
                cmd.append(w)
    return out


def skip_reason(cmd: list):
    text = shlex.join(cmd)
    return next((why for rx, why in SKIP if re.search(rx, text)), None)


def all_commands() -> list:
    """``[(file name, command words), ...]`` in reading order."""
    return [(f.name, c) for f in doc_files() for b in bash_blocks(f.read_text(encoding="utf-8")) for c in commands(b)]


def test_the_parser_finds_every_block():
    text = "x\n```bash\noptocell a --b 1 \\\n  --c 2   # note\nx && optocell d\n```\n```python\nno\n```\n"
    assert [c for b in bash_blocks(text) for c in commands(b)] == [["optocell", "a", "--b", "1", "--c", "2"], ["x"],
                                                                   ["optocell", "d"]]
    cmds = all_commands()
    assert len(cmds) >= 30 and all(c for _, c in cmds)
    runnable = [c for _, c in cmds if skip_reason(c) is None]
    assert runnable and all(c[0] == "optocell" for c in runnable), [c for c in runnable if c[0] != "optocell"]


@pytest.mark.slow
def test_every_documented_command_runs(tmp_path):
    for f in DATA.iterdir():
        if f.is_file() and f.suffix != ".py":
            shutil.copy(f, tmp_path / f.name)
    # commands written from the clone's root (``examples/data/pytfm_example/01``) find them too
    shutil.copytree(DATA, tmp_path / "examples" / "data", ignore=shutil.ignore_patterns("*.py", "__pycache__"))
    env = {**os.environ, "OPTOCELL_CACHE_DIR": str(tmp_path / ".cache"), "MPLBACKEND": "Agg",
           "PYTHONPATH": str(ROOT / "src") + os.pathsep + os.environ.get("PYTHONPATH", "")}
    import time

    failures, ran = [], 0
    for name, cmd in all_commands():
        if skip_reason(cmd) is not None:
            continue
        t0 = time.perf_counter()
        p = subprocess.run([sys.executable, "-m", "optocell", *cmd[1:]], cwd=tmp_path, env=env, capture_output=True,
                           text=True, timeout=600)
        print(f"{time.perf_counter() - t0:7.1f} s  exit {p.returncode}  {name}: {shlex.join(cmd)[:110]}")
        ran += 1
        if p.returncode != 0:
            failures.append(f"{name}: {shlex.join(cmd)} -> exit {p.returncode}: {p.stderr.strip()[-400:]}")
    assert ran >= 20 and not failures, "\n".join(failures)


def test_formats_read_curve_example_runs(monkeypatch):
    """docs/formats.md §10: the lines reading a lab file as fit reads it, on examples/data/cells.csv."""
    text = (ROOT / "docs" / "formats.md").read_text(encoding="utf-8")
    block = next(b for b in re.findall(r"^```python[ \t]*\n(.*?)^```", text, flags=re.S | re.M) if "read_curve(" in b)
    code = block[block.index("from optocell.fit.data import read_curve"):]
    monkeypatch.chdir(DATA)
    scope: dict = {}
    exec(compile(code, "docs/formats.md", "exec"), scope)  # noqa: S102 (the documented snippet, as written)
    curve = scope["curve"]
    assert curve.pa_time_s == 1200.0 and curve.time_s[0] == 0.0 and curve.time_s[-1] == 3600.0
    assert 0.2 < float(curve.strain_energy_pJ[0]) < 0.5  # joules converted to pJ
