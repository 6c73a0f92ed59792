"""Issue 19: ``batch --help`` lists every file the batch writes; ``cache info --verify`` has its
``bad`` column aligned and explains every kind."""

from __future__ import annotations

import numpy as np
import pytest

from optocell.cli import main


def test_batch_help_lists_its_files(capsys):
    with pytest.raises(SystemExit):
        main(["batch", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for name in ("contact_sheet.png", "curves/<cell_id>.csv", "selection_<condition>.csv", "cells.csv",
                 "conditions.csv", "batch.json", "parameters.png"):
        assert name in text, name


def test_cache_info_verify_columns_line_up(tmp_path, capsys, monkeypatch):
    from optocell import cache

    monkeypatch.setenv("OPTOCELL_CACHE_DIR", str(tmp_path / "c"))
    for kind in ("mesh", "ops", "adhq", "reduced"):
        cache.load_or_build(kind, ["t"], lambda: {"x": np.zeros(3)})
    assert main(["cache", "info", "--verify"]) == 0
    lines = capsys.readouterr().out.splitlines()
    head = next(ln for ln in lines if ln.startswith("kind"))
    rows = [ln for ln in lines if ln.split()[:1] and ln.split()[0] in ("mesh", "ops", "adhq", "reduced")]
    assert len(rows) == 4
    end = head.index("bad") + len("bad")
    for ln in rows:
        assert ln[end - 1] == "0" and ln[end:end + 2] == "  ", (head, ln)  # the count right-aligned under "bad"
    assert any("adhesive-region quadrature" in ln for ln in rows if ln.startswith("adhq"))
    assert any("assembled FE operators" in ln for ln in rows if ln.startswith("ops"))
