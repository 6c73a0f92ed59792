"""Reduced models in the persistent disk cache (:mod:`optocell.cache`, kind ``reduced``).

A :class:`~optocell.reduced.ReducedModel` is grown for the protocols it has served: its
A-orthonormal basis V, the Ritz modes (κ, Q, modal loads g), the backward-Euler shifts it has
verified and the (law, τ, dt, loads) runs whose full-space trajectory residual it has checked.
All of that is deterministic given the system, so it is stored under a content key of the
system (mesh arrays and tags, motor tensors, model parameters), the load fields (global or
global + local PA) and the accuracy settings, and rewritten whenever a run extends it. A later
process loads it without factorizing A or re-running Lanczos and the checks; anything it has
not verified yet (a new step size or law) is verified and grown as usual, with the static
factorization made on first need.

The stored arrays are checksummed (a bad entry is rebuilt, see :mod:`optocell.cache`); on top,
the stored K V and A V must be this system's operators times the basis (a random probe) and the
basis A-orthonormal to 1e-8, else the entry is not used. K V and A V are stored as built, so
a restored model gives bit-identical Ritz modes (a process that loads the model and one that
built it fit the same numbers).
"""

from __future__ import annotations

import logging

import numpy as np

from . import reduced as _r

log = logging.getLogger(__name__)

#: bump when the stored state or the reduced model's algorithm changes
_FORMAT = "1"


class _LazyStaticSolver:
    """Stands in for ``system.static_solver`` until a solve is needed (extending the basis)."""

    def __init__(self, system):
        self._system = system

    def solve(self, b):
        return self._system.static_solver.solve(b)

    @property
    def backend(self):
        return self._system.static_solver.backend


def _loads(system, local_pa: bool) -> np.ndarray:
    ops = system.ops
    return np.column_stack([ops.f_motor, ops.f_pa]) if local_pa else ops.f_motor[:, None]


def _key_parts(system, loads: np.ndarray) -> list:
    """Mesh content, motor tensors, model parameters, the load fields themselves, accuracy settings
    (tolerance, basis cap and the ladder of basis sizes the stored trusted sizes were chosen from)."""
    from .operators import mesh_digest

    ops = system.ops
    return [_FORMAT, mesh_digest(ops.mesh), ops.motor.key(), repr(system.model), np.ascontiguousarray(loads),
            _r.DEFAULT_RTOL, _r.MAX_BASIS, int(ops.n_dofs), _r.LADDER]


def _persistent(system) -> bool:
    from .operators import persistent as ops_persistent

    ops = system.ops
    pa = getattr(ops, "pa_motor", None)
    return ops_persistent(ops.mesh, ops.motor) and (pa is None or ops_persistent(ops.mesh, pa))


# -- state <-> arrays --------------------------------------------------------------------------
def _json_array(obj) -> np.ndarray:
    import json

    return np.frombuffer(json.dumps(obj).encode(), dtype=np.uint8)


def _from_json_array(a) -> object:
    import json

    return json.loads(bytes(np.asarray(a, dtype=np.uint8)).decode())


def state_arrays(rm) -> dict:
    """What determines ``rm``: the basis V with K V and A V exactly as built (so the Ritz modes of a
    restored model are bit-identical to those of the model that was stored, and engines that load
    it agree with one that built it), the unexpanded Krylov queue, verified shifts and runs."""
    shifts = np.asarray(sorted(float(z) for z in rm.checked_shifts), dtype=float)
    trusted = [[list(k), int(size)] for k, size in rm.trusted.items()]  # run keys (law, τ, dt, J, ...) -> size
    return {
        "V": np.ascontiguousarray(rm._V), "KV": np.ascontiguousarray(rm._KV), "AV": np.ascontiguousarray(rm._AV),
        "queue": np.asarray(rm._queue, dtype=np.int64), "shifts": shifts,
        "trusted": _json_array(trusted), "flags": np.asarray([rm.breakdown, rm.traj_rtol, rm.rtol], dtype=float),
    }


