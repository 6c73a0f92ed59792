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

from .scipy_import import sparse_module

__all__ = ["available_backends", "factorize"]

log = logging.getLogger(__name__)


class _ScipyLU:
    backend = "scipy-splu-colamd"

    def __init__(self, A: "scipy.sparse.spmatrix"):
        sp = sparse_module()  # imported here: a warm reduced run never factorizes (nor imports scipy)
        from scipy.sparse.linalg import splu

        self._lu = splu(sp.csc_matrix(A), permc_spec="COLAMD")
        self.n = A.shape[0]

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self._lu.solve(np.asarray(b, dtype=float))


class _Cholespy:
    backend = "cholespy"

    def __init__(self, A: "scipy.sparse.spmatrix"):
        import cholespy

        C = sparse_module().coo_matrix(A)
        self.n = A.shape[0]
        self._s = cholespy.CholeskySolverD(self.n, C.row.astype(np.int32), C.col.astype(np.int32),
                                           C.data.astype(np.float64), cholespy.MatrixType.COO)

    def solve(self, b: np.ndarray) -> np.ndarray:
        b = np.ascontiguousarray(b, dtype=np.float64)
        x = np.zeros_like(b)
        self._s.solve(b, x)
        return x


def available_backends() -> list[str]:
    """The solver backends :func:`factorize` can use, preferred first. cholespy counts when it is
    installed (found on the path; loaded only when a factorization needs it: importing its
    extension for a record cost 17-130 ms of a warm command on the loaded 2-core EPYC)."""
    import importlib.util
    import sys

    out = []
    if "cholespy" in sys.modules or importlib.util.find_spec("cholespy") is not None:
        out.append("cholespy")
    out.append("scipy")
    return out


def factorize(A: "scipy.sparse.spmatrix", backend: str | None = None):
    """Factorize the SPD matrix ``A`` once; the result's ``solve(b)`` is reused."""
    from .csr import as_scipy

    A = as_scipy(A)  # a numpy CSR of the disk cache (optocell.csr): the solvers take scipy's
    backend = backend or os.environ.get("OPTOCELL_SOLVER") or "auto"
    if backend in ("auto", "cholespy"):
        try:
            return _Cholespy(A)
        except ImportError:
            if backend == "cholespy":
                raise ImportError("the cholespy backend needs the optional extra: pip install 'optocell[fast]'") from None
            log.debug("cholespy not installed; using scipy splu")
    return _ScipyLU(A)
