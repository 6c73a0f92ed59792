"""Execution engines for many independent tasks (batch fits, parameter sweeps).

A task is a plain ``dict`` of parameters (never matrices); a task function maps it to a plain
``dict`` result. Each worker process builds what it needs with
:func:`optocell.system.build_system`, whose in-process caches (mesh, assembly,
factorizations, reduced models) are reused by every later task of the same geometry in that
process, so a worker meshes and factorizes a pattern once.

Engines
-------
``"serial"``
    in this process, one task after the other (``--workers 1``), with BLAS limited to one
    thread while a task runs (as in the workers, so that the results agree bit for bit).
``"local"`` (the default)
    :class:`concurrent.futures.ProcessPoolExecutor` with ``workers`` processes, started with
    the ``spawn`` method; each worker limits BLAS/OpenMP to one thread (environment variables
    set before numpy is imported in the worker, and ``threadpoolctl`` when installed).
``"dask"``
    Dask distributed: ``scheduler="local"`` starts a :class:`distributed.LocalCluster`
    (``processes=True``, ``n_workers=workers``, ``threads_per_worker=1``) for the duration of
    the run; ``scheduler="tcp://HOST:PORT"`` sends the tasks to a running scheduler (its
    workers need optocell installed). Dask is optional: ``pip install 'optocell[dask]'``.

Results come back in completion order through :meth:`Engine.run` as ``(index, result)``
pairs; a task that raises is returned as ``(index, TaskError)`` so that one bad task never
stops the others. The same task gives the same result on every engine (the task functions
depend only on their parameters).

This module deliberately imports neither numpy nor scipy at import time: the spawned local
workers import it first, and the one-thread BLAS limit must be in the environment before
numpy loads.
"""

from __future__ import annotations

import logging
import os
import sys
import traceback
from dataclasses import dataclass
from typing import Callable, Iterator, Optional

from ..errors import InputError

__all__ = ["Engine", "SerialEngine", "LocalEngine", "DaskEngine", "TaskError", "make_engine", "run_tasks",
           "init_worker", "call_task", "default_workers", "check_scheduler", "check_workers", "DASK_HINT"]

log = logging.getLogger(__name__)

#: environment variables that limit the BLAS / OpenMP thread pools of a worker to one thread
THREAD_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "VECLIB_MAXIMUM_THREADS",
              "NUMEXPR_NUM_THREADS")

DASK_HINT = "Dask is not installed; install the optional extra: pip install 'optocell[dask]'"

_WORKER_READY = False


@dataclass(frozen=True)
class TaskError:
    """A task that raised: the exception type, its one-line message and the traceback text."""

    type: str
    message: str
    traceback: str = ""
    input_error: bool = False

    @property
    def reason(self) -> str:
        return self.message if self.input_error else f"{self.type}: {self.message}"


def init_worker(log_level: Optional[int] = None, parent_pid: Optional[int] = None) -> None:
    """Worker initializer: one BLAS/OpenMP thread (idempotent; also called inside every task).

    ``log_level``: the parent's level for the ``optocell`` loggers (a spawned worker has no
    logging configuration of its own; warnings go to its stderr). ``parent_pid``: the process
    that started this worker; the worker exits as soon as that process is gone (``kill -9`` of
    the parent leaves no orphans) and ignores Ctrl-C (the parent handles it and stops the
    workers, so the terminal shows one line instead of a traceback per worker).
    """
    global _WORKER_READY
    if parent_pid is not None:
        watch_parent(parent_pid)
    if log_level is not None:
        logging.basicConfig(level=log_level, format="%(levelname)s %(name)s [worker %(process)d]: %(message)s")
        logging.getLogger("optocell").setLevel(log_level)
    if _WORKER_READY:
        return
    for k in THREAD_ENV:
        os.environ[k] = "1"
    if "numpy" in sys.modules:  # already loaded (e.g. a dask worker): limit the live pools too
        blas_threads(1).__enter__()
    _WORKER_READY = True


def watch_parent(parent_pid: int, period_s: float = 0.5) -> None:
    """Exit this (worker) process when ``parent_pid`` is no longer its parent.

    Two mechanisms: Linux ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` (the kernel kills the worker
    when the parent dies, even in the middle of a long computation) and a daemon thread that
    polls ``os.getppid()`` every ``period_s`` seconds (any POSIX system). Also ignores SIGINT.
    """
    import signal
    import threading
    import time

    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread (e.g. inside a Dask worker): leave it
        pass
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG
        except Exception:  # pragma: no cover
            pass
    if os.getppid() != parent_pid:  # the parent died before we got here
        os._exit(3)

    def poll():
        while True:
            time.sleep(period_s)
            if os.getppid() != parent_pid:
                os._exit(3)

    threading.Thread(target=poll, name="optocell-parent-watch", daemon=True).start()


