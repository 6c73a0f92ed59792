"""Command-line interface: ``optocell <subcommand> ...``.

Each subcommand lives in its own module exposing ``register(subparsers)``; the handler it
sets (``func``) builds its specs from the option table (:mod:`optocell.specs`, via
:mod:`.options`), calls the library, and prints. Library and spec errors name the spec field
(``area: ...``); :func:`main` prints them with the command's flag (``--area: ...``). Exit codes: 0 success,
1 bad input or configuration (:class:`optocell.InputError`, one line, no traceback),
2 runtime error.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys

from ..errors import InputError

__all__ = ["SUBCOMMANDS", "build_parser", "main", "QUICK_EXIT", "Terminated"]

#: subcommand modules, in the order ``--help`` lists them
SUBCOMMANDS = [
    "demo",
    "analytic",
    "static",
    "simulate",
    "config",
    "fit",
    "analyze",
    "batch",
    "sweep",
    "pattern",
    "map",
    "cache",
    "reproduce",
    "rerun",
]


class _Parser(argparse.ArgumentParser):
    """argparse that reports bad options as one line with exit status 1, and reads every
    negative number as a value (``--t-start -1e9``, ``-.5``, ``-inf``; argparse's own pattern
    takes ``-1e9`` for an option)."""

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        import re

        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^-inf(inity)?$", re.I)

    def error(self, message):  # noqa: D401
        self.exit(1, f"optocell: error: {message}{self._did_you_mean(message)}\n")

    def _did_you_mean(self, message: str) -> str:
        """`` (did you mean --pa-time?)`` for the first unknown flag of an "unrecognized
        arguments" message: the closest flag of this parser and its subcommands (difflib)."""
        import difflib

        prefix = "unrecognized arguments: "
        if not message.startswith(prefix):
            return ""
        flag = next((w.split("=", 1)[0] for w in message[len(prefix):].split() if w.startswith("--")), None)
        best = difflib.get_close_matches(flag, sorted(_flags(self)), n=1, cutoff=0.6) if flag else []
        return f" (did you mean {best[0]}?)" if best else ""


