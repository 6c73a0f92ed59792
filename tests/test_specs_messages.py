"""Library errors name the spec field (advice names fields in backticks); the command line
shows every field as its flag (issue 10: "errors naming the spec field, the CLI adds the --")."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from optocell.cli import main
from optocell.errors import InputError
from optocell.specs import cli_message

SRC = Path(__file__).resolve().parents[1] / "src" / "optocell"
_FLAG = re.compile(r"(?:^|[\s(/'\"])--[a-z]")
#: library modules whose InputError/log texts still name a flag, with the reason (none may be added)
_STILL_FLAGS: dict = {}


_LOG = ("debug", "info", "warning", "error", "exception", "critical")


def _flag_texts(path: Path) -> list:
    """The strings of ``InputError(...)`` and ``log.*(...)`` calls that name a flag."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        f = node.func if isinstance(node, ast.Call) else None
        is_log = isinstance(f, ast.Attribute) and getattr(f.value, "id", None) == "log" and f.attr in _LOG
        if f is not None and (getattr(f, "id", None) == "InputError" or is_log):
            out += [n.value for a in node.args for n in ast.walk(a)
                    if isinstance(n, ast.Constant) and isinstance(n.value, str) and _FLAG.search(n.value)]
    return out


def test_library_messages_name_fields_not_flags():
    found = {}
    for f in sorted(SRC.rglob("*.py")):
        rel = f.relative_to(SRC).as_posix()
        if rel.startswith("cli/"):  # the command line may name its flags
            continue
        texts = _flag_texts(f)
        if texts:
            found[rel] = texts
    assert set(found) <= set(_STILL_FLAGS), found


def test_field_and_references_become_flags():
    msg = "mesh_size: a mesh of ~2e+07 triangles needs ~40 GB (estimate); use a larger `mesh_size`, or pass `force`"
    assert InputError(msg).field == "mesh_size"
    # the leading field as every row error shows it ("--mesh-size (mesh_size)"), advice as bare flags
    assert cli_message(msg, "static") == ("--mesh-size (mesh_size): a mesh of ~2e+07 triangles needs ~40 GB "
                                          "(estimate); use a larger --mesh-size, or pass --force")
    # a command without the option (sweep: a run table) still names the row's flag, as before
    assert cli_message("run 0 (a): use a larger `mesh_size`", "sweep") == "run 0 (a): use a larger --mesh-size"
    assert cli_message("x: see `no_such_field`", "static") == "x: see no_such_field"
    assert cli_message("columns: gives 3 name(s)", "fit") == "--columns: gives 3 name(s)"
    assert InputError("a\nb: c").field == ""


def test_read_options_errors_name_fields(tmp_path):
    from optocell.fit.columns import ReadOptions
    from optocell.fit.data import read_curve

    with pytest.raises(InputError, match=r"^frame_interval: ") as exc:
        ReadOptions(frame_interval_s=0)
    assert exc.value.field == "frame_interval"
    with pytest.raises(InputError, match=r"^time_unit: "):
        ReadOptions(time_unit="fortnight")
    q = tmp_path / "nohead.csv"
    q.write_text("0,1\n1,2\n2,3\n")
    with pytest.raises(InputError, match=r"give the names with `columns`, e.g. `columns` time_min"):
        read_curve(q, pa_time_s=0.5)
    with pytest.raises(InputError, match=r"^columns: gives 3 name"):
        read_curve(q, pa_time_s=0.5, options=ReadOptions(columns="a,b,c"))
    f = tmp_path / "frames.csv"
    f.write_text("frame,strain_energy_pJ\n" + "".join(f"{i},{1 + (i > 4)}\n" for i in range(10)))
    with pytest.raises(InputError, match=r"give `frame_interval` SECONDS"):
        read_curve(f, pa_time_s=5)


def test_cli_shows_the_flags(tmp_path, capsys):
    q = tmp_path / "nohead.csv"
    q.write_text("".join(f"{t},{1 + (t >= 5)}\n" for t in range(10)))
    assert main(["fit", str(q), "--lp", "4", "--no-plots"]) == 1
    err = capsys.readouterr().err.strip()
    assert "give the names with --columns, e.g. --columns time_min,strain_energy_J" in err and "`" not in err
    assert main(["fit", str(q), "--lp", "4", "--no-plots", "--columns", "a,b,c"]) == 1
    assert "error: --columns: gives 3 name(s)" in capsys.readouterr().err
    f = tmp_path / "frames.csv"
    f.write_text("frame,strain_energy_pJ\n" + "".join(f"{i},{1 + (i > 4)}\n" for i in range(10)))
    assert main(["fit", str(f), "--lp", "4", "--no-plots"]) == 1
    assert "give --frame-interval SECONDS" in capsys.readouterr().err
    c = tmp_path / "cells.csv"
    c.write_text("cell_id,time_s,strain_energy_pJ\nc,0,1\n")
    assert main(["batch", str(c), "--lp", "4", "--out", str(tmp_path / "b"), "--scheduler", "somewhere"]) == 1
    assert "error: --scheduler: must be 'local'" in capsys.readouterr().err


def test_engine_checks_name_fields():
    from optocell.batch.engine import check_scheduler, check_workers

    with pytest.raises(InputError, match=r"^scheduler: must be"):
        check_scheduler("somewhere")
    with pytest.raises(InputError, match=r"^workers: must be a whole number"):
        check_workers(0)


def test_log_lines_name_fields_the_cli_shows_flags(monkeypatch, caplog):
    import logging

    from optocell import mesh, patterns
    from optocell.resources import allow_large

    monkeypatch.setenv("OPTOCELL_MEMORY_LIMIT_GB", "0.001")
    with allow_large(), caplog.at_level(logging.WARNING):  # the library: the field
        mesh.build_mesh(patterns.disc(300.0), 2.0, lp_um=4.0)
    assert "going on (`force`)" in caplog.text
    caplog.clear()
    with caplog.at_level(logging.WARNING):  # the command line: the flag
        assert main(["static", "--area", "300", "--mesh-size", "2", "--lp", "4", "--force", "--json"]) == 0
    assert "going on (--force)" in caplog.text and "`" not in caplog.text
    caplog.clear()
    with allow_large(), caplog.at_level(logging.WARNING):  # after the command: the field again
        mesh.build_mesh(patterns.disc(301.0), 2.0, lp_um=4.0)
    assert "going on (`force`)" in caplog.text
