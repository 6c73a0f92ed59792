"""Unreadable inputs, batch conditions checked up front and precise messages (issue 20 items
14, 15 and 19): each is one line naming the option, exit 1, nothing written.

Tests run as root in CI, where chmod 000 does not stop reading: the permission paths are
taken by making ``os.access`` answer "no" (what a normal user sees) and, where a reader opens
the file, by making the read raise PermissionError; the chmod test itself runs only as non-root.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import pytest

from optocell import InputError
from optocell.cli import main

FIT = ["--area", "500", "--mesh-size", "4", "--model", "elastic", "--profile", "rectangular", "--no-plots"]


def one_line(capsys, *words):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    for w in words:
        assert w in err[0], err
    assert "Traceback" not in err[0] and "runtime error" not in err[0] and "PermissionError" not in err[0]
    return err[0]


def _curve(path):
    t = [10.0 * i - 100 for i in range(40)]
    path.write_text("time_s,strain_energy_pJ\n" + "".join(
        f"{a},{0.3 + (0.2 * math.exp(-a / 100) if a > 0 else 0)!r}\n" for a in t))
    return path


def _cells(path, conditions=("ctrl", "hz")):
    rows = ["condition,cell_id,time_s,strain_energy_pJ"]
    for cond in conditions:
        for cell in ("a", "b"):
            for i in range(40):
                a = 10.0 * i - 100
                rows.append(f"{cond},{cell},{a},{0.3 + (0.2 * math.exp(-a / 100) if a > 0 else 0)!r}")
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.fixture
def no_read_access(monkeypatch):
    """What chmod 000 means for a normal user: os.access says no, reading raises."""
    real_access = os.access
    locked = set()

    def access(p, mode, *a, **k):
        if str(p) in locked:
            return False
        return real_access(p, mode, *a, **k)

    monkeypatch.setattr(os, "access", access)
    return locked


# ------------------------------------------------------------------------- item 14
def test_fit_on_an_unreadable_csv_is_an_input_error(tmp_path, capsys, no_read_access):
    c = _curve(tmp_path / "c.csv")
    no_read_access.add(str(c))
    assert main(["fit", str(c), "--lp", "3", *FIT]) == 1
    one_line(capsys, "c.csv", "permission denied")


def test_a_read_that_fails_is_an_input_error(tmp_path, monkeypatch):
    from optocell.fit.table import read_raw_table as read_table

    c = _curve(tmp_path / "c.csv")

    def denied(self):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(Path, "read_bytes", denied)
    with pytest.raises(InputError, match=r"cannot read the file \(Permission denied\)"):
        read_table(c)


def test_batch_on_an_unreadable_csv_or_folder(tmp_path, capsys, no_read_access):
    cells = _cells(tmp_path / "cells.csv")
    no_read_access.add(str(cells))
    assert main(["batch", str(cells), "--lp", "3", *FIT, "--out", str(tmp_path / "o")]) == 1
    one_line(capsys, "permission denied")
    folder = tmp_path / "cellsdir"
    folder.mkdir()
    _curve(folder / "a.csv")
    no_read_access.add(str(folder))
    assert main(["batch", str(folder), "--lp", "3", *FIT, "--out", str(tmp_path / "o2")]) == 1
    line = one_line(capsys, "cannot read the folder", "permission denied")
    assert "no *.csv files" not in line
    assert not (tmp_path / "o").exists() and not (tmp_path / "o2").exists()


def test_fit_decay_on_an_unreadable_file(tmp_path, capsys, no_read_access):
    c = _curve(tmp_path / "c.csv")
    d = tmp_path / "decay.csv"
    d.write_text("distance_um,displacement_um\n0,1\n1,0.8\n2,0.6\n3,0.45\n4,0.35\n")
    no_read_access.add(str(d))
    assert main(["fit", str(c), "--decay", str(d), *FIT]) == 1
    one_line(capsys, "permission denied")


def test_init_into_a_folder_that_cannot_be_written(tmp_path, capsys, monkeypatch):
    from optocell.io import atomic

    def denied(*a, **k):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(atomic, "write_text", denied)
    assert main(["init", str(tmp_path / "ro" / "optocell.toml")]) == 1
    one_line(capsys, "cannot write", "Permission denied")


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads chmod-000 files")
def test_chmod_000_for_real(tmp_path, capsys):  # pragma: no cover - runs as a normal user
    c = _curve(tmp_path / "c.csv")
    c.chmod(0)
    assert main(["fit", str(c), "--lp", "3", *FIT]) == 1
    one_line(capsys, "permission denied")


# ------------------------------------------------------------------------- item 15
@pytest.mark.parametrize("table, words", [
    ('[conditions.hz]\npattern = "hazard"\narea = 100\n', ["conditions.hz.area", "too small for hazard arms"]),
    ('[conditions.hz]\npattern_file = "/etc"\n', ["conditions.hz.pattern_file", "is a folder"]),
])
def test_batch_conditions_are_checked_before_any_cell_runs(tmp_path, capsys, table, words):
    cells = _cells(tmp_path / "cells.csv")
    (tmp_path / "c.toml").write_text(table)
    out = tmp_path / "o"
    assert main(["batch", str(cells), "--conditions", str(tmp_path / "c.toml"), "--lp", "3", *FIT,
                 "--workers", "1", "--out", str(out)]) == 1
    one_line(capsys, *words)
    assert not out.exists()  # refused before the output folder was made: no cell ran (was: exit 0, cells failed)


# ------------------------------------------------------------------------- item 19
def test_top_level_key_of_a_conditions_map_is_not_blamed_on_area(tmp_path, capsys):
    cells = _cells(tmp_path / "cells.csv")
    (tmp_path / "c.toml").write_text("area = 3\n[conditions.hz]\narea = 600\n")
    assert main(["batch", str(cells), "--conditions", str(tmp_path / "c.toml"), "--lp", "3", *FIT,
                 "--out", str(tmp_path / "o")]) == 1
    line = one_line(capsys, "--conditions: unknown top-level key 'area'")
    assert "--area:" not in line


def test_hazard_too_small_for_its_arms_names_area(capsys):
    assert main(["static", "--pattern", "hazard", "--area", "100", "--json"]) == 1
    line = one_line(capsys, "--area: 100 µm²", "too small for hazard arms", "176.7")
    assert "zero area" not in line


def test_negative_numbers_in_exponent_form_are_values(capsys):
    assert main(["analytic", "--sigma-back", "-2.5e0", "--json"]) == 0
    capsys.readouterr()
    assert main(["simulate", "--t-start", "-1e9", "--mesh-size", "4", "--no-plots", "--json"]) == 1
    line = one_line(capsys)
    assert "expected one argument" not in line


def test_complex_tiff_is_refused_in_one_line(tmp_path, capsys):
    import numpy as np
    import tifffile

    f = tmp_path / "cx.tif"
    tifffile.imwrite(f, (np.ones((32, 32)) + 1j * np.ones((32, 32))).astype(np.complex64))
    assert main(["analyze", "actin", str(f), "--json"]) == 1
    one_line(capsys, "complex pixels")
