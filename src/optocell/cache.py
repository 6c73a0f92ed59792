"""Persistent on-disk cache of what is expensive and deterministic (meshes, operators, reduced models).

One entry is one ``.npz`` file ``<cache dir>/<kind>/<key>.npz`` holding named arrays and a
JSON header (``__meta__``). The key is a SHA-256 of the kind, the entry format, the optocell
version and the caller's key parts (the content that determines the result: pattern geometry,
mesh size, motor tensors, model parameters, step size, ...), so a new optocell version or any
changed input is a miss, never a stale hit.

Entries are written atomically (temporary file in the same folder, then ``os.replace``) and
carry a SHA-256 checksum of every array (name, dtype, shape, bytes) and an HMAC-SHA256 of
the header (kind, key, format, version, array names, checksum) under a per-cache secret. On
load the HMAC, checksum, kind, key and array set are verified; an unreadable, truncated,
corrupt or tampered entry (mesh points rewritten × 1.05 into a well-formed file, even with
the checksum recomputed; an entry of another key with its header edited) is logged as a cache
problem, deleted and rebuilt — its content is never used.

The cache owns only what it wrote. Its root holds the marker file ``.optocell-cache.json``
(with the secret, mode 0600), created on first use of a new or empty folder; a non-empty
folder without the marker is refused as ``OPTOCELL_CACHE_DIR`` (:class:`~optocell.InputError`)
unless everything in it is an entry of an older optocell cache (then it is adopted). Only
files named like entries (``<kind>/<32 hex>.npz`` with an optocell header, temporary files
``.<name>.tmp.npz``, the 0.1 layout ``mesh-<hex>.npz``) are listed, evicted or cleared; any
other file or folder in the cache directory is left alone.

The cache directory is ``$OPTOCELL_CACHE_DIR`` (default ``~/.cache/optocell``); set it to
``off`` to disable the disk cache. A read-only or full disk only costs the rebuild. The cache
keeps at most ``$OPTOCELL_CACHE_MAX_MB`` (default 2000) MB: after a write, the least recently
used entries (a hit refreshes an entry's time) are removed down to 80 % of that, and temporary
files of writers that died more than an hour ago are cleaned.

API::

    arrays = load_or_build("mesh", [pattern.key(), h, ...], build)   # build() -> dict of arrays
    obj = load_or_build("ops", parts, build, encode=to_arrays, decode=from_arrays)

This is core code: it imports numpy and the standard library only.
"""

from __future__ import annotations

import errno
import hashlib
import hmac
import json
import logging
import os
import re
import tempfile
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Optional

import numpy as np

__all__ = ["FORMAT", "DEFAULT_MAX_MB", "MARKER", "CacheEntryError", "cache_dir", "max_bytes", "check_root", "evict",
           "make_key", "checksum", "entry_path", "write_entry", "read_entry", "load_or_build", "KindInfo", "info",
           "clear"]

log = logging.getLogger(__name__)

#: bump when the layout of entries changes (old entries then simply miss)
FORMAT = 1
#: default size limit of the cache directory [MB] (``OPTOCELL_CACHE_MAX_MB``)
DEFAULT_MAX_MB = 2000.0
_META = "__meta__"
_OFF = ("off", "0", "none", "false", "no")
#: the marker file at the cache root (holds the per-cache HMAC secret)
MARKER = ".optocell-cache.json"
_ENTRY = re.compile(r"[0-9a-f]{32}\.npz")
_TEMP = re.compile(r"\..+\.tmp\.npz")
_KIND = re.compile(r"[a-z][a-z0-9_]{0,31}")
_LEGACY = re.compile(r"mesh-[0-9a-f]+\.npz")
#: secrets read this process, by marker path: (inode, mtime_ns, secret)
_SECRETS: dict = {}


class CacheEntryError(Exception):
    """An entry on disk is not what it claims to be (reason in the message)."""


def cache_dir() -> Optional[Path]:
    """The cache directory, or None when the disk cache is disabled (``OPTOCELL_CACHE_DIR=off``)."""
    d = os.environ.get("OPTOCELL_CACHE_DIR", "").strip()
    if d.lower() in _OFF:
        return None
    return Path(d).expanduser() if d else Path.home() / ".cache" / "optocell"


