"""optocell.csr (issue 22.3): the disk cache's matrices without scipy give scipy's bits (sums,
scalings, products); a warm `simulate` whose operators and reduced model come from the cache
imports no scipy at all and writes the same numbers as a run that assembles."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import scipy.sparse as sp

from optocell.csr import CSR, as_scipy

SIM = ["simulate", "--pattern", "disc", "--area", "300", "--lp", "3.75", "--sigma-back", "3.9", "--motor", "isotropic",
       "--model", "kelvin-voigt", "--t-start", "-20", "--t-end", "200", "--dt", "2", "--mesh-size", "2"]


def _csr(M) -> CSR:
    M = sp.csr_matrix(M)
    return CSR(M.data, M.indices, M.indptr, M.shape)


def _same(a: CSR, b) -> bool:
    b = sp.csr_matrix(b)
    return (a.shape == b.shape and np.array_equal(a.indptr, b.indptr) and np.array_equal(a.indices, b.indices)
            and np.array_equal(a.data, b.data))


@pytest.fixture()
def mats():
    rng = np.random.default_rng(3)
    A = sp.random(60, 60, density=0.15, random_state=1, format="csr") + sp.eye(60, format="csr")
    A.sum_duplicates()
    S = sp.csr_matrix(A.multiply(sp.random(60, 60, density=0.5, random_state=2) > 0))  # a sub-pattern of A
    S.sum_duplicates()
    B = sp.random(60, 60, density=0.1, random_state=4, format="csr")  # another pattern
    B.sum_duplicates()
    return A, S, B, rng


def test_sums_and_scalings_are_scipys_bits(mats):
    A, S, B, _ = mats
    lam, mu = 0.123456789, 7.654321
    assert _same(lam * _csr(A) + mu * _csr(A), (lam * A + mu * A).tocsr())  # same pattern (K_lam + K_mu)
    assert _same(_csr(A) + 3.3 * _csr(S), (A + 3.3 * S).tocsr())  # a sub-pattern (K + Y M_adh)
    assert _same(_csr(B) + _csr(A), (B + A).tocsr())  # different patterns
    assert _same(_csr(A) + (-1.0) * _csr(A), (A - A).tocsr()) and (_csr(A) - _csr(A)).nnz == 0  # zeros dropped
    assert _same(_csr(S) + (-1.0) * _csr(S) + _csr(A), ((S - S) + A).tocsr())
    assert _same((np.float64(2.5) * _csr(A)).tocsr(), 2.5 * A)  # numpy scalars defer to the class


def test_products_are_scipys_bits_without_scipy(mats):
    A, S, B, rng = mats
    x, X = rng.standard_normal(60), rng.standard_normal((60, 7))
    for M in (A, S, B, (A + 2.0 * S).tocsr()):
        C = _csr(M)
        assert np.array_equal(C.numpy_matmul(x), M @ x)
        assert np.array_equal(C.numpy_matmul(X), M @ X)
        assert np.array_equal(C @ x, M @ x)
    with pytest.raises(ValueError, match="dimension mismatch"):
        _csr(A).numpy_matmul(np.ones(59))


def test_other_uses_are_scipys_matrix(mats):
    A, *_ = mats
    C = _csr(A)
    assert isinstance(as_scipy(C), sp.csr_matrix) and as_scipy(A) is A
    assert np.array_equal(C.diagonal(), A.diagonal()) and _same(_csr(C.tocsc()), A)
    assert np.array_equal(np.ones(60) @ C, np.ones(60) @ A)
    import pickle

    assert _same(pickle.loads(pickle.dumps(C)), A)


def test_cached_operators_are_the_assembled_ones(monkeypatch, tmp_path):
    from optocell import operators
    from optocell.motor import motor_field
    from optocell.params import Model
    from optocell.patterns import disc
    from optocell.mesh import build_mesh
    from optocell.system import System

    monkeypatch.setenv("OPTOCELL_CACHE_DIR", str(tmp_path / "cache"))
    mesh = build_mesh(disc(300.0), 3.0)
    motor = motor_field("y", disc(300.0))
    built = operators.load_or_assemble(mesh, motor)
    loaded = operators.load_or_assemble(mesh, motor)
    assert isinstance(loaded.K_mu, CSR) and not isinstance(built.K_mu, CSR)
    s1, s2 = System(disc(300.0), Model(lp=3.75), built), System(disc(300.0), Model(lp=3.75), loaded)
    for name in ("K", "M_Y", "A"):
        assert _same(getattr(s2, name), getattr(s1, name)), name
    V = np.random.default_rng(0).standard_normal((s1.n_dofs, 5))
    assert np.array_equal(s2.A.numpy_matmul(V), s1.A @ V)
    P1, _ = built.adhesive_quadrature  # built and stored
    P2, _ = loaded.adhesive_quadrature  # from the disk cache
    assert isinstance(P2, CSR) and _same(P2, P1)
    assert np.array_equal(P2.numpy_matmul(V), P1 @ V)


def test_a_warm_simulate_imports_no_scipy_and_writes_the_same_numbers(tmp_path):
    code = ("import contextlib, io, json, sys\n"
            "from optocell.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            f"    rc = main({SIM + ['--out', str(tmp_path / 'o'), '--json', '--overwrite']!r})\n"
            "print(json.dumps({'rc': rc, 'scipy': sorted(m for m in sys.modules if m.startswith('scipy'))[:3]}))")
    env = {**os.environ, "MPLBACKEND": "Agg", "OPTOCELL_CACHE_DIR": str(tmp_path / "cache")}
    csv = []
    for i in range(2):
        r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        got = json.loads(r.stdout.strip().splitlines()[-1])
        assert got["rc"] == 0 and (got["scipy"] == []) == (i == 1), got
        csv.append((tmp_path / "o" / "energy.csv").read_bytes())
    assert csv[0] == csv[1]
