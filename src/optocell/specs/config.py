"""TOML files of the spec layer: reading, ``[static]``/``[simulate]`` configs, templates.

:func:`file_kind` tells the three kinds of TOML file apart by their tables: a run config
(``[simulate]`` or ``[static]``, checked by :func:`optocell.specs.validate.validate_run_config`),
a sweep config (``[sweep]``, :mod:`optocell.batch.sweep`) and a batch conditions map
(``[conditions.NAME]``, :mod:`optocell.batch.conditions`); ``optocell validate-config`` runs
the checks of the command that reads each (the batch modules use this one, never the reverse).
"""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from . import table as T
from .check import check_values

__all__ = ["RUN_TABLES", "CLI_ONLY", "read_toml", "config_table", "check_config", "read_config", "file_kind",
           "template"]

RUN_TABLES = ("static", "simulate")
CLI_ONLY = T.CLI_ONLY


def read_toml(path, field: str) -> dict:
    """Parse a TOML file; a missing or malformed file is an :class:`InputError` naming ``field``."""
    import tomllib

    p = Path(path)
    if p.is_dir():
        raise InputError(f"{field}: {p} is a folder, expected a TOML file")
    if not p.is_file():
        raise InputError(f"{field}: {'not a regular file' if p.exists() else 'file not found'}: {p}")
    try:
        return tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"{field}: cannot read {p} ({exc.strerror or exc})") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{field}: not valid TOML in {p} ({str(exc).splitlines()[0]})") from None


def config_table(data: dict, path, command: str) -> dict:
    """The ``[command]`` table of a parsed run config (structure checked)."""
    extra = [k for k in data if not isinstance(data[k], dict)]
    if extra:
        raise InputError(f"config: {path}: keys must be inside a [{command}] table, found top-level {extra[0]!r}")
    for t in data:
        if t not in RUN_TABLES:
            raise InputError(f"config: {path}: unknown table [{t}] (expected [static] or [simulate])")
    return dict(data.get(command) or data.get("simulate") or data.get("static") or {})


def check_config(table: dict, command: str, source: str) -> dict:
    """Check a config table (keys with units, or short names) → ``{name: value}``; every bad
    key or value is reported (one line each)."""
    return check_values(table, command, where=f"{source}: ", noun="key", exclude=CLI_ONLY)


def read_config(path, command: str) -> dict:
    """Read and check a TOML config for ``command`` → ``{name: value}`` (``preset`` included)."""
    p = Path(path)
    table = config_table(read_toml(p, "config"), path, command)
    return check_config(table, command, f"config {p.name} [{command}]")


def file_kind(data: dict) -> str:
    """``"sweep"``, ``"conditions"``, ``"static"`` or ``"simulate"`` from a parsed TOML file."""
    if "sweep" in data or "runs" in data or "base" in data:
        return "sweep"
    if "conditions" in data:
        return "conditions"
    return "static" if "static" in data and "simulate" not in data else "simulate"


def template(command: str = "simulate") -> str:
    """An annotated TOML template with every option of ``command`` at its default."""
    lines = [
        "# optocell configuration (TOML). Units are part of every key.",
        "# Command-line flags override these values; --preset NAME sets paper values first.",
        "# Validate with: optocell validate-config FILE",
        "",
        f"[{command}]",
    ]
    for o in T.options_for(command):
        if o.spec is None or o.name in CLI_ONLY:
            continue
        d = o.default_for(command)
        rng = f" ({' | '.join(o.choices)})" if o.choices else (f" {o.allowed}" if isinstance(o.allowed, str) else "")
        if d is None:
            lines.append(f"# {o.key} =   # {o.help}{rng}")
            continue
        if isinstance(d, bool):
            val = "true" if d else "false"
        elif isinstance(d, str):
            val = f'"{d}"'
        else:
            val = repr(d)
        lines.append(f"{o.key} = {val}   # {o.help}{rng}")
    return "\n".join(lines) + "\n"