def max_bytes() -> int:
    """The size limit of the cache directory in bytes (``OPTOCELL_CACHE_MAX_MB``, default 2000 MB)."""
    text = os.environ.get("OPTOCELL_CACHE_MAX_MB", "").strip()
    try:
        mb = float(text) if text else DEFAULT_MAX_MB
    except ValueError:
        log.warning("OPTOCELL_CACHE_MAX_MB=%r is not a number; using %g MB", text, DEFAULT_MAX_MB)
        mb = DEFAULT_MAX_MB
    if not mb > 0 or mb != mb:
        mb = DEFAULT_MAX_MB
    return int(mb * 1e6)


def _is_entry_name(name: str) -> bool:
    return bool(_ENTRY.fullmatch(name) or _TEMP.fullmatch(name))


def _has_header(path: Path) -> bool:
    """True unless ``path`` is a well-formed zip without optocell's header (someone else's .npz).

    A damaged entry (not a zip at all: truncated, emptied) counts as the cache's own."""
    try:
        with zipfile.ZipFile(path) as z:
            return f"{_META}.npy" in z.namelist()
    except (OSError, zipfile.BadZipFile, ValueError, EOFError):
        return True


def _entries(root: Path) -> list:
    """(mtime, size, path) of every file under the kind folders that is named like an entry."""
    out = []
    try:
        kinds = [d for d in os.scandir(root) if _KIND.fullmatch(d.name) and d.is_dir(follow_symlinks=False)]
    except OSError:
        return out
    for d in kinds:
        try:
            for f in os.scandir(d.path):
                if _is_entry_name(f.name) and f.is_file(follow_symlinks=False):
                    st = f.stat()
                    out.append((st.st_mtime, st.st_size, Path(f.path)))
        except OSError:
            continue
    return out


# -- the cache root: marker file and per-cache secret ------------------------------------


#: the temporary file :func:`_create_marker` writes before linking it as the marker
_MARKER_TMP = re.compile(r"\.optocell-cache\.[A-Za-z0-9_]+\.tmp")


def _foreign(root: Path) -> Optional[str]:
    """The first thing in ``root`` that no optocell cache wrote (None: all of it is a cache's)."""
    for d in sorted(os.scandir(root), key=lambda e: e.name):
        if d.name == MARKER:
            continue
        if d.is_file(follow_symlinks=False) and _LEGACY.fullmatch(d.name):
            continue
        if d.is_file(follow_symlinks=False) and _MARKER_TMP.fullmatch(d.name):
            continue  # another process is making this folder a cache right now (_create_marker)
        if not (_KIND.fullmatch(d.name) and d.is_dir(follow_symlinks=False)):
            return d.name
        for f in os.scandir(d.path):
            if not (_is_entry_name(f.name) and f.is_file(follow_symlinks=False)):
                return f"{d.name}/{f.name}"
    return None


def _create_marker(root: Path) -> None:
    doc = {"optocell_cache": FORMAT, "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
           "secret": os.urandom(32).hex(),
           "note": "optocell's disk cache: only entries named <kind>/<32 hex>.npz are its own"}
    fd, tmp = tempfile.mkstemp(prefix=".optocell-cache.", suffix=".tmp", dir=root)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(doc, fh)
            fh.flush()
            os.fsync(fh.fileno())
        try:
            os.link(tmp, root / MARKER)  # atomic create-if-absent: a concurrent first use wins once
        except FileExistsError:
            pass
    finally:
        os.unlink(tmp)


def _marker_secret(marker: Path) -> bytes:
    st = marker.stat()
    got = _SECRETS.get(str(marker))
    if got is not None and got[:2] == (st.st_ino, st.st_mtime_ns):
        return got[2]
    doc = json.loads(marker.read_text(encoding="utf-8"))
    secret = bytes.fromhex(doc["secret"])
    if len(secret) < 16:
        raise ValueError("secret too short")
    _SECRETS[str(marker)] = (st.st_ino, st.st_mtime_ns, secret)
    return secret


