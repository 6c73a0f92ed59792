"""A ready-to-solve system: pattern + mesh + motor + operators + model parameters.

``build_system`` is the one entry point the higher stages use. Everything expensive (mesh,
assembly, factorizations, reduced models) is built once and cached by the inputs that
determine it; changing only ``lp`` or the cell parameters reuses mesh and assembly.
"""

from __future__ import annotations

import functools
import hashlib
import logging
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Optional, Union

from .linalg import factorize
from .mesh import Mesh, PARegion, build_mesh
from .motor import MotorField, motor_field, same_tensors, tensor_summary
from .operators import Operators, load_or_assemble
from .params import Model
from .shapes import Pattern

__all__ = ["System", "ContentCache", "OPERATORS", "SYSTEMS", "build_operators", "system_key", "build_system"]

log = logging.getLogger(__name__)


@dataclass(eq=False)
class System:
    """Operators with the model's coefficients applied; factorizations cached on demand.

    Examples
    --------
    >>> from optocell import Model, build_system, disc
    >>> s = build_system(disc(300.0), Model(lp=4.0), "y", mesh_size_um=3.0)
    >>> s.model.penetration_length
    4.0
    """

    pattern: Pattern
    model: Model
    ops: Operators
    timings_s: dict = field(default_factory=dict)
    _cache: dict = field(default_factory=dict, repr=False)

    # -- coefficients -----------------------------------------------------------------
    @property
    def mesh(self) -> Mesh:
        return self.ops.mesh

    @property
    def n_dofs(self) -> int:
        return self.ops.n_dofs

    @property
    def Y(self) -> float:
        return self.model.Y

    @property
    def energy_coeff(self) -> float:
        return self.model.energy_density_coefficient

    @property
    def lame(self):
        return self.model.cell.lame

    @functools.cached_property
    def K(self):
        """Elastic stiffness K [nN/µm] (the viscous one is τ_c K)."""
        lam, mu = self.lame
        return self.ops.stiffness(lam, mu)

    @functools.cached_property
    def M_Y(self):
        """Foundation Y ∫_adh u·v [nN/µm³ · µm²]."""
        return (self.Y * self.ops.M_adh).tocsr()

    @functools.cached_property
    def A(self):
        """K + M_Y, the static operator (SPD)."""
        return (self.K + self.M_Y).tocsr()

    def factor(self, name: str, matrix_fn):
        """Factorization cached under ``name`` (e.g. the backward-Euler matrix of a dt)."""
        if name not in self._cache:
            t = time.perf_counter()
            self._cache[name] = factorize(matrix_fn())
            self.timings_s[f"factorize {name}"] = time.perf_counter() - t
        return self._cache[name]

    @property
    def static_solver(self):
        return self.factor("static", lambda: self.A)

    @property
    def key(self) -> str:
        """Content hash of this system (mesh, motor field, model): the key of persistent caches."""
        return system_key(self.mesh, self.ops.motor, self.model, self.ops.pa_motor)

    def cached(self, name: str, builder):
        if name not in self._cache:
            self._cache[name] = builder()
        return self._cache[name]

    @property
    def tension_per_kPa(self) -> float:
        """2D tension [nN/µm] of 1 kPa motor stress (× h_c)."""
        return self.model.cell.h_c

    def describe(self) -> dict:
        m = self.mesh
        return {
            "pattern": self.pattern.name,
            "cell_area_um2": m.cell_area_um2,
            "adhesive_area_um2": m.adhesive_area_um2,
            "mesh_size_um": m.mesh_size_um,
            "mesh_grading": m.grading,
            "n_triangles": m.n_triangles,
            "n_dofs": self.n_dofs,
            "element": "P2 (continuous, vector)",
            "motor": self.ops.motor.label,
            "motor_tensor": tensor_summary(self.ops.motor),
            "pa_motor": self.ops.pa_orientation.label,
            "pa_motor_tensor": tensor_summary(self.ops.pa_orientation),
        }


