"""argparse side of the option table (:mod:`optocell.specs.table`).

:func:`add_options` declares every row of a command as a flag (default ``None``, so that the
flags given explicitly can be told apart); :func:`run_spec` turns the parsed namespace into
a :class:`~optocell.specs.RunSpec` (values converted and checked by their rows).
"""

from __future__ import annotations

import argparse
import logging
from typing import Optional

from ..specs import table as T
from ..specs.spec import RunSpec

__all__ = ["add_options", "add_command", "log_fields_as_flags", "table_command", "checked", "run_spec"]

_GROUPS = {"geometry": "geometry", "model": "mechanics", "protocol": "time course", "fit": "fit",
           "output": "output", "engine": "engine", "analysis": "analysis", "command": "command",
           None: "parameter set"}


def add_options(parser: argparse.ArgumentParser, command: str) -> None:
    """Add every option of ``command`` to ``parser``, grouped by spec."""
    groups = {}
    for o in T.options_for(command):
        title = _GROUPS[o.spec]
        g = groups.get(title)
        if g is None:
            g = groups[title] = parser.add_argument_group(f"{title} options")
        d = o.default_for(command)
        if o.type == "bool":
            g.add_argument(o.flag, *o.aliases, dest=o.name, action="store_const", const=True, default=None, help=o.help)
            continue
        shown = f" (default: {d})" if d is not None else ""
        rng = f" {o.allowed}" if isinstance(o.allowed, str) and o.allowed != "(-inf, inf)" else ""
        choices = f" {{{', '.join(o.choices)}}}" if o.choices else ""
        more = {"action": "append"} if o.type == "list" else {}  # a repeatable flag
        g.add_argument(o.flag, *o.aliases, dest=o.name, default=None, metavar=o.name.upper(), required=command in o.required,
                       help=f"{o.help}{choices}{rng}{shown}", **more)


def add_command(sub, name: str, run, help: str, subject: Optional[tuple] = None, doc: Optional[str] = None,
                table: Optional[str] = None):
    """Register subcommand ``name``: its rows of the table as flags, ``run`` as handler.

    ``subject``: the positional argument as ``(name, {argparse keywords})``; ``doc``: the
    module docstring shown by ``--help`` (verbatim); ``table``: the command's name in the
    ``commands`` column when it differs from ``name`` (``analyze decay`` for ``decay``).
    """
    kw = {"description": doc, "formatter_class": argparse.RawDescriptionHelpFormatter} if doc else {}
    p = sub.add_parser(name, help=help, **kw)
    if subject is not None:
        p.add_argument(subject[0], **subject[1])
    add_options(p, table or name)
    p.set_defaults(func=run, table_command=table or name)
    return p


class _FieldsAsFlags(logging.Filter):
    """Shows the fields a library log line names in backticks as the command's flags."""

    command: Optional[str] = None

    def filter(self, record: logging.LogRecord) -> bool:
        msg = record.getMessage()
        if "`" in msg and self.command:
            from ..specs.spec import cli_fields

            record.msg, record.args = cli_fields(msg, self.command), None
        return True


_LOG_FILTER = _FieldsAsFlags()


def log_fields_as_flags(command: Optional[str]) -> None:
    """Library log lines name fields (```force```); on the command line they name its flags."""
    _LOG_FILTER.command = command
    for h in logging.getLogger().handlers:
        if _LOG_FILTER not in h.filters:
            h.addFilter(_LOG_FILTER)


def table_command(args) -> Optional[str]:
    """The table name of the command ``args`` were parsed for (``analyze decay``), else the
    top-level command."""
    return getattr(args, "table_command", None) or getattr(args, "command", None)


def checked(args, command: Optional[str] = None) -> argparse.Namespace:
    """A copy of ``args`` whose options hold their checked values (given, else the command's
    default): for commands that need no :class:`~optocell.specs.RunSpec` (``analyze``)."""
    from ..specs.spec import given_values

    command = command or table_command(args)
    given = given_values(args, command)
    ns = argparse.Namespace(**vars(args))
    for o in T.options_for(command):
        setattr(ns, o.name, given.get(o.name, o.default_for(command)))
    return ns


def run_spec(args, command: str) -> RunSpec:
    """The :class:`~optocell.specs.RunSpec` of parsed arguments (defaults < preset < config < flags)."""
    from ..specs.conflicts import check_resolved

    run = RunSpec.from_args(args, command)
    check_resolved(run)  # options the resolved run would not use: refused, one line
    return run
