"""``optocell init`` (annotated TOML template) and ``optocell validate-config FILE``."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

from ..errors import InputError
from . import options

__all__ = ["register", "run_init", "validate_file", "run_validate"]


def register(sub):
    options.add_command(sub, "init", run_init, "write an annotated TOML configuration template",
                        ("path", {"nargs": "?", "default": "optocell.toml", "help": "file to write (default optocell.toml)"}))
    options.add_command(sub, "validate-config", run_validate,
                        "check a TOML file (run config, sweep config or batch conditions map) without running it; "
                        "every problem is reported (exit 1 if invalid)", ("path", {"help": "TOML file"}))


def run_init(args) -> int:
    from ..io.atomic import write_text
    from ..specs.config import template

    args = options.checked(args)  # --for, --force: rows of the table

    p = Path(args.path)
    if p.is_dir():
        raise InputError(f"path: {p} is a folder; give the file to write, e.g. {p / 'optocell.toml'}")
    if p.exists() and not args.force:
        raise InputError(f"path: {p} exists (use --force to overwrite)")
    try:
        write_text(p, template(args.for_command))
    except OSError as exc:  # a folder that cannot be written: an input error (was exit 2, PermissionError)
        raise InputError(f"path: cannot write {p} ({exc.strerror or exc})") from None
    print(f"wrote {p}")
    return 0


def validate_file(path, command: Optional[str] = None) -> tuple[str, int]:
    """Check a TOML file as its command would → ``(kind, number of runs/keys/conditions)``:
    a sweep config by :mod:`optocell.batch.sweep`, a conditions map by
    :mod:`optocell.batch.conditions`, a run config by :mod:`optocell.specs.validate`.

    Raises :class:`InputError` (or :class:`~optocell.errors.InputErrors` with every problem found).
    """
    from ..specs.config import file_kind, read_toml

    data = read_toml(path, "config")
    kind = command or file_kind(data)
    if kind == "sweep":
        from ..batch.sweep import check_sweep_config

        return kind, len(check_sweep_config(data, collect=True))
    if kind == "conditions":
        from ..batch.conditions import check_conditions

        return kind, len(check_conditions(data, collect=True))
    from ..specs.validate import validate_run_config

    return kind, validate_run_config(data, path, kind)


def run_validate(args) -> int:
    args = options.checked(args)
    kind, n = validate_file(args.path, args.for_command)
    what = {"sweep": f"sweep configuration ({n} runs)", "conditions": f"conditions map ({n} conditions)"}
    print(f"{args.path}: valid {what.get(kind, f'[{kind}] configuration ({n} keys set)')}")
    return 0
