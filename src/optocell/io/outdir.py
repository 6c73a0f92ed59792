"""Managed output folders (``--out DIR``): claim, staging, manifest, publication, journal.

:func:`claim_output` checks DIR before any computation (a file, an empty name, a place that
cannot be written, a non-empty folder optocell did not write: one line naming ``--out``), locks
it for the run (:func:`optocell.io.atomic.lock_output`) and removes the ``.DIR.staging.PID.*``
folders of dead runs. :func:`staged_dir` collects a command's files in a staging folder next to
DIR and publishes them in one rename (``renameat2(RENAME_EXCHANGE)``): afterwards DIR holds
exactly what this run wrote, plus the manifest ``.optocell-manifest.json`` that lists them. A
run that fails leaves DIR as it was. Files in DIR that no manifest lists (someone else's) are
never removed: the run is refused unless ``overwrite`` (``--overwrite``), in which case they
(and empty folders) are kept as they are, and a staged file of the same name is refused
(:class:`InputError`), never written over. A folder holding an earlier run's output (a
manifest) is refused without ``overwrite``, naming the command that wrote it (``batch``
continues its own: a killed batch resumes).

Symlinks are followed: DIR is resolved first, so the lock, the staging folder and the rename
are on the real folder and a link to it stays a link. The working folder (``--out .``) or a
folder holding it cannot be swapped (the user's shell would be left in a deleted folder):
there the old manifest is first replaced by one saying ``complete: false``, the files are
renamed in under a journal and the new manifest is written last; a run killed in between is
rolled forward by the next run into DIR (:func:`clean_stale_staging`). ``OPTOCELL_FAULT``
(tests only) kills the process at a named step of the publication.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import fnmatch
import json
import logging
import os
import shutil
import tempfile
import time
from pathlib import Path
from typing import Iterable, Iterator, Optional

from ..atomicfile import umask
from ..errors import InputError
from .atomic import given_path, is_locked, lock_output, release_output, resolve_output
from .jsoncsv import write_json

__all__ = ["MANIFEST", "RESUMABLE", "ResumableDir", "resumable_dir", "claim_output", "staged_dir", "publish",
           "read_manifest", "write_manifest", "unknown_files", "is_output_folder", "clean_stale_staging"]

log = logging.getLogger(__name__)

#: the manifest of a managed output folder (lists every file the last run wrote)
MANIFEST = ".optocell-manifest.json"
MANIFEST_VERSION = 1


def _check_writable(out: Path, field: str) -> None:
    """Refuse ``out`` if it is a file, lies under a file, or its place cannot be written."""
    if out.exists() and not out.is_dir():
        raise InputError(f"{field}: {out} exists and is not a folder")
    anc = out.parent
    while not anc.exists():
        anc = anc.parent
    if not anc.is_dir():
        raise InputError(f"{field}: cannot create {out}: {anc} is a file, not a folder")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        probe = tempfile.mkdtemp(prefix=f".{out.name}.probe.", dir=out.parent)
        os.rmdir(probe)
        if out.is_dir() and not os.access(out, os.W_OK | os.X_OK):
            raise PermissionError(errno.EACCES, "permission denied")
    except OSError as exc:
        raise InputError(f"{field}: cannot write to {out} ({exc.strerror or exc})") from None


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def clean_stale_staging(out: Path) -> int:
    """Remove ``.NAME.staging.PID.*`` / ``.NAME.old.PID.*`` folders of runs that are dead."""
    n = 0
    for kind in ("staging", "old"):
        for d in out.parent.glob(f".{_glob_escape(out.name)}.{kind}.*"):
            parts = d.name[len(out.name) + 2:].split(".")
            try:
                pid = int(parts[1])
            except (IndexError, ValueError):
                # written by an older optocell without the pid: stale once an hour old
                try:
                    alive = time.time() - d.stat().st_mtime < 3600
                except OSError:
                    continue
            else:
                alive = _pid_alive(pid) and pid != os.getpid()
            if not alive and d.is_dir():
                _finish_publication(d)
                shutil.rmtree(d, ignore_errors=True)
                n += 1
    if n:
        log.info("removed %d stale staging folder(s) of dead runs next to %s", n, out)
    return n


def _finish_publication(stage: Path) -> None:
    """Roll forward the in-place publication a killed run left half done (its journal)."""
    try:
        journal = json.loads((stage / _JOURNAL).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return
    if isinstance(journal, dict) and Path(str(journal.get("target"))).is_dir():
        log.warning("finishing the publication into %s that a killed run left half done", journal["target"])
        _roll_forward(stage, journal)


def _glob_escape(s: str) -> str:
    return "".join(f"[{c}]" if c in "*?[" else c for c in s)


def read_manifest(folder) -> Optional[dict]:
    """The manifest of an output folder, or None (no manifest / unreadable)."""
    try:
        m = json.loads((Path(folder) / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return m if isinstance(m, dict) and isinstance(m.get("files"), list) else None


def is_output_folder(folder) -> bool:
    """True if ``folder`` holds an optocell manifest (it is some run's output)."""
    return (Path(folder) / MANIFEST).is_file()


def _all_files(folder: Path) -> list:
    """Every file (and symlink, also to a folder) under ``folder``, as relative posix paths."""
    out = []
    for root, dirs, files in os.walk(folder):
        for f in files + [d for d in dirs if os.path.islink(os.path.join(root, d))]:
            out.append(Path(root, f).relative_to(folder).as_posix())
    return sorted(out)


def _empty_dirs(folder: Path) -> list:
    """Empty sub-folders of ``folder`` (nobody's output: kept when the folder is replaced)."""
    out = []
    for root, dirs, files in os.walk(folder):
        if root != str(folder) and not dirs and not files:
            out.append(Path(root).relative_to(folder).as_posix())
    return sorted(out)


def unknown_files(folder: Path, manifest: Optional[dict]) -> list:
    """Files in ``folder`` that ``manifest`` does not list (someone else's files)."""
    if not folder.is_dir():
        return []
    files = [f for f in _all_files(folder) if f != MANIFEST]
    if manifest is None:
        return files
    known = set(manifest.get("files", []))
    globs = [g for g in manifest.get("managed_globs", []) if isinstance(g, str)]
    return [f for f in files if f not in known and not any(fnmatch.fnmatchcase(f, g) for g in globs)]


def claim_output(out, command: str = "optocell", overwrite: bool = False, field: str = "out") -> Path:
    """Check and lock the output folder ``out`` for this run; return its absolute path.

    Raises :class:`InputError` (naming ``field``) if ``out`` is empty, a file, cannot be
    written, is locked by another live run, or holds files no optocell manifest lists
    (unless ``overwrite``: those files are then kept untouched). Removes staging folders
    left by dead runs. Idempotent within a process (claims are counted).
    """
    given, path = given_path(out, field), resolve_output(out, field)
    if is_locked(path):
        lock_output(path, field)  # one more claim
        return path
    _check_writable(path, field)
    lock_output(path, field)
    try:
        if given != path:
            clean_stale_staging(given)  # left beside the link by optocell versions that replaced links
        clean_stale_staging(path)
        manifest = read_manifest(path)
        foreign = unknown_files(path, manifest)
        if foreign and not overwrite:
            if read_manifest(path) is None:
                raise InputError(f"{field}: {path} is not empty and was not written by optocell (no {MANIFEST}); "
                                 "choose a new or empty folder, or pass `overwrite` (its files are kept)")
            raise InputError(f"{field}: {path} holds {foreign[0]!r}, which optocell did not write; move it away, "
                             "choose another folder, or pass `overwrite` (such files are kept)")
        if manifest is not None and not overwrite and not _may_reuse(manifest, command):
            raise InputError(f"{field}: {path} holds the output of an earlier `optocell {manifest.get('command', '?')}` "
                             f"run (written {manifest.get('written_at_utc', '?')}); pass `overwrite` to replace it "
                             "(files optocell did not write are kept), or choose another folder")
        if foreign:
            log.warning("`overwrite`: keeping %d file(s) in %s that optocell did not write (e.g. %s)",
                        len(foreign), path, foreign[0])
    except BaseException:
        release_output(path, field)
        raise
    return path


#: commands that continue their own earlier output (a killed ``batch`` resumes its cells)
RESUMABLE = ("batch",)


def _may_reuse(manifest: dict, command: str) -> bool:
    """True if ``command`` may write into a folder holding ``manifest`` without `overwrite`."""
    prior = str(manifest.get("command", ""))
    return prior == command and command.split()[0] in RESUMABLE


def write_manifest(folder: Path, command: str, complete: bool = True, managed_globs: Iterable[str] = (),
                   files: Optional[list] = None) -> Path:
    """Write ``folder``'s manifest listing ``files`` (default: every file now in it)."""
    from .. import __version__

    files = [f for f in (_all_files(folder) if files is None else files) if f != MANIFEST]
    doc = {"optocell_manifest": MANIFEST_VERSION, "command": command, "complete": bool(complete),
           "files": sorted(files), "managed_globs": sorted(set(managed_globs)),
           "written_at_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "optocell": __version__}
    return write_json(folder / MANIFEST, doc)


def _link_or_copy(src: Path, dst: Path) -> None:
    dst.parent.mkdir(parents=True, exist_ok=True)
    if src.is_symlink():
        os.symlink(os.readlink(src), dst)
        return
    try:
        os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst)


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths (Linux renameat2); False if the system cannot."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        f = libc.renameat2
    except (OSError, AttributeError):
        return False
    f.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if f(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    e = ctypes.get_errno()
    if e in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP, errno.EXDEV):
        return False
    raise OSError(e, os.strerror(e), str(b))


def _in_place_only(out: Path) -> bool:
    """True if ``out`` cannot be swapped (it is the working folder or holds it, or a mount)."""
    cwd = Path(os.path.realpath(os.getcwd()))
    return out == cwd or out in cwd.parents or os.path.ismount(out)


def _fault(point: str) -> None:
    """Test hook: ``OPTOCELL_FAULT=point`` kills this process with SIGKILL at ``point``
    (publication steps), to check that a kill at any moment loses nothing."""
    if os.environ.get("OPTOCELL_FAULT") == point:  # pragma: no cover - the process dies here
        import signal

        os.kill(os.getpid(), signal.SIGKILL)


def _check_clashes(stage: Path, keep: list) -> None:
    """Refuse to publish a file over one optocell did not write (a name clash)."""
    staged = set(_all_files(stage))
    for f in keep:
        if f in staged or any(f.startswith(s + "/") or s.startswith(f + "/") for s in staged):
            raise InputError(f"overwrite: {f!r} in the output folder was not written by optocell and this run "
                             "writes a file of that name; move or rename it (it is never replaced)")


def publish(stage: Path, out: Path, old_manifest: Optional[dict]) -> None:
    """Make ``out`` hold exactly the staged files, keeping files and empty folders optocell
    did not write (a staged file of the same name is refused: :class:`InputError`).

    One rename (``renameat2`` exchange) where ``out`` can be swapped; in the working folder
    (or a folder holding it, or a mount point), see :func:`_publish_in_place`.
    """
    if not out.exists():
        os.rename(stage, out)
        return
    keep = unknown_files(out, old_manifest)
    _check_clashes(stage, keep)
    if _in_place_only(out):
        _publish_in_place(stage, out, old_manifest)
        return
    for f in keep:  # someone else's files (only with --overwrite): carried over as hard links
        _link_or_copy(out / f, stage / f)
    known = set((old_manifest or {}).get("files", []))
    for d in _empty_dirs(out):  # empty folders are nobody's output: kept (unless in the way)
        if d not in known and not (stage / d).exists() and not any(p.is_file() for p in (stage / d).parents):
            (stage / d).mkdir(parents=True)
    _fault("publish")
    if _exchange(stage, out):
        _fault("published")
        shutil.rmtree(stage, ignore_errors=True)  # now the previous contents
        return
    old = out.parent / f".{out.name}.old.{os.getpid()}.{os.urandom(3).hex()}"
    os.rename(out, old)
    os.rename(stage, out)
    shutil.rmtree(old, ignore_errors=True)


#: the journal of an in-place publication, inside its staging folder
_JOURNAL = ".optocell-publish.json"


def _publish_in_place(stage: Path, out: Path, old_manifest: Optional[dict]) -> None:
    """Publish into a folder that cannot be swapped (the working folder: renaming it would leave
    the user's shell in a deleted folder) without ever showing a mix as complete.

    1. the old manifest is replaced by one saying ``complete: false`` (readers see that the
       folder is being rewritten); 2. a journal in the staging folder lists the files to move
       and to drop; 3. files are renamed into place, old managed ones removed; 4. the new
       manifest is written last. A run killed after step 2 is finished by the next run into
       the folder (:func:`clean_stale_staging` rolls the journal forward: each step is
       repeatable), before that the manifest says the folder is incomplete.
    """
    managed = set(_all_files(out)) - set(unknown_files(out, old_manifest)) - {MANIFEST}
    new = [f for f in _all_files(stage) if f != _JOURNAL]
    journal = {"target": str(out), "move": sorted(new), "drop": sorted(managed - set(new))}
    write_json(stage / _JOURNAL, journal)
    _fault("journal")
    if (out / MANIFEST).exists():
        doc = dict(old_manifest or {}, complete=False, publishing=str(stage))
        write_json(out / MANIFEST, doc)
    _fault("invalidated")
    _roll_forward(stage, journal)


def _roll_forward(stage: Path, journal: dict) -> None:
    """Do (or finish) the moves of an in-place publication; repeatable after a kill."""
    out = Path(journal["target"])
    new = set(journal["move"])
    for k, f in enumerate(f for f in journal["move"] if f != MANIFEST):
        src = stage / f
        if src.exists() or src.is_symlink():
            (out / f).parent.mkdir(parents=True, exist_ok=True)
            os.replace(src, out / f)
        if k == 0:
            _fault("moving")
    for f in journal["drop"]:
        if f not in new:
            with contextlib.suppress(OSError):
                (out / f).unlink()
    _fault("moved")
    if (stage / MANIFEST).exists():
        os.replace(stage / MANIFEST, out / MANIFEST)  # last: from now on the folder is the new output


@contextlib.contextmanager
def staged_dir(out: str | os.PathLike, command: str = "optocell", overwrite: bool = False,
               managed_globs: Iterable[str] = (), field: str = "out") -> Iterator[Path]:
    """Collect a command's output files in a staging folder; publish them as ``out`` at the end.

    ``out`` is claimed first (see :func:`claim_output`). Only when the block finishes without
    error is the staging folder (with its manifest) swapped in as ``out`` in one rename; on
    any error (disk full, a kill) ``out`` keeps its previous contents and nothing is left
    behind (a killed run's staging folder is removed by the next run into ``out``).
    """
    path = claim_output(out, command, overwrite, field)
    try:
        old_manifest = read_manifest(path)
        tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.staging.{os.getpid()}.", dir=path.parent))
        os.chmod(tmp, 0o777 & ~umask())
        try:
            yield tmp
            write_manifest(tmp, command, managed_globs=managed_globs)
            publish(tmp, path, old_manifest)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    finally:
        release_output(path, field)


class ResumableDir:
    """An output folder written in place during a resumable run (see :func:`resumable_dir`)."""

    def __init__(self, path: Path):
        self.path = path
        self.files: Optional[list] = None

    def keep(self, files: Iterable[str]) -> None:
        """The files (relative paths) that make up this run's output; all others are dropped."""
        self.files = sorted({Path(f).as_posix() for f in files})


@contextlib.contextmanager
def resumable_dir(out, command: str, managed_globs: Iterable[str] = (), overwrite: bool = False,
                  field: str = "out") -> Iterator[ResumableDir]:
    """An output folder that a run fills as it goes (``batch``: one JSON per finished cell, so
    that a killed run resumes), claimed and locked for the run.

    While the run goes on the manifest says ``complete: false`` and lists ``managed_globs``
    (``cells/*.json``), so the next run recognises the files as optocell's. At the end the
    files given to :meth:`ResumableDir.keep` are published as the folder's whole content in one
    rename (hard links, no copies): results of cells no longer in the data, old tables and old
    plots are gone. A run that fails before writing anything leaves no folder behind.
    """
    path = claim_output(out, command, overwrite, field)
    try:
        created = not path.exists()
        old = read_manifest(path)
        path.mkdir(parents=True, exist_ok=True)
        globs = set(managed_globs) | set((old or {}).get("managed_globs", []))
        write_manifest(path, command, complete=False, managed_globs=globs, files=(old or {}).get("files", []))
        folder = ResumableDir(path)
        try:
            yield folder
        except BaseException:
            if created and not [f for f in _all_files(path) if f != MANIFEST]:
                shutil.rmtree(path, ignore_errors=True)
            raise
        files = folder.files if folder.files is not None else [f for f in _all_files(path) if f != MANIFEST]
        old = dict(read_manifest(path) or {})
        old["files"] = sorted(set(old.get("files", [])) | set(files))  # written in place by this run: ours
        tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.staging.{os.getpid()}.", dir=path.parent))
        os.chmod(tmp, 0o777 & ~umask())
        try:
            for f in files:
                _link_or_copy(path / f, tmp / f)
            write_manifest(tmp, command, managed_globs=managed_globs, files=files)
            publish(tmp, path, old)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    finally:
        release_output(path, field)
