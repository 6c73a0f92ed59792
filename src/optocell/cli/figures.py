"""Figures drawn beside the computation: a forked child imports matplotlib while the command works.

In a warm ``optocell simulate ... --out`` importing matplotlib (0.31 s, measured in-process on
2026-12-15 after numpy) and drawing energy.png (0.15 s with tight_layout, 0.10 s on the fixed
margins it has now) took as long as everything else together (benchmarks/README.md). On a machine with
two or more cores this module runs that part in a child process started (``os.fork``) when
the command starts: the child imports matplotlib and optocell's plot modules while the parent
imports scipy, loads the cache and computes; the parent then sends the data of a figure
(pickled), keeps writing its CSV/JSON files while the child draws, and collects the PNG bytes,
which it writes itself (atomically, inside the command's staged output folder, as before).
The figures are the same bytes as drawn in-process (same functions, same dpi; tested).

Where fork is not available (Windows), with one CPU, or with ``OPTOCELL_FIGURE_PROCESS=0``
everything is drawn in-process, as before. An error in the child is raised in the parent as
a :class:`RuntimeError` (exit status 2); the child never writes files, prints or runs the
parent's clean-up (it ends with ``os._exit``), and it exits when the parent does (its job pipe
closes).

Figures are cached by content (kind ``figure`` of the disk cache, :mod:`optocell.cache`): the
key is the job's target and arguments (pickled; dataclass fields that draw nothing and differ
between identical runs, the wall times in :data:`VOLATILE_FIELDS`, left out), the source of the
drawing code (``optocell/plot``, ``fit/outputs.py``, this module) and matplotlib's version. The
same command on the same inputs (the second run a user makes) then writes the stored PNG bytes
(identical to a new drawing: tested) without importing matplotlib; a child that never got a
job is ended (SIGKILL, it writes nothing) instead of waited for while it imports.

A command line whose figures were all taken from that cache last time does not fork at all
(:func:`predicted_warm`): after such a run a small entry (kind ``fighint``) is stored under a
key made of the command line, the working folder, the size and modification time of every
file it names, the ``OPTOCELL_*`` environment and the drawing code; when the same key is
found at the start of the next run, no child is started (on the loaded 2-core machine the
child's matplotlib import took the parent's CPU: warm ``simulate --out`` 1.33 s with it,
0.85 s without). The hint decides only whether to fork: the figures still come from their
own content keys, and a figure that is not in the cache after all is drawn in-process.

Only the command line uses this; the library's plot functions draw in-process.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import io
import json
import logging
import os
import pickle
import re
import signal
import struct
import sys
from pathlib import Path
from typing import Optional

log = logging.getLogger(__name__)

#: modules the child imports while it waits for its first figure
_WARM = ("matplotlib.figure", "matplotlib.backends.backend_agg", "optocell.plot.common",
         "optocell.plot.timecourse", "optocell.plot.fit", "optocell.plot.static", "optocell.fit.outputs",
         "optocell.fit.photoactivation", "optocell.fit.data")


def render(target: str, *args, **kwargs) -> dict:
    """Run the figure builder ``target`` ("module:function") and return ``{name: PNG bytes}``.

    A builder returns either such a dict itself (e.g. ``optocell.fit.outputs:fit_figures``)
    or the axes of one figure, which is rendered (at ``plot.common.DPI``) under the name ``kwargs["name"]``.
    """
    name = kwargs.pop("name", None)
    mod, fn = target.split(":")
    result = getattr(importlib.import_module(mod), fn)(*args, **kwargs)
    if isinstance(result, dict):
        return result
    from ..plot.common import png_bytes

    return {name: png_bytes(result)}


_OFF, _ON = ("0", "no", "false", "off"), ("", "1", "yes", "true", "on")


def _enabled() -> bool:
    value = os.environ.get("OPTOCELL_FIGURE_PROCESS", "1").strip().lower()
    if value in _OFF:
        return False
    if value not in _ON:
        log.warning("OPTOCELL_FIGURE_PROCESS=%r is neither of %s nor of %s; using a figure process",
                    value, "/".join(_ON[1:]), "/".join(_OFF))
    if not hasattr(os, "fork") or sys.platform == "win32":
        return False
    try:
        ncpu = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        ncpu = os.cpu_count() or 1
    return ncpu >= 2


#: dataclass fields of figure inputs that are not drawn and differ between identical runs
VOLATILE_FIELDS = frozenset({"timing_s", "timings_s", "wall_s"})
#: the code a figure's pixels depend on (relative to the optocell package), besides matplotlib
_DRAWING_CODE = ("plot", "fit/outputs.py", "cli/figures.py")
_code_digest: dict = {}


def _field_state(name: str, fields: tuple):
    """Stands for a dataclass instance in a figure key (never called: keys are not unpickled)."""
    raise TypeError(f"{name}: a figure key is not unpickled")  # pragma: no cover


class _KeyPickler(pickle.Pickler):
    """Pickles dataclass instances as their fields minus :data:`VOLATILE_FIELDS`."""

    def reducer_override(self, obj):
        if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
            kept = tuple((f.name, getattr(obj, f.name, None)) for f in dataclasses.fields(obj)
                         if f.name not in VOLATILE_FIELDS)
            return _field_state, (type(obj).__qualname__, kept)
        return NotImplemented


def _drawing_digest() -> str:
    """SHA-256 of the drawing code's sources and matplotlib's version file (not imported)."""
    if "d" not in _code_digest:
        import importlib.util

        h = hashlib.sha256()
        root = Path(__file__).resolve().parent.parent
        for rel in _DRAWING_CODE:
            p = root / rel
            for f in sorted(p.rglob("*.py")) if p.is_dir() else [p]:
                h.update(f"{f.relative_to(root)}|".encode() + f.read_bytes())
        spec = importlib.util.find_spec("matplotlib")
        if spec is not None and spec.origin:
            v = Path(spec.origin).with_name("_version.py")
            h.update(v.read_bytes() if v.is_file() else str(spec.origin).encode())
        _code_digest["d"] = h.hexdigest()
    return _code_digest["d"]


def figure_key(task: tuple) -> Optional[str]:
    """The disk-cache key of a figure job ``(target, args, kwargs)``, or None (not cached:
    a target outside optocell, the cache off, or arguments that do not pickle)."""
    from .. import cache

    target = task[0]
    if not target.startswith("optocell.") or cache.cache_dir() is None:
        return None
    buf = io.BytesIO()
    try:
        _KeyPickler(buf, protocol=pickle.HIGHEST_PROTOCOL).dump(task)
    except Exception as exc:  # noqa: BLE001 - an unpicklable argument only costs the cache
        log.debug("figure %s not cached: %s", target, exc)
        return None
    return cache.make_key("figure", [target, _drawing_digest(), hashlib.sha256(buf.getvalue()).hexdigest()])


def _load_figure(key: str) -> Optional[dict]:
    from .. import cache

    path = cache.entry_path("figure", key)
    if path is None or not path.exists():
        return None
    try:
        arrays = cache.read_entry(path, "figure", key)
        names = json.loads(bytes(arrays["names"]).decode())
        out = {n: bytes(arrays[f"png{i}"]) for i, n in enumerate(names)}
    except (cache.CacheEntryError, KeyError, ValueError) as exc:
        log.warning("cache problem: figure entry %s cannot be used (%s); drawing it again", path, exc)
        try:
            path.unlink()
        except OSError:
            pass
        return None
    os.utime(path)  # last use, for the cache's size limit
    log.debug("figure cache hit %s", key)
    return out


def _store_figure(key: str, value: dict) -> None:
    import numpy as np

    from .. import cache

    path = cache.entry_path("figure", key)
    if path is None:
        return
    names = list(value)
    arrays = {f"png{i}": np.frombuffer(value[n], dtype=np.uint8) for i, n in enumerate(names)}
    arrays["names"] = np.frombuffer(json.dumps(names).encode(), dtype=np.uint8)
    try:
        cache.write_entry(path, "figure", key, arrays, describe=", ".join(names))
        cache.evict(path.parent.parent, keep=path)
    except (OSError, ValueError) as exc:
        log.info("cache: figure entry not written (%s)", exc)


class _Pipe:
    """Length-prefixed pickles over a pair of file descriptors."""

    def __init__(self, rfd: int, wfd: int):
        self.r, self.w = os.fdopen(rfd, "rb", buffering=0), os.fdopen(wfd, "wb", buffering=0)

    def send(self, obj) -> None:
        data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
        self.w.write(struct.pack("<Q", len(data)) + data)

    def recv(self):
        head = self._exactly(8)
        if head is None:
            return None
        body = self._exactly(struct.unpack("<Q", head)[0])
        return None if body is None else pickle.loads(body)

    def _exactly(self, n: int):
        chunks, left = [], n
        while left:
            b = self.r.read(left)
            if not b:
                return None
            chunks.append(b)
            left -= len(b)
        return b"".join(chunks)


def _child_main(pipe: _Pipe) -> None:
    """The child: warm the imports, then render each job until the parent closes the pipe."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle; EOF ends us
    for mod in _WARM:
        try:
            importlib.import_module(mod)
        except Exception:  # noqa: BLE001 - a missing extra shows when the figure is asked for
            pass
    while True:
        job = pipe.recv()
        if job is None:
            return
        target, args, kwargs = job
        try:
            pipe.send(("ok", render(target, *args, **kwargs)))
        except BaseException as exc:  # noqa: BLE001 - reported to the parent
            pipe.send(("error", f"{type(exc).__name__}: {exc}"))