class ContentCache:
    """A small LRU cache keyed by content (strings, numbers, frozen value objects).

    ``cache_info()`` reports hits and misses like :func:`functools.lru_cache`. Keys are built
    from what determines the value (content hashes), never from object identity.
    """

    def __init__(self, maxsize: int):
        self.maxsize = int(maxsize)
        self._data: OrderedDict = OrderedDict()
        self.hits = self.misses = 0

    def get(self, key, build):
        if key in self._data:
            self.hits += 1
            self._data.move_to_end(key)
            return self._data[key]
        self.misses += 1
        value = build()
        self._data[key] = value
        while len(self._data) > self.maxsize:
            self._data.popitem(last=False)
        return value

    def cache_info(self):
        return functools._CacheInfo(self.hits, self.misses, self.maxsize, len(self._data))

    def cache_clear(self) -> None:
        self._data.clear()
        self.hits = self.misses = 0


OPERATORS = ContentCache(16)  # (mesh.key, motor.key(), pa_motor key) -> Operators
SYSTEMS = ContentCache(32)  # (pattern, mesh.key, motor.key(), pa_motor key, model) -> System


def build_operators(mesh: Mesh, motor: MotorField, pa_motor: Optional[MotorField] = None) -> Operators:
    """Assemble the operators of (mesh, motor[, pa_motor]): the builder behind the in-memory cache.

    A persistent cache wraps this function (its inputs are identified by ``mesh.key``,
    ``motor.key()`` and ``pa_motor.key()``).
    """
    return load_or_assemble(mesh, motor, pa_motor)  # disk cache (optocell.cache) around operators.assemble


def system_key(mesh: Mesh, motor: MotorField, model: Model, pa_motor: Optional[MotorField] = None) -> str:
    """Content hash of what determines a :class:`System` (mesh, motor fields, model parameters)."""
    payload = f"{mesh.key}|{motor.key()}|{'' if pa_motor is None else pa_motor.key()}|{model!r}"
    return hashlib.sha256(payload.encode()).hexdigest()[:24]


def build_system(
    pattern: Pattern,
    model: Optional[Model] = None,
    motor: Union[MotorField, str, float, None] = None,
    mesh_size_um: Optional[float] = None,
    pa_region: Optional[PARegion] = None,
    mesh_grading: Optional[float] = None,
    pa_motor: Union[MotorField, str, float, None] = None,
) -> System:
    """Mesh, assemble and parametrise ``pattern``, cached by content.

    ``pa_motor``: orientation of the photoactivated stress (same specs as ``motor``; default
    None = the same field as ``motor``, and so does a field with the same tensors).

    Two calls with equal inputs (equal pattern, model, motor spec or equal :class:`MotorField`,
    mesh options) return the same :class:`System`, so its factorizations and reduced models
    are reused (``SYSTEMS.cache_info()`` counts the hits).

    Parameters
    ----------
    pattern : Pattern
    model : Model
    motor : str, float or MotorField
        See :func:`optocell.motor.motor_field`.
    mesh_size_um : float, optional
        Element size at boundaries [µm] (default ``optocell.mesh.DEFAULT_MESH_SIZE_UM`` = 0.7).

    Returns
    -------
    System
        Built once per content (pattern, mesh, motor, model): a second call returns the cached one.

    Examples
    --------
    >>> from optocell import Model, build_system, disc
    >>> s = build_system(disc(300.0), Model(lp=4.0), "isotropic", mesh_size_um=3.0)
    >>> bool(s.n_dofs > 0), s is build_system(disc(300.0), Model(lp=4.0), "isotropic", mesh_size_um=3.0)
    (True, True)
    """
    model = model or Model()
    if not isinstance(motor, MotorField):
        motor = motor_field(motor, pattern)
    if pa_motor is not None:
        pa_motor = motor_field(pa_motor, pattern, "pa_motor")
        if same_tensors(pa_motor, motor):
            pa_motor = None
    pa_key = "" if pa_motor is None else pa_motor.key()
    t0 = time.perf_counter()
    mesh = build_mesh(pattern, mesh_size_um, pa_region, grading=mesh_grading, lp_um=model.penetration_length)
    t1 = time.perf_counter()
    ops = OPERATORS.get((mesh.key, motor.key(), pa_key), lambda: build_operators(mesh, motor, pa_motor))
    t2 = time.perf_counter()
    timings = {"mesh": t1 - t0, "assemble": t2 - t1}
    key = (pattern, mesh.key, motor.key(), pa_key, model)
    return SYSTEMS.get(key, lambda: System(pattern, model, ops, dict(timings)))
