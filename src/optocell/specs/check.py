"""Checking ``{name or key: value}`` tables against the rows of a command (configs, sweep
runs, batch conditions): every bad key or value is reported, each naming where it stands.

The lowest module of the spec layer after :mod:`.table`: :mod:`.config` (TOML files),
:mod:`.spec` (the specs) and the batch/sweep tables use it; it uses only the table.
"""

from __future__ import annotations

from typing import Mapping

from ..errors import InputError, InputErrors
from . import table as T

__all__ = ["check_values", "suggest", "relabel", "raise_all"]


def check_values(values: Mapping, command: str, where: str = "", noun: str = "option",
                 exclude: tuple = ()) -> dict:
    """Check ``{name or key: value}`` against the rows of ``command`` → ``{name: value}``.

    ``exclude``: names not allowed here. Unknown names and bad values raise one :class:`~optocell.errors.InputError` per problem
    (all at once: :class:`~optocell.errors.InputErrors`), named ``where + key``.

    Examples
    --------
    >>> check_values({"area_um2": 500, "lp": "series"}, "simulate")
    {'area': 500.0, 'lp': 'series'}
    """
    out, errors = {}, []
    for k, v in values.items():
        o = T.lookup(k, command) if (k in T.BY_NAME or k in T.BY_KEY) else None
        if o is None or o.name in exclude:
            errors.append(InputError(f"{where}{k}: unknown {noun} {k!r}{suggest(k, command, exclude)}"))
            continue
        if o.name in out:
            errors.append(InputError(f"{where}{k}: given twice (also as {o.name})"))
            continue
        try:
            out[o.name] = o.check(v)
        except InputError as exc:
            errors.append(InputError(relabel(str(exc), f"{where}{k}")) if where or k != o.name else exc)
    raise_all(errors)
    return out


def suggest(key, command: str, exclude: tuple = ()) -> str:
    """One suggestion for an unknown ``key`` (the closest key or name of ``command``'s rows,
    difflib): ``" (did you mean 'pattern'?)"``, else a pointer to where the keys are listed."""
    import difflib

    rows = [o for o in T.options_for(command) if o.name not in exclude]
    words = {o.key: o.key for o in rows} | {o.name: o.key for o in rows}
    best = difflib.get_close_matches(str(key), list(words), n=1, cutoff=0.6)
    if best:
        return f" (did you mean {words[best[0]]!r}?)"
    return f" (optocell init --for {command} lists the keys)" if command in ("simulate", "static") else ""


def relabel(message: str, label: str) -> str:
    """Replace the leading ``field:`` of an error message by ``label:``."""
    _, sep, rest = message.partition(": ")
    return f"{label}: {rest}" if sep else f"{label}: {message}"


def raise_all(errors: list) -> None:
    """Raise nothing, the one error, or :class:`InputErrors` holding all of them."""
    if len(errors) == 1:
        raise errors[0]
    if errors:
        raise InputErrors(errors)
