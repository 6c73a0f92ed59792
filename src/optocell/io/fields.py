"""Field output for ParaView: XDMF via meshio.

Point data live on the mesh vertices (the P2 vertex DOFs are the exact nodal values), cell
data per triangle. Names carry units: ``displacement_um``, ``traction_kPa``,
``stress_nN_per_um`` (2D total stress σ = C ε + σ_m as xx, yy, xy), ``adhesive``,
``motor_region``. Files are written to a temporary name and renamed when complete.

* :func:`write_static` (one state): inline XML data (no second file);
* :func:`write_time_series` (``simulate --fields``): XDMF with HDF5 heavy data, ``NAME.h5``
  next to ``NAME.xdmf`` (h5py; the XDMF names it relative to itself, so the pair can be moved
  together). The fields are linear in the state: the element-mean stress operator (the mean
  over each element's quadrature of C ε(u), and of the motor tensors) is built once per call
  and applied to blocks of snapshots; with the reduced backend the snapshots are Φ c(t) from
  the modal trajectory (no FE time loop). The arrays equal those of the previous inline-XML
  writer (tests/test_io_fields_hdf5.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from ..atomicfile import atomic_path

__all__ = ["FieldOperator", "field_operator", "write_static", "write_time_series"]


def _cells(mesh):
    return [("triangle", mesh.triangles)]


def world_points(system) -> np.ndarray:
    """The mesh vertices (N, 2) in the pattern file's own coordinates [µm].

    A pattern farther than ``geometry.FAR_UM`` from the origin is meshed at the origin and its
    offset recorded (``offset_x_um``/``offset_y_um``, issue 20 item 6); the field files add it
    back so they overlay the user's own coordinates.
    """
    p = system.pattern
    off = np.array([float(p.param("offset_x_um", 0.0)), float(p.param("offset_y_um", 0.0))])
    pts = np.asarray(system.mesh.points, dtype=float)
    return pts if not off.any() else pts + off


def _stress_components(S: np.ndarray) -> np.ndarray:
    return np.stack([S[:, 0, 0], S[:, 1, 1], S[:, 0, 1]], axis=1)


def write_static(path, result) -> Path:
    """One static solution (:class:`optocell.static.StaticResult`) → ``path`` (.xdmf)."""
    import meshio

    mesh = result.system.mesh
    points = world_points(result.system)
    U = result.displacement_vertices()
    T = result.traction_vertices_kPa()
    S = result.stress_elements_nN_per_um()
    # meshio's plain XDMF writer needs h5py; its time-series writer can inline XML data
    with atomic_path(path) as tmp:
        with meshio.xdmf.TimeSeriesWriter(str(tmp), data_format="XML") as w:
            w.write_points_cells(points, _cells(mesh))
            w.write_data(
                0.0,
                point_data={"displacement_um": U, "traction_kPa": T},
                cell_data={
                    "stress_nN_per_um": [_stress_components(S)],
                    "adhesive": [mesh.adhesive.astype(np.int32)],
                    "motor_region": [mesh.motor_region.astype(np.int32)],
                },
            )
    return Path(path)


@dataclass(frozen=True)
class FieldOperator:
    """The fields of a state as linear maps, built once per system (:func:`field_operator`).

    ``stress_coeff`` (3, 12, M): σ_xx, σ_yy, σ_xy of C ε(u) averaged over each element's
    quadrature, per local DOF (the element mean of C ε(u) is C applied to the mean gradient);
    ``motor_mean`` / ``pa_mean`` (M, 3): the element means of the motor (PA) orientation tensor,
    so that the total stress is Σ_l coeff u_l + T_el N̄ (+ T_pa N̄_pa), as
    :func:`optocell.observables.stress_per_element` computes it for one state."""

    nodal: np.ndarray  # (N_vertices, 2) DOF indices of the vertex values (x, y)
    adhesive_vertex: np.ndarray  # (N_vertices,) bool
    element_dofs: np.ndarray  # (12, M)
    stress_coeff: np.ndarray
    motor_mean: np.ndarray
    pa_mean: Optional[np.ndarray]
    Y: float

    def displacement(self, U: np.ndarray) -> np.ndarray:
        """(k, N_vertices, 2) [µm] of the states U (n_dofs, k)."""
        return np.moveaxis(U[self.nodal], -1, 0)

    def stress(self, U: np.ndarray, T_el: np.ndarray, T_pa: Optional[np.ndarray]) -> np.ndarray:
        """(k, M, 3) [nN/µm]: element-mean total stress of U (n_dofs, k); tensions (k, M)."""
        ue = U[self.element_dofs]  # (12, M, k)
        S = np.einsum("cle,lek->kec", self.stress_coeff, ue)
        S += T_el[:, :, None] * self.motor_mean[None]
        if T_pa is not None:
            S += T_pa[:, :, None] * self.pa_mean[None]
        return S


def _tensor_mean(ops, field, xq, region, wq) -> np.ndarray:
    nel, nq = xq.shape[1:]
    N = field.tensors_at(xq.reshape(2, -1), region).reshape(2, 2, nel, nq)
    m = np.einsum("ijeq,eq->eij", N, wq) / wq.sum(axis=1)[:, None, None]
    return np.stack([m[:, 0, 0], m[:, 1, 1], m[:, 0, 1]], axis=1)


def field_operator(system) -> FieldOperator:
    """The :class:`FieldOperator` of ``system`` (one pass over the elements' quadrature)."""
    ops, mesh = system.ops, system.mesh
    lam, mu = system.lame
    basis = ops.basis
    wq = basis.dx
    wmean = wq / wq.sum(axis=1)[:, None]
    gbar = np.stack([np.einsum("ijeq,eq->ije", bf[0].grad, wmean) for bf in basis.basis])  # (12, 2, 2, M)
    exx, eyy, exy = gbar[:, 0, 0], gbar[:, 1, 1], 0.5 * (gbar[:, 0, 1] + gbar[:, 1, 0])
    coeff = np.stack([2 * mu * exx + lam * (exx + eyy), 2 * mu * eyy + lam * (exx + eyy), 2 * mu * exy])
    xq = np.asarray(basis.global_coordinates())
    region = np.repeat(mesh.motor_region[:, None], xq.shape[2], axis=1).ravel()
    own_pa = getattr(ops, "pa_motor", None) is not None
    nv = mesh.points.shape[0]
    adh = np.zeros(nv, dtype=bool)
    adh[mesh.triangles[mesh.adhesive].ravel()] = True
    return FieldOperator(np.asarray(basis.nodal_dofs).T[:nv], adh, np.asarray(basis.element_dofs), coeff,
                         _tensor_mean(ops, ops.motor, xq, region, wq),
                         _tensor_mean(ops, ops.pa_orientation, xq, region, wq) if own_pa else None, float(system.Y))


def _tensions(system, tens_block: np.ndarray):
    """Per-element motor tension (k, M) and PA tension (k, M) or None, as the simulation applies
    them: the PA stress on its own orientation, on the PA region only (local PA), or global."""
    mesh, ops = system.mesh, system.ops
    tens = np.atleast_2d(tens_block)
    pa = np.asarray(mesh.pa, float)
    if getattr(ops, "pa_motor", None) is not None:
        return np.repeat(tens[:, :1], mesh.n_triangles, axis=1), tens[:, 1:2] * pa[None]
    if ops.pa_separate:
        return tens[:, :1] + tens[:, 1:2] * pa[None], None
    return np.repeat(tens[:, :1], mesh.n_triangles, axis=1), None


class _HDF5SeriesWriter:
    """meshio's XDMF time-series writer with its heavy data in the HDF5 file ``h5_path`` (meshio
    itself puts it in the working directory), named in the XDMF as ``h5_name``."""

    def __new__(cls, xdmf_path, h5_path, h5_name):
        import h5py
        import meshio

        class Writer(meshio.xdmf.TimeSeriesWriter):
            def __enter__(self):
                self.h5_filename = h5_name
                self.h5_file = h5py.File(h5_path, "w")
                return self

        return Writer(str(xdmf_path), data_format="HDF")


def write_time_series(path, system, snapshots, law_maxwell: bool = False, progress=None, block: int = 32) -> Path:
    """Snapshots ``[(t_s, u, w, tensions)]`` of a time course → ``path`` (.xdmf) + its .h5.

    ``w`` is the Maxwell history field (the passive stress is C ε(w), not C ε(u)) or None;
    ``progress(n_done, n_total)`` is called after each written step. Returns ``path``."""
    path = Path(path)
    h5 = path.with_suffix(".h5")
    op = field_operator(system)
    mesh = system.mesh
    points = world_points(system)
    n = len(snapshots)
    with atomic_path(path) as tmp_x, atomic_path(h5) as tmp_h:
        with _HDF5SeriesWriter(tmp_x, tmp_h, h5.name) as w:
            w.write_points_cells(points, _cells(mesh))
            for lo in range(0, n, block):
                part = snapshots[lo:lo + block]
                U = np.column_stack([s[1] for s in part])
                Wp = np.column_stack([s[1] if s[2] is None else s[2] for s in part])
                T_el, T_pa = _tensions(system, np.stack([np.atleast_1d(s[3]) for s in part]))
                D = op.displacement(U)
                S = op.stress(Wp, T_el, T_pa)
                for i, s in enumerate(part):
                    w.write_data(float(s[0]),
                                 point_data={"displacement_um": D[i],
                                             "traction_kPa": op.Y * D[i] * op.adhesive_vertex[:, None]},
                                 cell_data={"stress_nN_per_um": [S[i]]})
                    if progress is not None:
                        progress(lo + i + 1, n)
    return path