def call_task(func: Callable[[dict], dict], task: dict):
    """Run ``func(task)`` and return the result, or a :class:`TaskError` if it raised."""
    try:
        return func(task)
    except Exception as exc:  # one failing task must not stop the batch
        return TaskError(type(exc).__name__, str(exc).splitlines()[0] if str(exc) else type(exc).__name__,
                         traceback.format_exc(), isinstance(exc, InputError))


def _worker_call(func, task):
    init_worker()
    return call_task(func, task)


def _serial_call(func, task):
    return call_task(func, task)


# --------------------------------------------------------------------------- BLAS threads
from ..blas import blas_threads  # noqa: E402  (one implementation; imports no numpy)


# --------------------------------------------------------------------------- engines
class Engine:
    """Base class: ``run(func, tasks)`` yields ``(index, result_or_TaskError)`` as tasks finish."""

    name = "engine"
    workers = 1

    def run(self, func: Callable[[dict], dict], tasks: list) -> Iterator[tuple]:  # pragma: no cover
        raise NotImplementedError

    def describe(self) -> dict:
        return {"engine": self.name, "workers": self.workers}

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class SerialEngine(Engine):
    name = "serial"

    def run(self, func, tasks):
        for i, t in enumerate(tasks):
            with blas_threads(1):
                res = _serial_call(func, t)
            yield i, res


class LocalEngine(Engine):
    """ProcessPoolExecutor with ``spawn`` workers limited to one BLAS thread each."""

    name = "local"

    def __init__(self, workers: Optional[int] = None):
        self.workers = int(workers or default_workers())

    def run(self, func, tasks):
        """Tasks are submitted a few at a time (at most 2 per worker waiting), so that even a
        huge sweep starts at once and Ctrl-C stops it at once: on any interruption the pending
        tasks are dropped and the workers terminated (no waiting for running tasks)."""
        import multiprocessing as mp
        from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

        if not tasks:
            return
        n = max(1, min(self.workers, len(tasks)))
        ctx = mp.get_context("spawn")
        # children inherit the environment at spawn time: set the limits for them (and restore)
        saved = {k: os.environ.get(k) for k in THREAD_ENV}
        for k in THREAD_ENV:
            os.environ[k] = "1"
        pool = None
        try:
            level = logging.getLogger("optocell").getEffectiveLevel()
            pool = ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=init_worker,
                                       initargs=(level, os.getpid()))
            running: dict = {}
            queue = iter(enumerate(tasks))
            for i, t in queue:
                running[pool.submit(_worker_call, func, t)] = i
                if len(running) >= 2 * n:
                    break
            _restore_env(saved)
            saved = None
            while running:
                done, _ = wait(running, return_when=FIRST_COMPLETED)
                for f in done:
                    i = running.pop(f)
                    res = f.result()
                    nxt = next(queue, None)
                    if nxt is not None:
                        running[pool.submit(_worker_call, func, nxt[1])] = nxt[0]
                    yield i, res
            pool.shutdown(wait=True)
            pool = None
        finally:
            if saved is not None:
                _restore_env(saved)
            if pool is not None:  # interrupted (Ctrl-C, an error, the consumer stopped): stop now
                _kill_pool(pool)

    def describe(self):
        return {"engine": self.name, "workers": self.workers}


def _kill_pool(pool) -> None:
    """Drop the pending tasks of a ProcessPoolExecutor and terminate its workers."""
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        try:
            p.terminate()
        except Exception:  # pragma: no cover - already gone
            pass
    for p in procs:
        try:
            p.join(timeout=5)
        except Exception:  # pragma: no cover
            pass


def _restore_env(saved: dict) -> None:
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


