"""Checks of an input path before it is read: one :class:`~optocell.InputError` line.

Readers call :func:`check_readable` first, so a folder, a FIFO, a device, a missing file or one
that cannot be read (permissions) is named precisely instead of "file not found", a reader
blocking on a pipe, or a ``PermissionError`` runtime error (exit 2). :func:`read_bytes` reads a
checked file and turns any remaining ``OSError`` into the same kind of line.

Root ignores ``chmod 000``; the permission test uses :func:`os.access`, which tests and
non-root users see alike.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from .errors import InputError

__all__ = ["check_readable", "read_bytes"]


def check_readable(path, field: str, what: str = "file", folder: bool = False) -> Path:
    """Refuse ``path`` unless it is a readable regular file (``folder``: a readable folder)."""
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise InputError(f"{field}: {'folder' if folder else 'file'} not found: {p}") from None
    except OSError as exc:
        raise InputError(f"{field}: cannot read {p} ({exc.strerror or exc})") from None
    if folder:
        if not stat.S_ISDIR(st.st_mode):
            raise InputError(f"{field}: {p} is not a folder")
        if not os.access(p, os.R_OK | os.X_OK):
            raise InputError(f"{field}: cannot read the folder {p} (permission denied)")
        return p
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"{field}: {p} is a folder, not a {what}")
    if not stat.S_ISREG(st.st_mode):
        kind = ("a FIFO (named pipe)" if stat.S_ISFIFO(st.st_mode)
                else "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
                else "a socket" if stat.S_ISSOCK(st.st_mode) else "not a regular file")
        raise InputError(f"{field}: {p} is {kind}, not a {what}")
    if not os.access(p, os.R_OK):
        raise InputError(f"{field}: cannot read {p} (permission denied)")
    return p


def read_bytes(path, field: str, what: str = "file") -> bytes:
    """The bytes of a checked input file; an OSError while reading is an InputError."""
    p = check_readable(path, field, what)
    try:
        return p.read_bytes()
    except OSError as exc:
        raise InputError(f"{field}: cannot read {p} ({exc.strerror or exc})") from None