def check_root(root: Optional[Path] = None, create: bool = True) -> Optional[bytes]:
    """The secret of the cache at ``root`` (made a cache, with its marker, if new or empty).

    Raises :class:`~optocell.InputError` (naming ``OPTOCELL_CACHE_DIR``) if ``root`` is a file
    or a non-empty folder that is not an optocell cache. Returns None when the cache is off,
    when ``root`` does not exist and ``create`` is false, or when it cannot be written (a
    read-only place only costs the rebuild).
    """
    from .errors import InputError

    root = cache_dir() if root is None else root
    if root is None:
        return None
    marker = root / MARKER
    try:
        return _marker_secret(marker)
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        if marker.exists() and not isinstance(exc, FileNotFoundError):
            log.warning("cache: marker %s is unreadable (%s); the disk cache is not used", marker, exc)
            return None
    if root.exists() and not root.is_dir():
        raise InputError(f"OPTOCELL_CACHE_DIR: {root} is a file, not a folder; point it at a new or empty "
                         "folder (or `off`)")
    if not root.exists() and not create:
        return None
    try:
        if root.is_dir():
            other = _foreign(root)
            if other is not None:
                raise InputError(f"OPTOCELL_CACHE_DIR: {root} is not empty and is not an optocell cache (it holds "
                                 f"{other!r} and no {MARKER}); point it at a new or empty folder (or `off`)")
        elif not create:
            return None
        root.mkdir(parents=True, exist_ok=True)
        _create_marker(root)
        return _marker_secret(marker)
    except InputError:
        raise
    except (OSError, ValueError, KeyError) as exc:
        log.info("cache: %s cannot be used (%s); the disk cache is not used", root, exc)
        return None


def _sign(secret: bytes, meta: dict) -> str:
    fields = {k: meta.get(k) for k in ("kind", "key", "format", "optocell", "arrays", "checksum")}
    return hmac.new(secret, json.dumps(fields, sort_keys=True).encode(), hashlib.sha256).hexdigest()


def evict(root: Optional[Path] = None, keep: Optional[Path] = None, limit: Optional[int] = None) -> int:
    """Remove least recently used entries until the cache holds ≤ 80 % of its limit.

    Also removes temporary files older than an hour (writers that died). Returns the number of
    files removed; ``keep`` (the entry just written) is never removed.
    """
    root = cache_dir() if root is None else root
    if root is None:
        return 0
    limit = max_bytes() if limit is None else limit
    if not (root / MARKER).is_file():
        return 0  # not (yet) a cache: nothing here is ours to remove
    files = _entries(root)
    now = time.time()
    removed = 0
    live = []
    for mtime, size, path in files:
        if path.name.startswith(".") and ".tmp" in path.name:
            if now - mtime > 3600:
                _discard(path)
                removed += 1
            continue
        live.append((mtime, size, path))
    total = sum(size for _, size, _ in live)
    if total <= limit:
        return removed
    target = 0.8 * limit
    for mtime, size, path in sorted(live, key=lambda e: e[0]):
        if total <= target:
            break
        if (keep is not None and path == keep) or not _has_header(path):
            continue
        _discard(path)
        removed += 1
        total -= size
    log.info("cache: %d files removed (least recently used; limit %.0f MB)", removed, limit / 1e6)
    return removed


def _touch(path: Path) -> None:
    try:
        os.utime(path)
    except OSError:
        pass


def _version() -> str:
    from . import __version__

    return __version__


def _part_token(p) -> str:
    if isinstance(p, np.generic):  # numpy scalars hash like the Python number they hold
        p = p.item()
    if isinstance(p, bool):
        return f"bool:{p}"
    if isinstance(p, np.ndarray):
        a = np.ascontiguousarray(p)
        return f"ndarray:{a.dtype.str}:{a.shape}:{hashlib.sha256(a.tobytes()).hexdigest()}"
    if isinstance(p, (int, float)):
        return f"num:{float(p)!r}" if isinstance(p, float) or abs(p) < 2**53 else f"int:{p}"
    if isinstance(p, (list, tuple)):
        return "[" + ",".join(_part_token(q) for q in p) + "]"
    if isinstance(p, dict):
        return "{" + ",".join(f"{k!r}:{_part_token(p[k])}" for k in sorted(p)) + "}"
    return f"{type(p).__name__}:{p!r}"