class DaskEngine(Engine):
    """Dask distributed: a LocalCluster (``scheduler="local"``) or a running scheduler."""

    name = "dask"

    def __init__(self, scheduler: str = "local", workers: Optional[int] = None, timeout_s: float = 30.0):
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise InputError(f"scheduler: {DASK_HINT}") from None
        self.scheduler = scheduler
        self.workers = int(workers or default_workers())
        self.timeout_s = timeout_s
        self._cluster = None
        self._client = None
        self._log_level = None

    def _connect(self):
        if self._client is not None:
            return self._client
        from distributed import Client, LocalCluster

        if not log.isEnabledFor(logging.INFO):  # quiet the in-process scheduler/nanny unless -v
            dl = logging.getLogger("distributed")
            self._log_level = dl.level
            dl.setLevel(logging.ERROR)
        if self.scheduler == "local":
            env = {k: "1" for k in THREAD_ENV}
            # the nanny/worker processes inherit an ignored SIGINT: Ctrl-C reaches only this
            # process, which closes the cluster (one line, not a traceback per worker)
            with _sigint_ignored():
                self._cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                             dashboard_address=":0", silence_logs=logging.ERROR,
                                             env=env)
            self._client = Client(self._cluster)
        else:
            try:
                self._client = Client(self.scheduler, timeout=self.timeout_s)
            except (OSError, TimeoutError) as exc:
                raise RuntimeError(f"cannot reach the Dask scheduler at {self.scheduler}: {exc}") from None
        log.info("dask client: %s", self._client)
        return self._client

    def run(self, func, tasks):
        if not tasks:
            return
        from distributed import as_completed

        client = self._connect()
        futs = client.map(_worker_call, [func] * len(tasks), tasks, pure=False)
        index = {f.key: i for i, f in enumerate(futs)}
        lost = []
        try:
            for f in as_completed(futs):
                i = index[f.key]
                try:
                    res = f.result()
                except Exception as exc:
                    # not the task's own error (those come back as TaskError values): a lost worker,
                    # a broken connection. Nothing is recorded for this task, so a re-run retries it.
                    lost.append(f"{type(exc).__name__}: {exc}")
                    log.error("task %d lost on the Dask cluster: %s", i, lost[-1])
                    continue
                finally:
                    f.release()
                yield i, res
        except BaseException:
            client.cancel(futs)
            raise
        if lost:
            raise RuntimeError(f"{len(lost)} task(s) lost on the Dask cluster (first: {lost[0]}); the finished "
                               "ones are saved, re-run the same command to resume")

    def describe(self):
        d = {"engine": self.name, "scheduler": self.scheduler}
        if self._client is not None:
            try:
                d["workers"] = len(self._client.scheduler_info().get("workers", {}))
            except Exception:  # pragma: no cover
                d["workers"] = None
        else:
            d["workers"] = self.workers if self.scheduler == "local" else None
        return d

    def close(self):
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None
        if self._log_level is not None:
            logging.getLogger("distributed").setLevel(self._log_level)
            self._log_level = None


class _sigint_ignored:
    """Ignore SIGINT while starting child processes: they keep ignoring it (an ignored signal
    stays ignored across exec), so Ctrl-C reaches only this process. A Ctrl-C during the few
    seconds of the start itself is lost. Main thread only; a no-op elsewhere."""

    def __enter__(self):
        import signal
        import threading

        self._prev = None
        if threading.current_thread() is threading.main_thread():
            self._prev = signal.signal(signal.SIGINT, signal.SIG_IGN)
        return self

    def __exit__(self, *exc):
        import signal

        if self._prev is not None:
            signal.signal(signal.SIGINT, self._prev)


# --------------------------------------------------------------------------- choosing
def default_workers() -> int:
    """Usable CPUs (affinity-aware)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - non-Linux
        return max(1, os.cpu_count() or 1)


def check_workers(workers) -> Optional[int]:
    """``None`` (all usable CPUs) or a whole number from 1 to 4096."""
    if workers is None:
        return None
    bad = InputError(f"workers: must be a whole number from 1 to 4096, got {workers!r}")
    if isinstance(workers, bool):
        raise bad
    try:
        w = int(workers)
    except (TypeError, ValueError):
        raise bad from None
    if isinstance(workers, float) and workers != w:
        raise bad
    if not 1 <= w <= 4096:
        raise bad
    return w


def check_scheduler(scheduler: Optional[str]) -> Optional[str]:
    """``None`` (local processes), ``"serial"``, ``"local"`` (Dask LocalCluster) or an address."""
    if scheduler is None:
        return None
    s = str(scheduler).strip()
    if s in ("serial", "local", "processes"):
        return s
    if "://" in s and len(s.split("://", 1)[1]) > 0:
        return s
    raise InputError(f"scheduler: must be 'local' (Dask LocalCluster), 'serial', 'processes' or a Dask "
                     f"scheduler address like tcp://HOST:8786, got {scheduler!r}")


def make_engine(scheduler: Optional[str] = None, workers: Optional[int] = None) -> Engine:
    """The engine for the command-line options ``--scheduler`` and ``--workers``.

    No scheduler: local processes (``--workers 1``: serial, in this process);
    ``"serial"``: in this process; ``"processes"``: local processes; ``"local"``: Dask
    LocalCluster; an address (``tcp://HOST:PORT``): that Dask scheduler.
    """
    scheduler = check_scheduler(scheduler)
    workers = check_workers(workers)
    if scheduler == "serial":
        return SerialEngine()
    if scheduler in (None, "processes"):
        if workers == 1 and scheduler is None:
            return SerialEngine()
        return LocalEngine(workers)
    return DaskEngine(scheduler, workers)


def run_tasks(func: Callable[[dict], dict], tasks: list, engine: Engine,
              on_result: Optional[Callable[[int, object], None]] = None) -> list:
    """Run all ``tasks``; call ``on_result(i, result)`` as each finishes; return results in order."""
    out = [None] * len(tasks)
    for i, res in engine.run(func, list(tasks)):
        out[i] = res
        if on_result is not None:
            on_result(i, res)
    return out
