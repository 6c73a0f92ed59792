"""Atomic files and output-folder locks.

Files: :func:`write_text` / :func:`write_bytes` write to a temporary file next to the target and
rename it (:func:`optocell.atomicfile.atomic_path`): a reader (or a crash) sees either the old
content or the new, never half a file.

Locks: :func:`lock_output` takes ``flock`` on ``.DIR.optocell-lock`` next to an output folder
DIR for the run (released by the kernel if the process dies; a second run into the same DIR is
refused); claims are counted within a process and released by :func:`release_output` /
:func:`release_all_outputs`. Folder names are resolved by :func:`resolve_output` (symlinks
followed, so the lock is on the real folder). The managed output folders built on these are in
:mod:`optocell.io.outdir`, JSON and CSV formatting in :mod:`optocell.io.jsoncsv`.
"""

from __future__ import annotations

import os
from pathlib import Path

from ..atomicfile import atomic_path
from ..errors import InputError

__all__ = ["write_text", "write_bytes", "given_path", "resolve_output", "lock_output", "is_locked",
           "release_output", "release_all_outputs"]


# --------------------------------------------------------------------------- files
def write_text(path: str | os.PathLike, text: str) -> Path:
    """Atomically write ``text`` (UTF-8) to ``path``."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Atomically write ``data`` to ``path``."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


# --------------------------------------------------------------------------- locks
class _Lock:
    def __init__(self, fd: int, path: Path):
        self.fd, self.path, self.count = fd, path, 1


#: locks held by this process, by resolved output folder
_LOCKS: dict = {}


def _lock_path(out: Path) -> Path:
    return out.parent / f".{out.name}.optocell-lock"


#: longest output folder name [bytes]: the lock and staging names beside it add ~40 of the 255
_NAME_MAX = 200


def given_path(out, field: str) -> Path:
    """``out`` made absolute, symlinks kept (where the user pointed)."""
    if out is None or str(out).strip() == "":
        raise InputError(f"{field}: empty folder name; give the folder to write into")
    return Path(os.path.abspath(os.path.expanduser(str(out))))


def resolve_output(out, field: str) -> Path:
    """The real folder ``out`` names: symlinks are followed (a link to a folder is written
    through, never replaced), so the lock and the staging folder are on the target."""
    given = given_path(out, field)
    path = Path(os.path.realpath(given))
    if len(path.name.encode()) > _NAME_MAX or any(len(p.encode()) > 255 for p in path.parts):
        raise InputError(f"{field}: the folder name {path.name[:40]!r}... is {len(path.name.encode())} bytes long; "
                         f"names of at most {_NAME_MAX} bytes are allowed (room for the lock and staging names)")
    return path

def lock_output(out: Path, field: str) -> None:
    import fcntl

    held = _LOCKS.get(out)
    if held is not None:
        held.count += 1
        return
    lp = _lock_path(out)
    for _ in range(20):
        fd = os.open(lp, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            other = ""
            try:
                other = os.pread(fd, 64, 0).decode("ascii", "replace").strip()
            except OSError:
                pass
            os.close(fd)
            raise InputError(f"{field}: {out} is in use by another optocell run{f' (pid {other})' if other else ''}; "
                             "wait for it to finish or choose another folder") from None
        try:  # the holder before us may have removed the file after we opened it: retry
            same = os.stat(lp).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            os.ftruncate(fd, 0)
            os.pwrite(fd, str(os.getpid()).encode(), 0)
            _LOCKS[out] = _Lock(fd, lp)
            return
        os.close(fd)
    raise InputError(f"{field}: could not lock {out}")  # pragma: no cover


def is_locked(out: Path) -> bool:
    """True if this process holds the lock of the resolved folder ``out``."""
    return out in _LOCKS


def release_output(out, field: str = "out") -> None:
    """Release one claim of ``out`` (the lock goes when the last claim is released)."""
    out = resolve_output(out, field)
    held = _LOCKS.get(out)
    if held is None:
        return
    held.count -= 1
    if held.count <= 0:
        _unlock(out, held)


def _unlock(out: Path, held: _Lock) -> None:
    _LOCKS.pop(out, None)
    try:
        if os.stat(held.path).st_ino == os.fstat(held.fd).st_ino:
            os.unlink(held.path)  # unlink while holding the lock (waiters re-check the inode)
    except OSError:
        pass
    os.close(held.fd)


def release_all_outputs() -> None:
    """Release every output folder this process holds (called when a command ends)."""
    for out, held in list(_LOCKS.items()):
        _unlock(out, held)