def make_key(kind: str, key_parts: Iterable) -> str:
    """Content hash of (kind, entry format, optocell version, key parts): 32 hex digits."""
    token = _part_token([kind, FORMAT, _version(), list(key_parts)])
    return hashlib.sha256(token.encode()).hexdigest()[:32]


def checksum(arrays: dict) -> str:
    """SHA-256 over every array's name, dtype, shape and bytes (sorted by name)."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def entry_path(kind: str, key: str, root: Optional[Path] = None) -> Optional[Path]:
    """``<root>/<kind>/<key>.npz``, or None when the disk cache is off or cannot be used
    (the root is made a cache on first use; a folder that is not one is refused)."""
    if not _KIND.fullmatch(kind):
        raise ValueError(f"cache kind {kind!r}: lower-case letters, digits and _ only")
    root = cache_dir() if root is None else root
    if root is None or check_root(root) is None:
        return None
    return root / kind / f"{key}.npz"


def write_entry(path: Path, kind: str, key: str, arrays: dict, describe: str = "") -> None:
    """Write ``arrays`` with a verified header to ``path`` atomically."""
    arrays = {k: np.asarray(v) for k, v in arrays.items()}
    for name, a in arrays.items():
        if name == _META or a.dtype == object:
            raise ValueError(f"cache entry {kind}: array {name!r} cannot be stored")
    meta = {"kind": kind, "key": key, "format": FORMAT, "optocell": _version(), "created": time.time(),
            "describe": describe, "arrays": sorted(arrays), "checksum": checksum(arrays)}
    secret = check_root(path.parent.parent)
    if secret is None:
        raise OSError(errno.EACCES, f"{path.parent.parent} is not a usable cache")
    meta["hmac"] = _sign(secret, meta)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".tmp.npz", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **arrays, **{_META: np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)})
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def read_entry(path: Path, kind: str, key: Optional[str] = None) -> dict:
    """The arrays of a verified entry; :class:`CacheEntryError` when it cannot be trusted."""
    try:
        with np.load(path, allow_pickle=False) as z:
            names = set(z.files)
            if _META not in names:
                raise CacheEntryError("no header (not written by optocell's cache)")
            meta = json.loads(bytes(z[_META]).decode())
            arrays = {n: z[n] for n in names - {_META}}
    except CacheEntryError:
        raise
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CacheEntryError(f"unreadable ({type(exc).__name__}: {exc})") from None
    if not isinstance(meta, dict):
        raise CacheEntryError("malformed header")
    if meta.get("kind") != kind or (key is not None and meta.get("key") != key):
        raise CacheEntryError(f"header names {meta.get('kind')}/{meta.get('key')}, expected {kind}/{key}")
    if meta.get("format") != FORMAT or meta.get("optocell") != _version():
        raise CacheEntryError(f"written by format {meta.get('format')} / optocell {meta.get('optocell')}")
    if sorted(arrays) != meta.get("arrays"):
        raise CacheEntryError(f"arrays {sorted(arrays)} differ from the header's {meta.get('arrays')}")
    if checksum(arrays) != meta.get("checksum"):
        raise CacheEntryError("checksum mismatch (content changed after it was written)")
    secret = check_root(Path(path).parent.parent, create=False)
    if secret is None or not isinstance(meta.get("hmac"), str) or not hmac.compare_digest(meta["hmac"], _sign(secret, meta)):
        raise CacheEntryError("signature mismatch (not written by this cache, or its header or content edited)")
    return arrays


def _discard(path: Path) -> None:
    try:
        path.unlink()
    except OSError:
        pass


def load_or_build(kind: str, key_parts: Iterable, builder: Callable[[], object], *,
                  encode: Optional[Callable[[object], dict]] = None,
                  decode: Optional[Callable[[dict], object]] = None,
                  describe: str = "", persist: bool = True):
    """``decode(arrays)`` of the verified entry for (kind, key_parts), or ``builder()`` stored.

    ``builder()`` returns the object; ``encode(obj)`` its arrays (default: the object is a dict
    of arrays). ``decode(arrays)`` rebuilds the object (default: the dict itself). With
    ``persist=False`` (or the cache off) this is just ``builder()``. A bad entry is logged
    (WARNING, "cache problem"), removed and rebuilt; a failed write is logged and ignored.
    """
    encode = encode or (lambda obj: obj)
    decode = decode or (lambda arrays: arrays)
    path = entry_path(kind, make_key(kind, key_parts)) if persist else None
    if path is None:
        return builder()
    key = path.stem
    if path.exists():
        try:
            obj = decode(read_entry(path, kind, key))
            log.debug("cache hit %s/%s", kind, key)
            _touch(path)  # last use, for the size limit (least recently used go first)
            return obj
        except CacheEntryError as exc:
            log.warning("cache problem: %s entry %s is %s; rebuilding it", kind, path, exc)
            _discard(path)
        except Exception as exc:  # decodes but does not fit: the same, never trust it
            log.warning("cache problem: %s entry %s cannot be used (%s: %s); rebuilding it", kind, path,
                        type(exc).__name__, exc)
            _discard(path)
    obj = builder()
    try:
        write_entry(path, kind, key, encode(obj), describe)
        log.debug("cache stored %s/%s", kind, key)
        evict(path.parent.parent, keep=path)
    except (OSError, ValueError) as exc:
        log.info("cache: %s entry not written (%s)", kind, exc)
    return obj


# -- inspection (optocell cache info|clear) ------------------------------------------------


@dataclass(frozen=True)
class KindInfo:
    kind: str
    entries: int
    bytes: int
    oldest: Optional[float]
    newest: Optional[float]


def info(root: Optional[Path] = None) -> list:
    """Per kind: number of entries and bytes on disk (temporary files of dead writers included)."""
    root = cache_dir() if root is None else root
    out = []
    if root is None or not root.is_dir() or check_root(root, create=False) is None:
        return out
    by_kind: dict = {}
    for mtime, size, path in _entries(root):
        if _has_header(path):
            by_kind.setdefault(path.parent.name, []).append((mtime, size, path))
    for kind in sorted(by_kind):
        files = by_kind[kind]
        times = [m for m, _, _ in files]
        out.append(KindInfo(kind, sum(1 for _, _, f in files if _ENTRY.fullmatch(f.name)),
                            sum(s for _, s, _ in files), min(times, default=None), max(times, default=None)))
    legacy = [f for f in root.iterdir() if _LEGACY.fullmatch(f.name) and f.is_file()]
    if legacy:  # mesh-*.npz of optocell ≤ 0.1 (no longer read)
        out.append(KindInfo("legacy", len(legacy), sum(f.stat().st_size for f in legacy),
                            min(f.stat().st_mtime for f in legacy), max(f.stat().st_mtime for f in legacy)))
    return out


def clear(kinds: Optional[Iterable[str]] = None, root: Optional[Path] = None) -> tuple:
    """Remove every entry (or those of ``kinds``); returns (entries removed, bytes freed).

    Only the cache's own files go (see the module docstring); a kind folder is removed when
    nothing else is left in it."""
    root = cache_dir() if root is None else root
    if root is None or not root.is_dir():
        return 0, 0
    wanted = None if kinds is None else set(kinds)
    n = size = 0
    for ki in info(root):
        if wanted is not None and ki.kind not in wanted:
            continue
        if ki.kind == "legacy":
            for f in root.iterdir():
                if _LEGACY.fullmatch(f.name) and f.is_file():
                    _discard(f)
        else:
            for _, _, f in _entries(root):
                if f.parent.name == ki.kind and _has_header(f):
                    _discard(f)
            try:
                (root / ki.kind).rmdir()
            except OSError:
                pass  # someone else's files are in it: they stay
        n += ki.entries
        size += ki.bytes
    return n, size
