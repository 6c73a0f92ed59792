"""``optocell init`` (annotated TOML template) and ``optocell validate-config FILE``."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from . import options


def register(sub):
    p = sub.add_parser("init", help="write an annotated TOML configuration template")
    p.add_argument("path", nargs="?", default="optocell.toml", help="file to write (default optocell.toml)")
    p.add_argument("--for", dest="for_command", choices=("simulate", "static"), default="simulate", help="which command the template is for")
    p.add_argument("--force", action="store_true", help="overwrite an existing file")
    p.set_defaults(func=run_init)
    q = sub.add_parser("validate-config", help="check a TOML configuration without running it (exit 1 if invalid)")
    q.add_argument("path", help="TOML file")
    q.add_argument("--for", dest="for_command", choices=("simulate", "static"), default=None, help="command the file is for (default: its table)")
    q.set_defaults(func=run_validate)


def run_init(args) -> int:
    from ..io.atomic import write_text

    p = Path(args.path)
    if p.exists() and not args.force:
        raise InputError(f"path: {p} exists (use --force to overwrite)")
    write_text(p, options.template(args.for_command))
    print(f"wrote {p}")
    return 0


def run_validate(args) -> int:
    import tomllib

    cmd = args.for_command
    if cmd is None:
        try:
            data = tomllib.loads(Path(args.path).read_text(encoding="utf-8"))
            cmd = "static" if "static" in data and "simulate" not in data else "simulate"
        except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError):
            cmd = "simulate"
    cfg = options.read_config(args.path, cmd)
    preset = cfg.pop("preset", None)
    if preset:
        from ..fit import presets

        presets.get(preset)
    # build the objects (patterns, profiles, protocol) to catch range errors, without meshing
    values = {o.dest: o.default for o in options.OPTIONS if cmd in o.commands}
    values.update(cfg)
    from ..io.build import build_model, build_pattern, build_profile

    build_model(values)
    build_pattern(values)
    if cmd == "simulate":
        from ..timecourse import Protocol

        Protocol(values["sigma_back"], build_profile(values), values["model"], values["t_start"], values["t_end"], values["dt"], values["run_in"])
    print(f"{args.path}: valid [{cmd}] configuration ({len(cfg)} keys set)")
    return 0
