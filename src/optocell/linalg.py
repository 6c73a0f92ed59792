"""Sparse SPD factorizations, reused across solves.

``factorize(A)`` returns a solver object with ``solve(b)`` for vectors or blocks of right-hand
sides. Backends, in order of preference:

* ``cholespy`` (optional extra ``optocell[fast]``): sparse Cholesky (CHOLMOD-style supernodal,
  with fill-reducing ordering);
* ``scipy``: ``scipy.sparse.linalg.splu`` with COLAMD ordering (always available).

Set ``OPTOCELL_SOLVER=scipy`` to force the fallback.
"""

from __future__ import annotations

import logging
import os

import numpy as np

from .scipy_import import prime_scipy

__all__ = ["available_backends", "factorize"]

prime_scipy()  # scipy without numpy's tool modules (start-up time)
import scipy.sparse as sp  # noqa: E402

log = logging.getLogger(__name__)


class _ScipyLU:
    backend = "scipy-splu-colamd"

    def __init__(self, A: sp.spmatrix):
        from scipy.sparse.linalg import splu  # imported here: a warm reduced run never factorizes

        self._lu = splu(sp.csc_matrix(A), permc_spec="COLAMD")
        self.n = A.shape[0]

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self._lu.solve(np.asarray(b, dtype=float))


class _Cholespy:
    backend = "cholespy"

    def __init__(self, A: sp.spmatrix):
        import cholespy

        C = sp.coo_matrix(A)
        self.n = A.shape[0]
        self._s = cholespy.CholeskySolverD(self.n, C.row.astype(np.int32), C.col.astype(np.int32),
                                           C.data.astype(np.float64), cholespy.MatrixType.COO)

    def solve(self, b: np.ndarray) -> np.ndarray:
        b = np.ascontiguousarray(b, dtype=np.float64)
        x = np.zeros_like(b)
        self._s.solve(b, x)
        return x


def available_backends() -> list[str]:
    out = []
    try:
        import cholespy  # noqa: F401

        out.append("cholespy")
    except ImportError:
        pass
    out.append("scipy")
    return out


def factorize(A: sp.spmatrix, backend: str | None = None):
    """Factorize the SPD matrix ``A`` once; the result's ``solve(b)`` is reused."""
    backend = backend or os.environ.get("OPTOCELL_SOLVER") or "auto"
    if backend in ("auto", "cholespy"):
        try:
            return _Cholespy(A)
        except ImportError:
            if backend == "cholespy":
                raise ImportError("the cholespy backend needs the optional extra: pip install 'optocell[fast]'") from None
            log.debug("cholespy not installed; using scipy splu")
    return _ScipyLU(A)
