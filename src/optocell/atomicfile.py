"""Atomic file writes for the core: a temporary file next to the target, then one rename.

A reader (or a crash) sees either the old content or the new, never half a file. The workflow
layer builds on :func:`atomic_path`: text writers and folder locks (:mod:`optocell.io.atomic`),
JSON/CSV tables (:mod:`optocell.io.jsoncsv`), managed output folders (:mod:`optocell.io.outdir`).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import Iterator

__all__ = ["atomic_path", "umask"]


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success rename it onto ``path``.

    Use for writers that want a file name (matplotlib ``savefig``, meshio). The temporary
    file keeps the target's suffix so format detection by extension still works. On any
    error (disk full, a folder in the way) the temporary file is removed and ``path`` is
    untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    suffix = path.suffix if suffix is None else suffix
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".tmp{suffix}", dir=path.parent)
    os.close(fd)
    tmp = Path(tmp)
    os.chmod(tmp, 0o666 & ~umask())  # mkstemp creates 0600; give the usual permissions
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def umask() -> int:
    """The process's file-creation mask (read without changing it)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask
