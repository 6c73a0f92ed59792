"""Reduced models in the persistent disk cache (:mod:`optocell.cache`, kind ``reduced``).

A :class:`~optocell.reduced.ReducedModel` owns its serialisation (``to_state`` / ``from_state``:
a plain, versioned dict of arrays and scalars); this module only stores states, as arrays, and
reads them back. A model is grown for the protocols it has served: its
A-orthonormal basis V, the Ritz modes (κ, Q, modal loads g), the backward-Euler shifts it has
verified and the (law, τ, dt, loads) runs whose full-space trajectory residual it has checked.
All of that is deterministic given the system, so it is stored under a content key of the
system (mesh arrays and tags, motor tensors, model parameters), the load fields (global or
global + local PA) and the accuracy settings, and rewritten whenever a run extends it. A later
process loads it without factorizing A or re-running Lanczos and the checks; anything it has
not verified yet (a new step size or law) is verified and grown as usual, with the static
factorization made on first need.

The stored arrays are checksummed (a bad entry is rebuilt, see :mod:`optocell.cache`); on top,
``from_state`` refuses a state of another version, or whose K V and A V are not this system's
operators times the basis (a random probe), or whose basis is not A-orthonormal to 1e-8: the
entry is then rebuilt. The state version is part of the key, so entries of older versions are
never found. K V and A V are stored as built, so
a restored model gives bit-identical Ritz modes (a process that loads the model and one that
built it fit the same numbers).
"""

from __future__ import annotations

import logging

import numpy as np

from . import reduced as _r

log = logging.getLogger(__name__)

__all__ = ["reduced_model", "load_or_build", "save", "state_to_arrays", "arrays_to_state"]

#: bump when the cache's array encoding of a state changes; the state's own version
#: (:data:`optocell.reduced.STATE_VERSION`) is part of the key too, so entries of another version
#: are never found, let alone misread (they age out of the cache)
_FORMAT = "2"


def _key_parts(system, loads: np.ndarray) -> list:
    """Mesh content, motor tensors, model parameters, the load fields themselves, accuracy settings
    (tolerance, basis cap and the ladder of basis sizes the stored trusted sizes were chosen from)."""
    from .operators import mesh_digest

    ops = system.ops
    return [_FORMAT, _r.STATE_VERSION, mesh_digest(ops.mesh), ops.motor.key(), repr(system.model), np.ascontiguousarray(loads),
            _r.DEFAULT_RTOL, _r.MAX_BASIS, int(ops.n_dofs), _r.LADDER]


def _persistent(system) -> bool:
    from .operators import persistent as ops_persistent

    ops = system.ops
    pa = getattr(ops, "pa_motor", None)
    return ops_persistent(ops.mesh, ops.motor) and (pa is None or ops_persistent(ops.mesh, pa))


# -- state <-> arrays --------------------------------------------------------------------------
#: the scalars of a state, stored as one float array
_SCALARS = ("version", "breakdown", "traj_rtol", "rtol")


def state_to_arrays(state: dict) -> dict:
    """A :meth:`~optocell.reduced.ReducedModel.to_state` state as the cache's arrays (the
    trusted run keys as JSON bytes, the scalars as one float array)."""
    import json

    arrays = {k: np.asarray(v) for k, v in state.items() if k not in _SCALARS and k != "trusted"}
    arrays["trusted"] = np.frombuffer(json.dumps(state["trusted"]).encode(), dtype=np.uint8)
    arrays["scalars"] = np.asarray([float(state[k]) for k in _SCALARS], dtype=float)
    return arrays


def arrays_to_state(z: dict) -> dict:
    """The state :func:`state_to_arrays` stored (checked by ``ReducedModel.from_state``)."""
    import json

    state = {k: z[k] for k in z if k not in ("trusted", "scalars")}
    state["trusted"] = json.loads(bytes(np.asarray(z["trusted"], dtype=np.uint8)).decode())
    scalars = np.asarray(z["scalars"], dtype=float)
    if scalars.shape != (len(_SCALARS),):
        raise ValueError("stored reduced model state: malformed scalars")
    state.update(zip(_SCALARS, scalars.tolist()))
    state["version"], state["breakdown"] = int(state["version"]), bool(state["breakdown"])
    return state


class _PersistingReducedModel(_r.ReducedModel):
    """A reduced model that rewrites its disk-cache entry when a run verified or grew it."""

    #: the cache key parts of its entry (set by :func:`load_or_build`; None: not stored)
    cache_parts = None

    def _growth(self) -> tuple:
        return self.m, len(self.trusted), len(self.checked_shifts), tuple(sorted(self.trusted.values()))

    def _persisting(self, method: str, *args, **kw):
        before = self._growth()
        out = getattr(super(), method)(*args, **kw)
        if self.cache_parts is not None and self._growth() != before:
            save(self)
        return out

    def run_modal(self, *args, **kw):  # ReducedModel.run goes through run_modal too
        return self._persisting("run_modal", *args, **kw)

    def energy_trace(self, *args, **kw):  # the fits' forward model
        return self._persisting("energy_trace", *args, **kw)


def save(rm) -> None:
    """Write ``rm``'s state to its cache entry (atomically; failures are logged, not raised)."""
    from . import cache

    path = cache.entry_path("reduced", cache.make_key("reduced", rm.cache_parts))
    if path is None:
        return
    try:
        cache.write_entry(path, "reduced", path.stem, state_to_arrays(rm.to_state()),
                          describe=f"{rm.m} modes, trusted {sorted(rm.trusted)}")
        log.debug("cache stored reduced/%s (%d modes)", path.stem, rm.m)
        cache.evict(path.parent.parent, keep=path)
    except (OSError, ValueError) as exc:
        log.info("cache: reduced entry not written (%s)", exc)


def load_or_build(system, local_pa: bool):
    """The reduced model of ``system`` from the disk cache, or a new one (stored as it grows)."""
    from . import cache

    loads = _r.load_fields(system, local_pa)
    if not _persistent(system) or cache.cache_dir() is None:
        return _r.build_reduced_model(system, local_pa)
    parts = _key_parts(system, loads)

    def build():
        return _PersistingReducedModel(system, loads)

    def restore(z):
        return _PersistingReducedModel.from_state(system, loads, arrays_to_state(z))

    rm = cache.load_or_build("reduced", parts, build, encode=lambda m: state_to_arrays(m.to_state()), decode=restore,
                             describe=f"system {system.ops.mesh.key} local_pa={local_pa}")
    rm.cache_parts = parts
    return rm


def reduced_model(system, local_pa: bool):
    """The reduced model of ``system`` (one or two load fields), cached per system and on disk.

    Lives here, above :mod:`optocell.reduced`, so the imports run one way (reduced_cache →
    reduced).
    """
    key = "reduced:local" if local_pa else "reduced:global"
    return system.cached(key, lambda: load_or_build(system, local_pa))
