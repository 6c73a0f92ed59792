"""argparse side of the option table in :mod:`optocell.io.config`."""

from __future__ import annotations

import argparse

from ..io.config import BY_DEST, BY_KEY, OPTIONS, Opt, _type_word, from_config, read_config, resolve, template  # noqa: F401


def add_options(parser: argparse.ArgumentParser, command: str) -> None:
    """Add every option of ``command`` with default None (so explicit flags can be detected)."""
    g = parser.add_argument_group("model options")
    for o in OPTIONS:
        if command not in o.commands:
            continue
        if o.type is bool:
            g.add_argument(o.flag, dest=o.dest, action="store_const", const=True, default=None, help=o.help)
            continue
        kw = {"dest": o.dest, "default": None, "help": f"{o.help} (default: {o.default})"}
        kw["type"] = _argtype(o)
        if o.choices:
            kw["choices"] = o.choices
        g.add_argument(o.flag, **kw)


def _argtype(o: Opt):
    def parse(text):
        try:
            v = o.type(text)
        except (TypeError, ValueError):
            raise argparse.ArgumentTypeError(f"{o.flag} expects {_type_word(o)}, got {text!r}") from None
        if isinstance(v, float) and (v != v or v in (float("inf"), float("-inf"))):
            raise argparse.ArgumentTypeError(f"{o.flag} must be finite, got {text!r}")
        return v

    parse.__name__ = o.dest
    return parse


