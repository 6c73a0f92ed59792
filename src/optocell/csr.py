"""Sparse matrices of the disk cache without importing scipy (a start-up cost, never a result).

A warm command takes its operators and reduced model from the disk cache; what it still does
with the matrices is scale and add them (K = λ K_lam + μ K_mu, A = K + Y M_adh) and multiply
them with a few vectors (the reduced model's check that the stored K V, A V belong to this
system). Importing ``scipy.sparse`` for that was 0.2-0.3 s of a 0.75-s warm ``simulate`` on
the 2-core EPYC (issue 22.3). :class:`CSR` does these three operations with numpy and gives
**the same bits** as scipy: scalar × matrix multiplies the data; the sum of two canonical
matrices (sorted, duplicate-free column indices, as scipy's ``sum_duplicates`` leaves them)
is merged entry by entry like scipy's ``csr_binop_csr_canonical`` (a + b where both have an
entry, the entry itself where one has it, zeros of the result dropped); ``M @ x`` sums each
row's products in index order from 0.0 like scipy's ``csr_matvec``/``csr_matvecs``
(``numpy.bincount`` accumulates in input order). When scipy is already imported, ``@`` uses
scipy's own product (the same numbers, faster). Anything else (``tocsc``, ``diagonal``,
``T``, passing it to a scipy function after :func:`as_scipy`) builds the scipy matrix once
and delegates to it.
"""

from __future__ import annotations

import sys

import numpy as np


