"""Every script in examples/ runs (examples are also tests), on small settings where supported."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.py"))


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.stem)
def test_example_runs(script, tmp_path):
    text = script.read_text()
    args = []
    if 'add_argument("--out"' in text:
        args += ["--out", str(tmp_path / "out")]
    elif "[OUT_DIR]" in text:
        args += [str(tmp_path / "out")]
    if 'add_argument("--mesh-size"' in text:
        args += ["--mesh-size", "1.5"]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    p = subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True, cwd=tmp_path, env=env, timeout=600)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-4000:]