def _flags(parser) -> set:
    """Every long flag of ``parser`` and of its subcommands' parsers."""
    out = {s for s in parser._option_string_actions if s.startswith("--")}
    for action in parser._actions:
        for sub in (getattr(action, "choices", None) or {}).values() if isinstance(action, argparse._SubParsersAction) \
                else ():
            out |= _flags(sub)
    return out


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The ``optocell`` parser; with ``only`` (a subcommand name) just that subcommand is
    registered (a command run imports one subcommand module, not all eleven)."""
    from .. import __version__

    parser = _Parser(prog="optocell", description="Active contractile layer on an elastic foundation (Andersen et al. 2023).")
    parser.add_argument("--version", action="version", version=f"optocell {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="log more (-v info, -vv debug)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in [only] if only in SUBCOMMANDS else SUBCOMMANDS:
        try:
            mod = importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as exc:  # a subcommand module not present in this build
            if exc.name == f"{__name__}.{name}":
                continue
            raise
        mod.register(sub)
    return parser


def _subcommand_of(argv) -> str | None:
    """The first word of ``argv`` that is not an option (the subcommand, if the line has one)."""
    return next((a for a in argv if not a.startswith("-")), None)


def main(argv=None) -> int:
    """Run one command line (``sys.argv[1:]`` when ``argv`` is None); returns the exit status.

    Only a real command line (``argv`` None: the ``optocell`` script, ``python -m optocell``)
    may draw its figures in a forked process (:mod:`.figures`); calls with an explicit
    ``argv`` (scripts, tests) draw in-process.
    """
    from . import figures

    real = argv is None
    argv = sys.argv[1:] if real else list(argv)
    if real:  # a command line (not a library import) may skip scipy's docstring rewriting (start-up time)
        from .. import scipy_import

        scipy_import.LIGHT_DOCS = True
    from ..io.provenance import set_command_line

    set_command_line(argv)  # every result file records the command line that wrote it
    figures.allow_fork(real)
    command = _subcommand_of(argv)
    if real:
        figures.prestart(argv, command)
    code = _main(argv, command)
    if real:
        figures.finish(code)  # a command line whose figures all came from the cache: no fork next time
    if real and command in QUICK_EXIT:
        _quick_exit(code)
    return code


#: commands whose command line ends with os._exit once everything is written and flushed
QUICK_EXIT = ("analytic", "static", "simulate", "fit", "pattern", "init", "validate-config", "cache")


def _quick_exit(code: int) -> None:
    """End the process now: flush stdout, stderr and the log handlers, then ``os._exit``.

    Python's teardown of a process that imported scipy and matplotlib (~1000 modules freed one
    by one) takes 0.05-0.2 s on this project's 2-core machine and does nothing a finished
    command needs: every output file is already closed and renamed into place, the output
    lock released, the figure process reaped. Only the commands above do this; batch, sweep,
    demo and analyze (thread pools, Dask clusters, temporary folders) exit normally.
    """
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    logging.shutdown()
    os._exit(code)


def _main(argv: list, command) -> int:
    parser = build_parser(only=command)
    args = parser.parse_args(argv)
    args.argv = list(argv)  # the command line, recorded by commands that write result files
    level = logging.WARNING - 10 * min(args.verbose, 2)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    if not getattr(args, "func", None):
        parser.print_help()
        return 1
    if not args.verbose:  # floating-point warnings: every result is checked to be finite instead
        import warnings

        warnings.filterwarnings("ignore", message=r"(overflow|invalid value|divide by zero|underflow) encountered",
                                category=RuntimeWarning)
    from .options import log_fields_as_flags, table_command

    log_fields_as_flags(table_command(args))  # library log lines name fields, the CLI shows flags
    previous = _catch_sigterm()
    _show_progress(args)
    try:
        return _run_command(args)
    finally:
        from ..io.atomic import release_all_outputs
        from ..resources import set_progress

        _restore_sigterm(previous)
        set_progress(None)
        release_all_outputs()
        log_fields_as_flags(None)


def _run_command(args) -> int:
    """Run the parsed command: its exit status, every error as one line (1: input, 2: runtime)."""
    from .options import table_command

    try:
        from ..resources import allow_large
        from ..specs.conflicts import check_conflicts

        check_conflicts(args)  # contradicting or ignored options: refused before anything runs
        _claim_out(args)
        with allow_large(bool(getattr(args, "force", False))):
            return int(args.func(args) or 0)
    except InputError as exc:
        from ..specs.spec import cli_message

        for line in cli_message(str(exc), table_command(args)).splitlines():
            print(f"optocell {args.command}: error: {line}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # e.g. `optocell ... --json | head`
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return 0
    except OverflowError as exc:  # an input so large that a closed form overflows: an input error
        print(f"optocell {args.command}: error: an input is too large for the model to compute ({exc}); "
              "check the magnitudes and units of the options", file=sys.stderr)
        return 1
    except Terminated:
        print(f"optocell {args.command}: terminated (SIGTERM); nothing half-written was published", file=sys.stderr)
        return 128 + 15
    except KeyboardInterrupt:
        print("optocell: interrupted", file=sys.stderr)
        return 2
    except Exception as exc:  # runtime error: keep the traceback available with -v
        if args.verbose:
            raise
        print(f"optocell {args.command}: runtime error: {type(exc).__name__}: {exc} (rerun with -v for the traceback)", file=sys.stderr)
        return 2


def _show_progress(args) -> None:
    """Elapsed-time bars for long meshing on a terminal (not with --json, --no-progress, --quiet)."""
    from ..resources import set_progress

    quiet = any(getattr(args, k, False) for k in ("json", "no_progress", "quiet"))
    if not quiet and sys.stderr.isatty():
        from .common import ElapsedBar

        set_progress(ElapsedBar)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread: unwinds like Ctrl-C (worker pools stopped, staging
    folders removed, locks released), then exit status 143 with one line."""


def _on_sigterm(signum, frame):
    raise Terminated()


def _catch_sigterm():
    """Turn SIGTERM into :class:`Terminated` while a command runs (only if nobody else handles
    it); returns the previous handler (None: not installed)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None
    if signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        return None
    signal.signal(signal.SIGTERM, _on_sigterm)
    return signal.SIG_DFL


def _restore_sigterm(previous) -> None:
    if previous is not None:
        import signal

        signal.signal(signal.SIGTERM, previous)


def _claim_out(args) -> None:
    """Check and lock ``--out`` before any work (writable, not someone else's, not in use)."""
    if getattr(args, "out", None) is None or getattr(args, "out_is_file", False):
        return
    from ..io.outdir import claim_output

    claim_output(args.out, command=args.command, overwrite=bool(getattr(args, "overwrite", False)), field="--out")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
