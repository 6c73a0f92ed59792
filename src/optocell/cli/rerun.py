"""``optocell rerun RECORD.json``: run again the command that wrote a result record.

Every result record (fit.json, the summary.json of ``simulate`` and ``static``, batch.json,
sweep.json) holds the full command line (``command_line``) and the folder it ran in
(``working_directory``; relative paths are relative to it). ``rerun`` runs that command line
again, in that folder, and prints what the command prints: the same numbers, from the same
inputs. Before it runs, the SHA-256 of the data file and of a pattern file recorded in a
fit.json are compared with the files as they are now; a file that changed is reported (and
the run goes on: the rerun then shows what the change does).

``--out DIR`` writes the results to DIR instead of the recorded ``--out`` folder (which is
kept); ``--overwrite`` is passed on to the command.
"""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path

from ..errors import InputError
from . import options

__all__ = ["register", "recorded_command", "with_out", "changed_inputs", "run"]

log = logging.getLogger(__name__)


def register(sub) -> None:
    p = options.add_command(sub, "rerun", run, "run again the command recorded in a result file (fit.json, "
                            "summary.json, ...)", ("record", {"metavar": "RECORD.json",
                                                              "help": "fit.json, summary.json, batch.json or sweep.json"}),
                            __doc__)
    p.set_defaults(out_is_file=True)  # the rerun command claims its own --out folder


def recorded_command(path) -> tuple:
    """``(argv without "optocell", working directory or None)`` of a result record."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"record: {str(p)!r} not found") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"record: {str(p)!r} is not a JSON result record ({exc})") from None
    line = doc.get("command_line") if isinstance(doc, dict) else None
    if not line or not isinstance(line, list) or line[0] != "optocell" or len(line) < 2:
        raise InputError(f"record: {str(p)!r} records no command line (command_line); it was written by a library "
                         "call or an optocell older than 0.2, which did not record it")
    return [str(a) for a in line[1:]], doc.get("working_directory"), doc


def with_out(argv: list, out) -> list:
    """``argv`` with its ``--out`` value replaced by ``out`` (appended when it has none)."""
    argv = list(argv)
    for i, a in enumerate(argv):
        if a == "--out" and i + 1 < len(argv):
            argv[i + 1] = str(out)
            return argv
        if a.startswith("--out="):
            argv[i] = f"--out={out}"
            return argv
    return argv + ["--out", str(out)]


def changed_inputs(doc: dict, cwd) -> list:
    """Lines naming the recorded input files whose content changed (sha256) or that are gone."""
    import hashlib

    out = []
    files = []
    data = doc.get("data") if isinstance(doc.get("data"), dict) else {}
    if data.get("file") and data.get("sha256"):
        files.append(("data", data["file"], data["sha256"]))
    for k in ("pattern_file", "pattern_image", "outline_image", "actin"):
        if doc.get(k) and doc.get(f"{k}_sha256"):
            files.append((k, doc[k], doc[f"{k}_sha256"]))
    for what, name, digest in files:
        f = Path(name) if cwd is None or Path(name).is_absolute() else Path(cwd) / name
        if not f.is_file():
            out.append(f"{what} file {name!r} is gone")
        elif hashlib.sha256(f.read_bytes()).hexdigest() != digest:
            out.append(f"{what} file {name!r} changed since the record was written (sha256 differs)")
    return out


def run(args) -> int:
    from . import _main, _subcommand_of

    argv, cwd, doc = recorded_command(args.record)
    if args.out is not None:
        argv = with_out(argv, Path(args.out).resolve())
    if args.overwrite and "--overwrite" not in argv:
        argv.append("--overwrite")
    if cwd is not None and not Path(cwd).is_dir():
        raise InputError(f"record: the recorded working directory {cwd!r} does not exist here")
    for line in changed_inputs(doc, cwd):
        log.warning("rerun: %s", line)
    here = os.getcwd()
    log.info("rerun: optocell %s (in %s)", " ".join(argv), cwd or here)
    from ..io.provenance import set_command_line

    set_command_line(argv)  # the rerun's records hold the command that ran (rerunnable in turn)
    try:
        if cwd is not None:
            os.chdir(cwd)
        return _main(argv, _subcommand_of(argv))
    finally:
        os.chdir(here)
