"""Exact reduced-order time stepping.

For a fixed mesh, foundation and motor field every law is linear and time invariant and the
load is F(t) = Σ_j T_j(t) f_j with one or two fixed spatial fields f_j (background motor load,
and the PA-region load for local activation). So u(t) stays in the Krylov space of
S = A^{-1} K built from b_j = A^{-1} f_j, and everything diagonalises in the A-orthonormal Ritz
basis of that space (K φ_i = κ_i A φ_i): A → I, K → diag κ, M_Y → diag(1-κ), and the strain
energy form M_E = (Y/Y_s) M_Y → (Y/Y_s) diag(1-κ). Each law becomes one scalar recursion per
mode (the very backward-Euler rule of the full model, see :mod:`optocell.laws`).

The basis is built by Lanczos in the A inner product with full re-orthogonalisation (one
factorization of A, one solve per basis vector). It is grown until, for every backward-Euler
shift the protocol needs (z = dt/τ for Kelvin-Voigt, etc.) and for the static solve, the
Galerkin residual of (K + zA) x = f_j in the full space is below ``rtol`` — a protocol-aware
a-posteriori check, so the model never silently degrades; it is extended when a new shift asks
for more. Agreement with full FE time stepping is tested to ≤ 1e-8 relative in U_s(t).

Determinism. The Lanczos vectors are nested and their sequence does not depend on how (or for
whom) the basis grew, so the first s vectors are the same in every process. Each (law, τ, dt,
number of loads) uses the smallest size of a fixed ladder (multiples of ``LADDER``) that passes
its checks at that size: the shift residuals and the full-space trajectory residual of a
*canonical* load history (steps of every load field, see :func:`canonical_tensions`), both
functions of the system and of (law, τ, dt) only. A basis grown further for another law or
step size, in this process or one loaded from the disk cache, therefore gives every evaluation
exactly the numbers of a cold process (tests/test_reduced_determinism.py). The first run of a
(law, τ, dt) is also checked along its own trajectory at that size; only if that fails (a load
history harder than the canonical steps) does its size grow further, with a warning, and then
the numbers of later runs of that (law, τ, dt) depend on which protocol came first.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from .laws import canonical_integrator, get_law

log = logging.getLogger(__name__)

__all__ = ["ReducedModel", "ReducedModelError", "ModalSet", "build_reduced_model", "load_fields", "canonical_window",
           "canonical_tensions", "STATE_VERSION", "DEFAULT_RTOL", "MAX_BASIS", "LADDER"]

DEFAULT_RTOL = 1e-11
MAX_BASIS = 400
#: version of :meth:`ReducedModel.to_state` (bump when the state or the basis algorithm changes:
#: stored states of another version are refused by :meth:`ReducedModel.from_state`)
STATE_VERSION = 2
LADDER = 8  #: basis sizes tried for a law: LADDER, 2 LADDER, ... (capped at breakdown / MAX_BASIS)


def canonical_window(law, tau: float, dt: float, n_steps: int) -> int:
    """Steps of the canonical check of a (law, τ, dt) for runs of ``n_steps`` steps (run-in
    included): 64 and at least 10 τ (at most 4096) for the solids, whose trajectory error does not
    grow with time; for the fluids, which creep without bound (their error grows with the length
    of the run), also at least ``n_steps``, rounded up to 4 significant bits (m 2^e, 8 ≤ m < 16:
    at most 12.5 % longer, so a run gets hardly more modes than it needs, and runs of similar
    length share one check)."""
    n = int(min(4096, max(64, math.ceil(10.0 * tau / dt))))
    if get_law(law).fluid:
        k = max(int(n_steps), 1)
        e = max(k.bit_length() - 4, 0)
        n = max(n, -(-k >> e) << e)
    return n


def canonical_tensions(n_loads: int, window: int) -> tuple:
    """(tensions (window + 1, J), sampled steps): the load history of the size check.

    Load 0 steps from 1 to 2 at the first step (the solids start in equilibrium under 1, the
    fluids from rest after the default run-in); load 1 (local PA) is switched on at a third of
    the window and off at two thirds. The residual is sampled at the 24 steps after every switch
    (where the fast modes are excited) and at 32 steps spread over the run (the last included).
    """
    n = int(window) + 1
    T = np.ones((n, n_loads))
    T[1:, 0] = 2.0
    events = [1]
    if n_loads > 1:
        a, b = n // 3, (2 * n) // 3
        T[:, 1:] = 0.0
        T[a:b, 1:] = 1.0
        events += [a, b]
    idx = [np.arange(e, min(e + 24, n)) for e in events] + [np.linspace(1, n - 1, 32).astype(int)]
    return T, np.unique(np.concatenate(idx))


def _a_orthonormalize(w, V, AV, A):
    """Orthogonalize w against V in the A inner product.

    Returns (w, Aw, norm_after, norm_before); repeats Gram-Schmidt while a pass removes more
    than half of the vector ("twice is enough"), at most four passes.
    """
    Aw = A @ w
    before = math.sqrt(max(float(w @ Aw), 0.0))
    nrm = before
    for _ in range(4):
        if not V.shape[1]:
            break
        h = AV.T @ w
        w = w - V @ h
        Aw = Aw - AV @ h
        new = math.sqrt(max(float(w @ Aw), 0.0))
        done = new > 0.5 * nrm
        nrm = new
        if done:
            break
    Aw = A @ w  # recompute exactly for the stored A V
    nrm = math.sqrt(max(float(w @ Aw), 0.0))
    return w, Aw, nrm, before


@dataclass(frozen=True, eq=False)
class ModalSet:
    """Ritz modes of the first ``size`` vectors of a Krylov basis."""

    size: int
    kappa: np.ndarray  # (size,) K φ = κ A φ
    Q: np.ndarray  # (size, size) Ritz vectors in the basis: Φ = V[:, :size] Q
    g: np.ndarray  # (size, J) modal loads


def _check_products(V, KV, AV, K, A) -> None:
    """Stored K V, A V must be this system's operators times the basis (one random probe each)
    and the basis A-orthonormal (V^T A V = I to 1e-8); else :class:`ValueError`."""
    x = np.random.default_rng(12345).standard_normal(V.shape[1])
    Vx = V @ x
    for name, M, MV in (("K", K, KV), ("A", A, AV)):
        ref = M @ Vx
        if not np.linalg.norm(MV @ x - ref) <= 1e-10 * max(np.linalg.norm(ref), 1e-300):
            raise ValueError(f"stored {name} V is not this system's {name} times the basis")
    err = float(np.max(np.abs(V.T @ AV - np.eye(V.shape[1]))))
    if not err <= 1e-8:
        raise ValueError(f"stored basis is not A-orthonormal for this system (max |V^T A V - I| = {err:.1e})")


class ReducedModelError(RuntimeError):
    """The reduced model cannot reach its accuracy target for this protocol."""


class ReducedModel:
    """Ritz-mode model of one :class:`~optocell.system.System` for its load fields."""

    def __init__(self, system, loads: np.ndarray, rtol: float = DEFAULT_RTOL, *, state: "dict | None" = None):
        """The model of ``system`` for ``loads`` (n, J): built by Lanczos, or, with ``state``
        (from :meth:`to_state`), restored from it and checked against the system's operators
        (a state that does not belong to them raises :class:`ValueError`)."""
        self.system = system
        self.rtol = rtol
        self.K = system.K
        self.A = system.A
        loads = np.atleast_2d(np.asarray(loads, dtype=float).T).T  # (n, J)
        self.loads = loads
        self._sets: dict = {}
        if state is not None:
            self._set_state(state)
            self._modes()
            return
        n = loads.shape[0]
        self._cap = 64
        self._m = 0
        self._Vbuf = np.zeros((n, self._cap), order="F")
        self._KVbuf = np.zeros((n, self._cap), order="F")
        self._AVbuf = np.zeros((n, self._cap), order="F")
        self._queue: list = []
        self.checked_shifts: set = set()
        self.trusted: dict = {}  # run_key (law, τ, dt, J, canonical window) -> basis size (size_for)
        self.traj_rtol = 1e-8
        self.breakdown = False
        for j in range(loads.shape[1]):
            b = self.solver.solve(loads[:, j])
            self._add(b, seed=True)
        self._extend(8)
        self._modes()

    @property
    def solver(self):
        """The static factorization of A (made on first need: a restored model may never need it)."""
        return self.system.static_solver

    # -- state (serialisation) ------------------------------------------------------
    def to_state(self) -> dict:
        """Everything that determines this model, as a plain dict of arrays and scalars (versioned,
        :data:`STATE_VERSION`): the basis V with K V and A V exactly as built (so the Ritz modes of
        a restored model are bit-identical to those of this one), the unexpanded Krylov queue, the
        verified shifts and the trusted sizes of the runs (law, τ, dt, J, window) checked so far."""
        return {
            "version": STATE_VERSION,
            "V": np.ascontiguousarray(self._V), "KV": np.ascontiguousarray(self._KV),
            "AV": np.ascontiguousarray(self._AV),
            "queue": np.asarray(self._queue, dtype=np.int64),
            "shifts": np.asarray(sorted(float(z) for z in self.checked_shifts), dtype=float),
            "trusted": [[list(k), int(size)] for k, size in self.trusted.items()],
            "breakdown": bool(self.breakdown), "traj_rtol": float(self.traj_rtol), "rtol": float(self.rtol),
        }

    @classmethod
    def from_state(cls, system, loads: np.ndarray, state: dict) -> "ReducedModel":
        """The model of :meth:`to_state`'s ``state`` for ``system`` and ``loads``, checked (a
        random probe) to be built from this system's K and A, A-orthonormal to 1e-8 and of
        version :data:`STATE_VERSION`; else :class:`ValueError`. The Ritz modes are recomputed
        from the basis (they follow the current code); the static factorization is made only
        when the basis has to grow."""
        return cls(system, loads, float(state.get("rtol", DEFAULT_RTOL)), state=state)

    def _set_state(self, z: dict) -> None:
        if z.get("version") != STATE_VERSION:
            raise ValueError(f"reduced model state version {z.get('version')!r}, this optocell reads {STATE_VERSION}")
        V = np.asarray(z["V"], dtype=float)
        n, m = V.shape
        if n != self.loads.shape[0] or m == 0:
            raise ValueError("stored reduced model does not match the system's size")
        KV, AV = np.asarray(z["KV"], dtype=float), np.asarray(z["AV"], dtype=float)
        if KV.shape != V.shape or AV.shape != V.shape:
            raise ValueError("stored K V / A V do not match the basis")
        _check_products(V, KV, AV, self.K, self.A)
        self._cap, self._m = max(64, m), m
        for name, M in (("_Vbuf", V), ("_KVbuf", KV), ("_AVbuf", AV)):
            buf = np.zeros((n, self._cap), order="F")
            buf[:, :m] = M
            setattr(self, name, buf)
        self._queue = [int(i) for i in z["queue"]]
        if any(i < 0 or i >= m for i in self._queue):
            raise ValueError("stored Krylov queue points outside the basis")
        self.checked_shifts = {float(x) for x in z["shifts"]}
        self.trusted = {tuple(k): int(size) for k, size in z["trusted"]}
        if any(not 0 < size <= m for size in self.trusted.values()):
            raise ValueError("stored trusted basis sizes exceed the basis")
        self.traj_rtol, self.breakdown = float(z["traj_rtol"]), bool(z["breakdown"])

    # -- basis construction ---------------------------------------------------------
    def _add(self, w, seed=False) -> bool:
        w, Aw, nrm, before = _a_orthonormalize(w, self._V, self._AV, self.A)
        # a vector (nearly) inside the span adds nothing but rounding noise: deflate it
        if before == 0.0 or nrm <= 1e-10 * before:
            return False
        v = w / nrm
        Av = Aw / nrm
        Kv = self.K @ v
        if self._m == self._cap:
            self._cap *= 2
            for name in ("_Vbuf", "_KVbuf", "_AVbuf"):
                old = getattr(self, name)
                new = np.zeros((old.shape[0], self._cap), order="F")
                new[:, : self._m] = old[:, : self._m]
                setattr(self, name, new)
        self._Vbuf[:, self._m] = v
        self._AVbuf[:, self._m] = Av
        self._KVbuf[:, self._m] = Kv
        self._m += 1
        self._queue.append(self._m - 1)
        return True

    @property
    def _V(self):
        return self._Vbuf[:, : self._m]

    @property
    def _KV(self):
        return self._KVbuf[:, : self._m]

    @property
    def _AV(self):
        return self._AVbuf[:, : self._m]

    def _extend(self, count: int) -> None:
        added = 0
        while added < count and self._queue and self._V.shape[1] < MAX_BASIS:
            j = self._queue.pop(0)
            w = self.solver.solve(self._KV[:, j])
            if self._add(w):
                added += 1
        if not self._queue:
            self.breakdown = True  # invariant subspace found: the model is exact

    def _ritz(self, size: int):
        """Ritz modes (κ, Q, g) of the first ``size`` basis vectors (K φ = κ A φ, A-orthonormal).

        The generalized problem Kr q = κ G q is reduced with the Cholesky factor G = L Lᵀ (as
        LAPACK's sygv does) and solved with numpy: G ≈ I here (the basis is A-orthonormal), and
        a warm run that loads the model from the disk cache then never imports scipy.linalg."""
        V, KV, AV = self._V[:, :size], self._KV[:, :size], self._AV[:, :size]
        Kr = V.T @ KV
        Kr = 0.5 * (Kr + Kr.T)
        G = V.T @ AV  # ≈ I; the generalized problem keeps Φ exactly A-orthonormal
        G = 0.5 * (G + G.T)
        L = np.linalg.cholesky(G)
        C = np.linalg.solve(L, np.linalg.solve(L, Kr).T)  # L⁻¹ Kr L⁻ᵀ
        kappa, Y = np.linalg.eigh(0.5 * (C + C.T))
        Q = np.linalg.solve(L.T, Y)
        g = (V @ Q).T @ self.loads  # (size, J) modal loads φ_i · f_j
        return ModalSet(size, np.clip(kappa, 0.0, 1.0), Q, g)

    def _modes(self) -> None:
        full = self._ritz(self.m)
        self.kappa, self.Q, self.g = full.kappa, full.Q, full.g
        self._full_set = full
        self._Phi = None

    def modal_set(self, size: int) -> "ModalSet":
        """The Ritz modes of the first ``size`` basis vectors (the basis is nested: a law keeps
        its modes, bit for bit, when the basis grows for another law)."""
        size = min(int(size), self.m)
        if size not in self._sets:
            self._sets[size] = self._full_set if size == self._full_set.size else self._ritz(size)
        return self._sets[size]

    @property
    def m(self) -> int:
        return self._V.shape[1]

    @property
    def Phi(self) -> np.ndarray:
        """Ritz vectors (n, m), A-orthonormal."""
        if self._Phi is None:
            self._Phi = self._V @ self.Q
        return self._Phi

    def phi(self, modes: "ModalSet | None" = None) -> np.ndarray:
        """Ritz vectors (n, size) of ``modes`` (default: all, :attr:`Phi`)."""
        if modes is None:
            return self.Phi
        key = ("phi", modes.size)
        if key not in self._sets:
            self._sets[key] = self._V[:, : modes.size] @ modes.Q
        return self._sets[key]

    def quadrature_values(self, modes: "ModalSet | None" = None) -> np.ndarray:
        """Φ at the adhesive quadrature points, (2 nq, size) (x rows, then y; cached per mode set).

        Stored column-major: the F_tot sums (:mod:`optocell.modalforce`) multiply blocks of its
        rows from the left, which then read contiguous memory."""
        size = self.m if modes is None else min(modes.size, self.m)
        key = ("quadrature", size)
        if key not in self._sets:
            P, _ = self.system.ops.adhesive_quadrature
            self._sets[key] = np.asfortranarray(P @ self.phi(modes))
        return self._sets[key]

    # -- a-posteriori check ---------------------------------------------------------
    def residual(self, z: float, size: "int | None" = None) -> float:
        """max_j ‖f_j - (K + zA) V y_j‖ / ‖f_j‖ for the Galerkin solution y_j (z = inf: static),
        with the first ``size`` basis vectors (default: all)."""
        m = self.m if size is None else min(int(size), self.m)
        V, KV, AV = self._V[:, :m], self._KV[:, :m], self._AV[:, :m]
        Kr = V.T @ KV
        worst = 0.0
        for j in range(self.loads.shape[1]):
            f = self.loads[:, j]
            fr = V.T @ f
            if math.isinf(z):
                y = fr  # A-orthonormal: V^T A V = I
                r = f - AV @ y
            else:
                y = np.linalg.solve(Kr + z * np.eye(m), fr)
                r = f - KV @ y - z * (AV @ y)
            worst = max(worst, float(np.linalg.norm(r) / max(np.linalg.norm(f), 1e-300)))
        return worst

    # -- the basis size of a (law, τ, dt): a function of these inputs only -------------
    def _grow_to(self, size: int) -> None:
        """Extend the basis to ``size`` vectors (fewer at breakdown or MAX_BASIS)."""
        m0 = self.m
        while self.m < min(size, MAX_BASIS) and self._queue:
            self._extend(min(size, MAX_BASIS) - self.m)
        if self.m != m0:
            self._modes()

    def _next_size(self, size: int) -> int:
        """The ladder size after ``size`` (the basis grown to it), or ``size`` if it cannot grow."""
        self._grow_to((size // LADDER + 1) * LADDER)
        return min((size // LADDER + 1) * LADDER, self.m)

    def shift_size(self, z: float) -> int:
        """Smallest ladder size whose Galerkin residual at shift ``z`` is ≤ ``rtol``."""
        key = ("shift", z if math.isinf(z) else round(float(z), 12))
        if key not in self._sets:
            self._grow_to(LADDER)
            size = min(LADDER, self.m)
            while (res := self.residual(z, size)) > self.rtol:
                nxt = self._next_size(size)
                if nxt == size:
                    if self.breakdown:  # invariant subspace: the model is exact
                        break
                    raise ReducedModelError(
                        f"reduced model did not converge (residual {res:.2e} at shift {z:g} with {self.m} modes)")
                size = nxt
            log.debug("reduced model: %d modes, residual %.2e at shift %g", size, res, z)
            self._sets[key] = size
        return self._sets[key]

    def run_key(self, law, tau: float, dt: float, n_loads: int, n_steps: int) -> tuple:
        """(law, τ, dt, number of loads, canonical window): what the basis size of a run depends on."""
        lw = get_law(law)
        return (lw.name, round(tau, 12), round(dt, 12), int(n_loads), canonical_window(lw, tau, dt, n_steps))

    def size_for(self, law, tau: float, dt: float, n_loads: int, n_steps: int = 0) -> int:
        """The basis size of a run of ``n_steps`` steps (run-in included): the smallest ladder size
        that passes the shift checks and the trajectory check of :func:`canonical_tensions` (cached
        in :attr:`trusted`; a function of the system and these inputs only, never of history)."""
        lw = get_law(law)
        key = self.run_key(lw, tau, dt, n_loads, n_steps)
        if key not in self.trusted:
            size = max(self.shift_size(z) for z in [math.inf] + list(lw.shifts(tau, dt)))
            T, idx = canonical_tensions(n_loads, key[-1])
            n_run_in = min(int(math.ceil(3.0 * tau / dt - 1e-9)), 20_000) if lw.fluid else 0
            self.trusted[key] = self._checked_size(lw, tau, dt, T, n_run_in, size, idx)
            log.debug("reduced model: %d modes for %s", self.trusted[key], key)
        return self.trusted[key]

    def _checked_size(self, lw, tau, dt, T, n_run_in, size, idx=None) -> int:
        """The smallest ladder size ≥ ``size`` whose backward-Euler trajectory under T has a
        full-space residual ≤ ``traj_rtol`` (at the steps ``idx``; default 32 spread ones)."""
        while True:
            ms = self.modal_set(size)
            c, w = self._integrate(lw, ms, tau, dt, T, n_run_in, "backward-euler", True)
            res = self.trajectory_residual(lw, tau, dt, c, w, T, modes=ms, steps=idx)
            if res <= self.traj_rtol:
                return size
            nxt = self._next_size(size)
            if nxt == size:
                raise ReducedModelError(
                    f"trajectory residual {res:.2e} > {self.traj_rtol:.0e} with {size} modes ({lw.name}, dt={dt:g} s)")
            size = nxt

    # -- time stepping in modal coordinates ----------------------------------------
    def run(self, law, tau: float, dt: float, tensions: np.ndarray, n_run_in: int = 0, check: bool = True,
            with_history: bool = False, integrator: str = "backward-euler"):
        """Modal coordinates c (n_steps, m) for tensions (n_steps, J) on a uniform grid.

        Solids start from the equilibrium under ``tensions[0]``; fluids start at rest and run
        ``n_run_in`` steps under ``tensions[0]`` before the first output.

        The number of modes is that of :meth:`size_for` (a function of the system and of
        (law, τ, dt, number of loads, run length) only). With ``check`` the first run of such a
        key also evaluates the backward-Euler equations of the full FE model along its own
        reduced trajectory at sampled steps; should their relative residual exceed
        ``traj_rtol`` the size grows further (or :class:`ReducedModelError` is raised).
        ``integrator="exact"`` integrates the modal equations exactly for loads linear between
        the grid times (see :mod:`optocell.laws`) in the same, checked, modes.
        ``with_history`` returns ``(c, w)`` with the Maxwell history field w in modal
        coordinates (None for other laws). Coordinates are those of :attr:`Phi` (they, unlike
        the displacements Φ c, depend on how far the basis has grown: :meth:`run_modal` gives
        numbers that do not).
        """
        c, w, ms = self.run_modal(law, tau, dt, tensions, n_run_in, check, with_history, integrator)
        if ms.size < self.m:  # to the coordinates of the current (larger) basis: Q⁻¹ = Qᵀ G
            G = self._V.T @ self._AV[:, : ms.size]
            T = self.Q.T @ (0.5 * (G + (self._V[:, : ms.size].T @ self._AV).T)) @ ms.Q  # (m, size)
            c = c @ T.T
            w = None if w is None else w @ T.T
        return (c, w) if with_history else c

    def energy_trace(self, law, tau: float, dt: float, tensions: np.ndarray, n_run_in: int = 0,
                     integrator: str = "backward-euler") -> np.ndarray:
        """U_s(t) [pJ] for tensions (n_steps, J): as ``energy_pJ(run(...))``, checked the same way,
        without forming the modal trajectory (:meth:`optocell.laws.Law.modal_energy`)."""
        from .params import FJ_PER_PJ

        lw = get_law(law)
        key = self.run_key(lw, tau, dt, tensions.shape[1], tensions.shape[0] + n_run_in)
        if key not in self.trusted:  # the first call also checks its own trajectory
            self._own_check(lw, tau, dt, tensions, n_run_in)
        ms = self.modal_set(self.trusted[key])
        e = lw.modal_energy(ms.kappa, tau, dt, ms.g, tensions, 1.0 - ms.kappa, n_run_in,
                            canonical_integrator(integrator))
        s = self.system
        return 0.5 * (s.Y / s.model.Y_s) * e / FJ_PER_PJ

    def run_modal(self, law, tau: float, dt: float, tensions: np.ndarray, n_run_in: int = 0, check: bool = True,
                  with_history: bool = False, integrator: str = "backward-euler"):
        """(c, w, modes): as :meth:`run`, in the coordinates of the :class:`ModalSet` ``modes``."""
        lw = get_law(law)
        integrator = canonical_integrator(integrator)
        n = (tensions.shape[1], tensions.shape[0] + n_run_in)
        if check and self.run_key(lw, tau, dt, *n) not in self.trusted:
            self._own_check(lw, tau, dt, tensions, n_run_in)
        ms = self.modal_set(self.size_for(lw, tau, dt, *n))
        c, w = self._integrate(lw, ms, tau, dt, tensions, n_run_in, integrator, with_history)
        return c, w, ms

    def _own_check(self, lw, tau, dt, tensions, n_run_in) -> None:
        """The first run of a (law, τ, dt) is checked along its own trajectory at the size of
        :meth:`size_for`; a protocol harder than the canonical steps grows it (with a warning)."""
        n = (tensions.shape[1], tensions.shape[0] + n_run_in)
        key = self.run_key(lw, tau, dt, *n)
        size = self.size_for(lw, tau, dt, *n)
        own = self._checked_size(lw, tau, dt, tensions, n_run_in, size)
        if own != size:
            log.warning("reduced model: this %s protocol (dt = %g s) needs %d modes, more than the %d of the "
                        "canonical check; later runs of it use %d (their last digits then depend on the order "
                        "of the runs)", lw.name, dt, own, size, own)
            self.trusted[key] = own

    def trajectory_residual(self, law, tau, dt, c, w, tensions, n_samples: int = 32, modes=None, steps=None) -> float:
        """Max relative residual of the full-space backward-Euler equations along (c, w).

        Evaluated at ``steps`` (default: ``n_samples`` steps spread over the run, and the last
        one), with block sparse products (one per operator). (c, w) are in the coordinates of
        ``modes`` (default: all modes, :attr:`Phi`).
        """
        lw = get_law(law)
        nsteps = c.shape[0]
        if nsteps < 2:
            return 0.0
        if steps is None:
            steps = np.r_[np.linspace(1, nsteps - 1, n_samples).astype(int), nsteps - 1]
        idx = np.unique(np.asarray(steps, dtype=int))
        Phi = self.phi(modes)
        U1 = Phi @ c[idx].T  # (n, s)
        U0 = Phi @ c[idx - 1].T
        W0 = None if w is None else Phi @ w[idx - 1].T
        F = self.loads @ tensions[idx].T  # (n, s)
        R, ref = lw.residual(self.K, self.A, self.system.M_Y, tau, dt, U1, U0, W0, F)
        num = np.sqrt(np.einsum("ij,ij->j", R, R))
        den = np.maximum(np.sqrt(np.einsum("ij,ij->j", ref, ref)), 1e-300)
        return float(np.max(num / den))

    def _integrate(self, lw, ms, tau, dt, tensions, n_run_in, integrator, history):
        """(c, w) as (n_steps, size) arrays: one linear recurrence per mode, run as a blocked scan (see :mod:`optocell.laws`)."""
        load = ms.g @ tensions.T  # (size, n_steps): Σ_j g_ij T_j(t)
        c, w = lw.modal_run(ms.kappa, tau, dt, load, n_run_in, integrator, history)
        return c.T, (None if w is None else w.T)

    def energy_pJ(self, c: np.ndarray, modes: "ModalSet | None" = None) -> np.ndarray:
        """U_s from modal coordinates: ½ (Y/Y_s) Σ (1-κ_i) c_i² [pJ] (``modes``: those of c)."""
        from .params import FJ_PER_PJ

        s = self.system
        kappa = self.kappa if modes is None else modes.kappa
        cT = c.T
        e = (1.0 - kappa) @ (cT * cT) if cT.flags.c_contiguous else (c * c) @ (1.0 - kappa)
        return 0.5 * (s.Y / s.model.Y_s) * e / FJ_PER_PJ

    def displacement(self, c: np.ndarray) -> np.ndarray:
        return self.Phi @ c.T


def build_reduced_model(system, local_pa: bool) -> ReducedModel:
    """A new reduced model of ``system`` for its global (or global + local PA) load fields.

    The builder behind :func:`optocell.reduced_cache.reduced_model`'s per-system cache (a persistent cache wraps it).
    """
    return ReducedModel(system, load_fields(system, local_pa))


def load_fields(system, local_pa: bool) -> np.ndarray:
    """The load fields (n, J) of a reduced model: the motor load, and the PA-region load."""
    ops = system.ops
    return np.column_stack([ops.f_motor, ops.f_pa]) if local_pa else ops.f_motor[:, None]