def restore(system, loads: np.ndarray, z: dict, cls=None):
    """A reduced model of ``system`` from stored arrays, verified against the system's operators.

    The attributes are those :class:`~optocell.reduced.ReducedModel` sets in ``__init__``
    (tested), with the basis taken from the entry instead of Lanczos; the Ritz modes are
    recomputed from it (``_modes``), so they follow the current code.
    """
    cls = cls or _PersistingReducedModel
    V = np.asarray(z["V"], dtype=float)
    n, m = V.shape
    if n != loads.shape[0] or m == 0:
        raise ValueError("stored reduced model does not match the system's size")
    rm = cls.__new__(cls)
    rm.system = system
    rm.rtol = float(z["flags"][2])
    rm.K = system.K
    rm.A = system.A
    rm.solver = _LazyStaticSolver(system)
    rm.loads = loads
    rm._cap = max(64, m)
    rm._m = m
    KV, AV = np.asarray(z["KV"], dtype=float), np.asarray(z["AV"], dtype=float)
    if KV.shape != V.shape or AV.shape != V.shape:
        raise ValueError("stored K V / A V do not match the basis")
    # the stored products must be those of this system's operators: one random probe each
    x = np.random.default_rng(12345).standard_normal(m)
    Vx = V @ x
    for name, M, MV in (("K", system.K, KV), ("A", system.A, AV)):
        ref = M @ Vx
        if not np.linalg.norm(MV @ x - ref) <= 1e-10 * max(np.linalg.norm(ref), 1e-300):
            raise ValueError(f"stored {name} V is not this system's {name} times the basis")
    for name, M in (("_Vbuf", V), ("_KVbuf", KV), ("_AVbuf", AV)):
        buf = np.zeros((n, rm._cap), order="F")
        buf[:, :m] = M
        setattr(rm, name, buf)
    rm._queue = [int(i) for i in z["queue"]]
    if any(i < 0 or i >= m for i in rm._queue):
        raise ValueError("stored Krylov queue points outside the basis")
    rm.checked_shifts = {float(s) for s in z["shifts"]}
    rm.trusted = {tuple(k): int(size) for k, size in _from_json_array(z["trusted"])}
    if any(not 0 < size <= m for size in rm.trusted.values()):
        raise ValueError("stored trusted basis sizes exceed the basis")
    rm._sets = {}
    rm.traj_rtol = float(z["flags"][1])
    rm.breakdown = bool(z["flags"][0])
    # the basis must belong to these operators: V^T A V = I
    G = V.T @ rm._AVbuf[:, :m]
    err = float(np.max(np.abs(G - np.eye(m))))
    if not err <= 1e-8:
        raise ValueError(f"stored basis is not A-orthonormal for this system (max |V^T A V - I| = {err:.1e})")
    rm._modes()
    return rm


class _PersistingReducedModel(_r.ReducedModel):
    """A reduced model that rewrites its disk-cache entry when a run verified or grew it."""

    _cache_parts = None

    def _state(self) -> tuple:
        return self.m, len(self.trusted), len(self.checked_shifts), tuple(sorted(self.trusted.values()))

    def _persisting(self, method: str, *args, **kw):
        before = self._state()
        out = getattr(super(), method)(*args, **kw)
        if self._cache_parts is not None and self._state() != before:
            save(self)
        return out

    def run_modal(self, *args, **kw):  # ReducedModel.run goes through run_modal too
        return self._persisting("run_modal", *args, **kw)

    def energy_trace(self, *args, **kw):  # the fits' forward model
        return self._persisting("energy_trace", *args, **kw)


def save(rm) -> None:
    """Write ``rm``'s state to its cache entry (atomically; failures are logged, not raised)."""
    from . import cache

    path = cache.entry_path("reduced", cache.make_key("reduced", rm._cache_parts))
    if path is None:
        return
    try:
        cache.write_entry(path, "reduced", path.stem, state_arrays(rm),
                          describe=f"{rm.m} modes, trusted {sorted(rm.trusted)}")
        log.debug("cache stored reduced/%s (%d modes)", path.stem, rm.m)
        cache.evict(path.parent.parent, keep=path)
    except (OSError, ValueError) as exc:
        log.info("cache: reduced entry not written (%s)", exc)


def load_or_build(system, local_pa: bool):
    """The reduced model of ``system`` from the disk cache, or a new one (stored as it grows)."""
    from . import cache

    loads = _loads(system, local_pa)
    if not _persistent(system) or cache.cache_dir() is None:
        return _r.build_reduced_model(system, local_pa)
    parts = _key_parts(system, loads)

    def build():
        return _PersistingReducedModel(system, loads)

    rm = cache.load_or_build("reduced", parts, build, encode=state_arrays, decode=lambda z: restore(system, loads, z),
                             describe=f"system {system.ops.mesh.key} local_pa={local_pa}")
    rm._cache_parts = parts
    return rm


def reduced_model(system, local_pa: bool):
    """The reduced model of ``system`` (one or two load fields), cached per system and on disk.

    Lives here, above :mod:`optocell.reduced`, so the imports run one way (reduced_cache →
    reduced).
    """
    key = "reduced:local" if local_pa else "reduced:global"
    return system.cached(key, lambda: load_or_build(system, local_pa))