class CSR:
    """An n×m CSR matrix held as numpy arrays (see the module docstring)."""

    __array_ufunc__ = None  # numpy scalars and arrays defer their operators to this class

    def __init__(self, data, indices, indptr, shape):
        self.data, self.indices, self.indptr = np.asarray(data), np.asarray(indices), np.asarray(indptr)
        self.shape = (int(shape[0]), int(shape[1]))
        self._scipy = None

    # -- what numpy does itself --------------------------------------------------------------
    ndim = 2

    @property
    def dtype(self):
        return self.data.dtype

    @property
    def nnz(self) -> int:
        return int(self.indptr[-1])

    def _rows(self) -> np.ndarray:
        return np.repeat(np.arange(self.shape[0], dtype=np.int64), np.diff(self.indptr))

    def _keys(self) -> np.ndarray:
        return self._rows() * self.shape[1] + self.indices.astype(np.int64)

    def canonical(self) -> bool:
        """Sorted, duplicate-free column indices in every row (scipy's canonical format)."""
        return bool(np.all(np.diff(self._keys()) > 0))

    def __mul__(self, other):
        if np.isscalar(other):
            return CSR(self.data * other, self.indices, self.indptr, self.shape)
        return self.scipy() * other

    __rmul__ = __mul__

    def __add__(self, other):
        if not (isinstance(other, CSR) and other.shape == self.shape and self.canonical() and other.canonical()):
            return self.scipy() + (other.scipy() if isinstance(other, CSR) else other)
        if np.array_equal(self.indptr, other.indptr) and np.array_equal(self.indices, other.indices):
            return _dropping_zeros(self.data + other.data, self.indices, self.indptr, self.shape)  # K_lam + K_mu
        ka, kb = self._keys(), other._keys()
        big, small, kbig, ksmall = (self, other, ka, kb) if len(ka) >= len(kb) else (other, self, kb, ka)
        pos = np.searchsorted(kbig, ksmall)
        if np.all(pos < len(kbig)) and np.array_equal(kbig[np.minimum(pos, len(kbig) - 1)], ksmall):
            vals = big.data.astype(np.result_type(big.data, small.data), copy=True)  # K + M_Y: M_adh within K
            vals[pos] += small.data
            return _dropping_zeros(vals, big.indices, big.indptr, self.shape)
        keys = np.union1d(ka, kb)
        vals = np.zeros(len(keys), dtype=np.result_type(self.data, other.data))
        vals[np.searchsorted(keys, ka)] += self.data
        vals[np.searchsorted(keys, kb)] += other.data
        rows, cols = np.divmod(keys, self.shape[1])
        indptr = np.zeros(self.shape[0] + 1, dtype=self.indptr.dtype)
        np.cumsum(np.bincount(rows, minlength=self.shape[0]), out=indptr[1:])
        return _dropping_zeros(vals, cols.astype(self.indices.dtype), indptr, self.shape)

    __radd__ = __add__

    def __matmul__(self, x):
        if self._scipy is not None or "scipy.sparse" in sys.modules:
            return self.scipy() @ x
        return self.numpy_matmul(x)

    def numpy_matmul(self, x):
        """``self @ x`` with numpy (bit-identical to scipy's product; see the module docstring)."""
        x = np.asarray(x)
        if x.ndim == 1:
            return self._matvec(x)
        return np.column_stack([self._matvec(x[:, j]) for j in range(x.shape[1])]) if x.ndim == 2 \
            else self.scipy() @ x

    def _matvec(self, x: np.ndarray) -> np.ndarray:
        if x.shape != (self.shape[1],):
            raise ValueError(f"dimension mismatch: {self.shape} @ {x.shape}")
        prod = self.data * x[self.indices]
        if np.iscomplexobj(prod):
            return self.scipy() @ x
        return np.bincount(self._rows(), weights=prod, minlength=self.shape[0]).astype(
            np.result_type(self.data, x), copy=False)

    def __rmatmul__(self, x):
        return x @ self.scipy()

    def __neg__(self):
        return CSR(-self.data, self.indices, self.indptr, self.shape)

    def __sub__(self, other):
        return self.scipy() - as_scipy(other)

    def __rsub__(self, other):
        return as_scipy(other) - self.scipy()

    def __truediv__(self, other):
        return self.scipy() / as_scipy(other)

    def tocsr(self, copy: bool = False) -> "CSR":
        return CSR(self.data.copy(), self.indices.copy(), self.indptr.copy(), self.shape) if copy else self

    # -- everything else: scipy's matrix --------------------------------------------------------
    def scipy(self):
        """The same matrix as ``scipy.sparse.csr_matrix`` (built once; imports scipy)."""
        if self._scipy is None:
            from .scipy_import import sparse_module

            self._scipy = sparse_module().csr_matrix((self.data, self.indices, self.indptr), shape=self.shape)
        return self._scipy

    def __getattr__(self, name):
        if name.startswith("__") or name in ("_scipy", "data", "indices", "indptr", "shape"):
            raise AttributeError(name)
        return getattr(self.scipy(), name)

    def __getstate__(self):
        return {"data": self.data, "indices": self.indices, "indptr": self.indptr, "shape": self.shape}

    def __setstate__(self, state):
        self.__init__(state["data"], state["indices"], state["indptr"], state["shape"])

    def __repr__(self) -> str:
        return f"<{self.shape[0]}x{self.shape[1]} CSR (numpy) with {self.nnz} stored elements>"


def _dropping_zeros(vals, indices, indptr, shape) -> CSR:
    """The CSR matrix of ``vals`` without its zero entries (scipy drops the zeros of a sum)."""
    keep = vals != 0
    if bool(np.all(keep)):
        return CSR(vals, indices, indptr, shape)
    rows = np.repeat(np.arange(shape[0], dtype=np.int64), np.diff(indptr))
    counts = np.bincount(rows[keep], minlength=shape[0])
    new_ptr = np.zeros_like(indptr)
    np.cumsum(counts, out=new_ptr[1:])
    return CSR(vals[keep], indices[keep], new_ptr, shape)


def as_scipy(M):
    """``M`` as a scipy sparse matrix when it is a :class:`CSR` (else ``M`` itself)."""
    return M.scipy() if isinstance(M, CSR) else M


__all__ = ["CSR", "as_scipy"]