class FigureProcess:
    """Renders figures in a forked child (see the module docstring); ``inline`` draws here.

    One job is in flight at a time (a second ``submit`` first collects the first: a child
    blocked writing a large PNG never waits on a parent blocked writing a large job). If the
    child has died (its pipe is closed), the job is drawn in-process instead, with a warning;
    an error inside the figure code is a :class:`RuntimeError`.

    >>> fp = FigureProcess(inline=True)
    >>> fp.submit("builtins:dict", **{"x.png": b"PNG"}).result()
    {'x.png': b'PNG'}
    """

    def __init__(self, inline: bool = False):
        self.pid = None
        self._pipe = None
        self._pending = None
        self.jobs_sent = 0
        self.exit_status = None  #: the child's wait status once it is reaped
        if not inline and _enabled():
            self._fork()

    def _fork(self) -> None:
        j_r, j_w = os.pipe()  # jobs: parent → child
        r_r, r_w = os.pipe()  # results: child → parent
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:  # child
            code = 0
            try:
                os.close(j_w)
                os.close(r_r)
                _child_main(_Pipe(j_r, r_w))
            except BaseException:  # noqa: BLE001 - the parent sees a closed pipe
                code = 1
            finally:
                os._exit(code)
        os.close(j_r)
        os.close(r_w)
        self.pid = pid
        self._pipe = _Pipe(r_r, j_w)
        log.debug("figure process %d started", pid)

    def submit(self, target: str, *args, **kwargs) -> "_Job":
        """Start drawing; ``.result()`` of the returned job gives ``{name: PNG bytes}``."""
        if self._pending is not None:
            self._pending.result()
        job = _Job(self, (target, args, kwargs))
        job.key = figure_key(job._task)
        if _state["hint"] is not None:  # a command line that may leave a hint (see finish)
            _state["keys"].append(job.key)
        if job.key is not None and (hit := _load_figure(job.key)) is not None:
            job.value = hit
            if not self.jobs_sent:  # the commands submit one job: a child with none is not needed
                self.close()
            return job
        if self._pipe is not None:
            self.jobs_sent += 1
            try:
                self._pipe.send((target, args, kwargs))
            except OSError as exc:  # the child is gone: draw here (the figure is not lost)
                self._lost(exc)
        if self._pipe is None:
            job.draw_here()
        else:
            self._pending = job
        return job

    def _collect(self, job: "_Job") -> None:
        self._pending = None
        try:
            reply = self._pipe.recv() if self._pipe is not None else None
        except OSError as exc:
            reply = None
            self._lost(exc)
        if reply is None:  # the child ended without an answer
            self._lost("it ended without an answer")
            job.draw_here()
            return
        status, value = reply
        if status != "ok":
            raise RuntimeError(f"drawing a figure failed: {value}")
        job.set(value)

    def _lost(self, why) -> None:
        if self._pipe is not None:
            log.warning("figure process %s lost (%s); drawing in this process", self.pid, why)
        self.close()

    def close(self) -> None:
        """End the child (closing its job pipe; killed if it never got a job: it may still be
        importing, and it writes nothing) and reap it."""
        if self._pipe is None:
            return
        pipe, self._pipe = self._pipe, None
        for f in (pipe.w, pipe.r):
            try:
                f.close()
            except OSError:
                pass
        if not self.jobs_sent:
            try:
                os.kill(self.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        try:
            self.exit_status = os.waitpid(self.pid, 0)[1]
        except ChildProcessError:
            pass
        log.debug("figure process %s ended (%d job(s))", self.pid, self.jobs_sent)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


class _Job:
    """One figure job: ``result()`` waits for (or draws) its ``{name: PNG bytes}``."""

    def __init__(self, proc: FigureProcess, task: tuple):
        self._proc, self._task, self.value = proc, task, None
        self.key = None  #: figure-cache key (None: not cached)

    def set(self, value: dict) -> None:
        self.value = value
        if self.key is not None:
            _store_figure(self.key, value)

    def draw_here(self) -> None:
        target, args, kwargs = self._task
        self.set(render(target, *args, **kwargs))

    def result(self) -> dict:
        if self.value is None:
            self._proc._collect(self)
        return self.value


#: commands that draw through a figure process
FIGURE_COMMANDS = ("simulate", "fit")
_state = {"fork": False, "early": None, "hint": None, "warm": False, "keys": []}
#: the cache kind of the "every figure of this command line was a cache hit" hints
HINT_KIND = "fighint"


def _hint_key(argv) -> Optional[str]:
    """The hint key of a command line (see the module docstring), or None (cache off)."""
    from .. import cache

    if cache.cache_dir() is None:
        return None
    argv = _without_out(argv)
    files = []
    for word in argv:
        for part in {word, word.split("=", 1)[-1]}:
            try:
                st = os.stat(part)
            except (OSError, ValueError):
                continue
            if not os.path.isdir(part):
                files.append([os.path.abspath(part), st.st_size, st.st_mtime_ns])
    env = sorted((k, v) for k, v in os.environ.items() if k.startswith("OPTOCELL_") and k != "OPTOCELL_FIGURE_PROCESS")
    return cache.make_key(HINT_KIND, [argv, os.getcwd(), files, env, _drawing_digest()])


def _without_out(argv) -> list:
    """``argv`` without the output folder (``--out DIR``, ``--out=DIR``), ``--overwrite`` and
    ``-v``: they do not change a figure, and a second run often names another folder."""
    out, skip = [], False
    for word in map(str, argv):
        if skip:
            skip = False
        elif word == "--out":
            skip = True
        elif not (word.startswith("--out=") or word in ("--overwrite", "--verbose") or re.fullmatch(r"-v+", word)):
            out.append(word)
    return out


def predicted_warm(argv) -> bool:
    """True when the last run of this command line found every figure in the figure cache (a
    ``fighint`` entry exists for it): then no figure process is started. Never raises."""
    from .. import cache

    try:
        key = _hint_key(argv)
        root = cache.cache_dir()
        _state["hint"] = key
        _state["warm"] = bool(key and (root / cache.MARKER).is_file()
                              and (root / HINT_KIND / f"{key}.npz").is_file())
    except Exception as exc:  # noqa: BLE001 - a guess only: fork as before
        log.debug("figure hint not available: %s", exc)
        _state["hint"], _state["warm"] = None, False
    return _state["warm"]


def finish(code: int) -> None:
    """After a command line: store its hint if it succeeded and every figure it drew has a
    content key that is now in the figure cache (written once; never raises)."""
    key, keys, _state["keys"] = _state["hint"], _state["keys"], []
    if code != 0 or not key or _state["warm"] or not keys or None in keys:
        return
    from .. import cache

    try:
        import numpy as np

        if not all((p := cache.entry_path("figure", k)) is not None and p.is_file() for k in keys):
            return
        path = cache.entry_path(HINT_KIND, key)
        if path is not None and not path.exists():
            cache.write_entry(path, HINT_KIND, key, {"figures": np.frombuffer(json.dumps(keys).encode(), dtype=np.uint8)},
                              describe=f"{len(keys)} figure(s) of one command line")
    except Exception as exc:  # noqa: BLE001 - the hint only saves a fork next time
        log.info("cache: figure hint not written (%s)", exc)


def allow_fork(allowed: bool) -> None:
    """Let :func:`figure_process` fork (the CLI's ``main`` allows it for real command lines)."""
    _state["fork"] = bool(allowed)
    _state.update(hint=None, warm=False, keys=[])
    if not allowed:
        _drop_early()


def prestart(argv, command) -> None:
    """Fork the figure process at the very start of a command line that will draw figures.

    A cheap look at the words (the command, ``--out``, no ``--no-plots``, no help) lets the
    child start before the parser and numpy are even imported; if the guess is wrong (e.g. an
    option is refused) the child exits when the parent does. Lines the guess misses (``out``
    set in a config file) fork later, in :func:`figure_process`.
    """
    words = set(argv)
    if command in FIGURE_COMMANDS and _state["fork"]:
        predicted_warm(argv)
    if (command in FIGURE_COMMANDS and _state["fork"] and not _state["warm"]
            and any(a == "--out" or a.startswith("--out=") for a in argv)
            and not words & {"--no-plots", "--no-plot", "-h", "--help"}):
        _state["early"] = FigureProcess()


def _drop_early() -> None:
    early, _state["early"] = _state["early"], None
    if early is not None:
        early.close()


def figure_process(wanted: bool) -> FigureProcess:
    """The figure process of this command: forked if ``wanted`` (figures will be drawn) and
    the command line allows it (the one :func:`prestart` started, or a new one), else inline."""
    if not wanted or not _state["fork"] or _state["warm"]:
        _drop_early()
        return FigureProcess(inline=True)
    early, _state["early"] = _state["early"], None
    return early if early is not None else FigureProcess()


__all__ = ["FIGURE_COMMANDS", "FigureProcess", "HINT_KIND", "VOLATILE_FIELDS", "allow_fork", "figure_key",
           "figure_process", "finish", "predicted_warm", "prestart", "render"]
