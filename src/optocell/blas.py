"""Limiting the BLAS thread pools (one implementation for the solvers and the batch engines).

:func:`single_thread_blas` wraps the reduced model's many small level-1/2 BLAS calls, where
OpenBLAS's thread start-up dominates (measured on the project's 2-core machine under load: one
15k-vector norm takes 1.6 ms with 2 threads, 2 µs with 1). :class:`blas_threads` limits a
whole task (the batch engines run every task under ``blas_threads(1)``, so that serial and
worker results agree bit for bit). Importing this module imports no numpy (the batch
workers import it first).
"""

from __future__ import annotations

import logging
import os
import sys

__all__ = ["single_thread_blas", "blas_threads"]

log = logging.getLogger(__name__)

_controller = None  # (scipy.linalg loaded when scanned, ThreadpoolController)
_ENV = "OPENBLAS_NUM_THREADS"


def _scipy_blas_loaded() -> bool:
    return "scipy.linalg" in sys.modules


def _threadpool_controller():
    """The process's cached ``threadpoolctl.ThreadpoolController`` (None if unavailable).

    It scans the BLAS libraries loaded when it is made; scipy's own OpenBLAS is not loaded for
    it (importing scipy.linalg cost 0.1-0.3 s of a warm ``optocell simulate``, which never uses
    it): a library not loaded yet is limited through the environment instead (see
    :class:`blas_threads`), and the scan is redone once scipy.linalg has been imported."""
    global _controller
    if _controller is None or _controller[0] != _scipy_blas_loaded():
        try:
            from threadpoolctl import ThreadpoolController
        except ImportError:  # pragma: no cover - threadpoolctl is a dependency
            return None
        import numpy  # noqa: F401  (load numpy's BLAS before scanning)

        _controller = (_scipy_blas_loaded(), ThreadpoolController())
    return _controller[1]


def single_thread_blas():
    """Context manager limiting BLAS to one thread (see the module docstring)."""
    return blas_threads(1)


_SET_NAMES = ("openblas_set_num_threads", "scipy_openblas_set_num_threads64_", "scipy_openblas_set_num_threads",
              "openblas_set_num_threads64_")
_GET_NAMES = ("openblas_get_num_threads", "scipy_openblas_get_num_threads64_", "scipy_openblas_get_num_threads",
              "openblas_get_num_threads64_")


def _openblas_handles() -> list:
    """(get, set) function pairs of every OpenBLAS loaded in this process (Linux; else none)."""
    import ctypes

    paths = set()
    try:
        with open("/proc/self/maps", encoding="utf-8", errors="replace") as f:
            for line in f:
                parts = line.split()
                if len(parts) >= 6 and "openblas" in parts[-1].lower() and ".so" in parts[-1]:
                    paths.add(parts[-1])
    except OSError:
        return []
    out = []
    for p in sorted(paths):
        try:
            lib = ctypes.CDLL(p)
        except OSError:
            continue
        get = next((getattr(lib, n) for n in _GET_NAMES if hasattr(lib, n)), None)
        set_ = next((getattr(lib, n) for n in _SET_NAMES if hasattr(lib, n)), None)
        if get is not None and set_ is not None:
            get.restype = ctypes.c_int
            out.append((get, set_))
    return out


class blas_threads:
    """Context manager: limit the BLAS thread pools of this process to ``n`` threads.

    Uses ``threadpoolctl`` when installed, else OpenBLAS' own ``*_set_num_threads`` found in the
    loaded libraries. The serial engine runs under ``blas_threads(1)`` so that its floating-point
    reductions are the same as in the one-thread workers (same results, bit for bit).
    A BLAS first loaded inside the block (scipy's, when scipy.linalg is imported there) starts
    with ``n`` threads (``OPENBLAS_NUM_THREADS`` is set for the block) and keeps them after it.
    """

    def __init__(self, n: int = 1):
        self.n = int(n)
        self._undo = None

    def __enter__(self):
        # an OpenBLAS loaded inside the block (scipy's, on first use) starts with n threads
        self._env = os.environ.get(_ENV)
        if not _scipy_blas_loaded():
            os.environ[_ENV] = str(self.n)
        try:
            ctl = _threadpool_controller()
            if ctl is not None:
                self._undo = ctl.limit(limits=self.n, user_api="blas").restore_original_limits
                return self
        except Exception:
            pass
        try:
            import ctypes

            import numpy  # noqa: F401  (load numpy's BLAS before looking for it)

            handles = _openblas_handles()
            saved = [(setter, int(getter())) for getter, setter in handles]
            for setter, _ in saved:
                setter(ctypes.c_int(self.n))
            self._undo = lambda: [setter(ctypes.c_int(k)) for setter, k in saved]
        except Exception as exc:  # pragma: no cover - no way to limit: results may differ in the last bits
            log.debug("cannot limit BLAS threads: %s", exc)
        return self

    def __exit__(self, *exc):
        if self._env is None:
            os.environ.pop(_ENV, None)
        else:
            os.environ[_ENV] = self._env
        if self._undo is not None:
            self._undo()
            self._undo = None
