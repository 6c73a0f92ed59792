"""Observables of a displacement field: strain energy (Eq. 9), traction, forces, stress.

All functions take the assembled :class:`~optocell.operators.Operators`, the foundation
parameters and a nodal displacement vector u [µm] (or a block of them, one per column).
"""

from __future__ import annotations

import numpy as np

from .params import FJ_PER_PJ

__all__ = ["strain_energy_pJ", "total_force_nN", "nodal_displacement", "traction_kPa", "stress_per_element",
           "total_force_modal_nN"]


def strain_energy_pJ(ops, energy_coeff: float, u: np.ndarray) -> np.ndarray:
    """U_s = ½ ∫_adh (Y²/Y_s) |u|² dA [pJ] (Eq. 9); ``u`` (n,) or (n, k)."""
    Mu = ops.M_adh @ u
    return 0.5 * energy_coeff * np.einsum("i...,i...->...", u, Mu) / FJ_PER_PJ


def total_force_nN(ops, Y: float, u: np.ndarray) -> np.ndarray:
    """F_tot = ∫_adh |T| dA with T = Y u [nN]; ``u`` (n,) or (n, k)."""
    P, w = ops.adhesive_quadrature
    vals = P @ u  # (2*nq_total, ...) stacked x then y
    n = len(w)
    mag = np.sqrt(vals[:n] ** 2 + vals[n:] ** 2)
    return Y * np.einsum("q,q...->...", w, mag)


def nodal_displacement(ops, u: np.ndarray) -> np.ndarray:
    """Displacement at the mesh vertices, shape (N_vertices, 2) [µm]."""
    basis = ops.basis
    nv = ops.mesh.points.shape[0]
    # P2 vector DOF layout in scikit-fem: vertex DOFs come first, interleaved (x, y) per vertex
    nodal = basis.nodal_dofs  # (2, N_vertices)
    return np.stack([u[nodal[0]], u[nodal[1]]], axis=1)[:nv]


def traction_kPa(ops, Y: float, u: np.ndarray) -> np.ndarray:
    """Traction T = Y u at the vertices [kPa], zero off the adhesive region, shape (N, 2)."""
    U = nodal_displacement(ops, u)
    adh_vertices = np.zeros(ops.mesh.points.shape[0], dtype=bool)
    adh_vertices[ops.mesh.triangles[ops.mesh.adhesive].ravel()] = True
    return Y * U * adh_vertices[:, None]


def stress_per_element(ops, lam: float, mu: float, u: np.ndarray, tension_nN_per_um, w_hist=None,
                       pa_tension_nN_per_um=None) -> np.ndarray:
    """Element-mean total 2D stress σ = C ε(u) + T N (+ T_pa N_pa) [nN/µm], shape (M, 2, 2).

    ``tension_nN_per_um`` is the motor tension, a scalar or per-element array. For the Maxwell
    fluid pass the strain-history field ``w_hist`` (passive stress C ε(w)). When the
    photoactivated stress has its own orientation (``ops.pa_motor``), pass its tension
    (per element, zero outside the PA region) as ``pa_tension_nN_per_um``.
    """

    basis = ops.basis
    field = u if w_hist is None else w_hist
    g = basis.interpolate(field).grad  # (2, 2, nel, nq)
    eps = 0.5 * (g + np.swapaxes(g, 0, 1))
    tr = eps[0, 0] + eps[1, 1]
    sig = 2.0 * mu * eps + lam * tr[None, None] * np.eye(2)[:, :, None, None]
    xq = np.asarray(basis.global_coordinates())
    nel, nq = xq.shape[1:]
    region = np.repeat(ops.mesh.motor_region[:, None], nq, axis=1).ravel()
    N = ops.motor.tensors_at(xq.reshape(2, -1), region).reshape(2, 2, nel, nq)
    T = np.broadcast_to(np.asarray(tension_nN_per_um, dtype=float), (nel,))
    sig = sig + N * T[None, None, :, None]
    if pa_tension_nN_per_um is not None:
        Npa = ops.pa_orientation.tensors_at(xq.reshape(2, -1), region).reshape(2, 2, nel, nq)
        Tpa = np.broadcast_to(np.asarray(pa_tension_nN_per_um, dtype=float), (nel,))
        sig = sig + Npa * Tpa[None, None, :, None]
    wq = basis.dx  # (nel, nq)
    mean = np.einsum("ijeq,eq->eij", sig, wq) / wq.sum(axis=1)[:, None, None]
    return mean


def total_force_modal_nN(Y: float, basis_q: np.ndarray, weights: np.ndarray, c: np.ndarray,
                         chunk: int = 64, rtol: float = 1e-10, method: str = "auto",
                         stats: "dict | None" = None) -> np.ndarray:
    """F_tot(t) [nN] of a modal trajectory ``c`` (n_steps, m) with u(t) = Φ c(t).

    ``basis_q`` (2 nq, m) holds Φ at the adhesive quadrature points (x rows, then y rows) and
    ``weights`` (nq,) the quadrature weights, so F_tot = Y Σ_q w_q |(basis_q c)_q|, the same
    quadrature as :func:`total_force_nN`. |T| is not linear in u; without a Python loop over steps:

    * the trajectory is compressed exactly (SVD, singular values below 1e-14 of the largest
      dropped): c = a Wᵀ with r ≤ m columns; consecutive identical states (a steady baseline)
      are evaluated once;
    * a rank-1 trajectory (e.g. the elastic law with global PA) uses F(λ a) = |λ| F(a);
    * otherwise (``method="auto"``) the certified series of :mod:`optocell.modalforce`: its
      rigorous error bound is ≤ ``rtol``/2 of max |F|, or it falls back to the exact sum over all
      points at every step (``method="exact"`` forces that; ``stats`` receives which was used).

    Parameters
    ----------
    Y : float
        Foundation stiffness [kPa/µm]; T = Y u.
    basis_q : ndarray (2 nq, m)
    weights : ndarray (nq,)
        Quadrature weights [µm²].
    c : ndarray (n_steps, m)
        Modal coordinates of the trajectory.
    chunk : int
        Steps per block of the exact sum.
    rtol : float
        Certified bound on max_t |F - F_exact| / max_t |F_exact| of the series.
    method : {"auto", "exact"}
    stats : dict, optional
        Filled with ``method`` ("zero", "rank-1", "series", "exact") and, for the series,
        ``bound_rel``, ``exact_points``, ``exact_steps``, ``monomials``, ``cap``.

    Returns
    -------
    ndarray (n_steps,)
        F_tot [nN].

    Examples
    --------
    >>> import numpy as np
    >>> bq = np.array([[1.0, 0.0], [0.0, 1.0]])  # one point: Φ_x = (1, 0), Φ_y = (0, 1)
    >>> total_force_modal_nN(2.0, bq, np.array([0.5]), np.array([[3.0, 4.0]]))
    array([5.])
    """
    out, info = _modal_force(Y, basis_q, weights, np.asarray(c, dtype=float), chunk, rtol, method)
    if stats is not None:
        stats.update(info)
    return out


def _modal_force(Y, basis_q, weights, c, chunk, rtol, method):
    """``(F_tot per step, info)`` of :func:`total_force_modal_nN`: distinct states, SVD, then
    rank-1, exact or certified series."""
    from . import modalforce

    n = c.shape[0]
    if not (n and np.any(c)):
        return np.zeros(n), {"method": "zero"}
    new = np.ones(n, dtype=bool)
    new[1:] = np.any(c[1:] != c[:-1], axis=1)
    first = np.flatnonzero(new)
    run = np.cumsum(new) - 1  # step → index of its distinct state
    cu = c[first]
    # SVD via the triangular factor (same singular values and right vectors, faster)
    _, S, Wt = np.linalg.svd(np.linalg.qr(cu, mode="r"))
    r = int(np.sum(S > 1e-14 * S[0]))
    a = cu @ Wt[:r].T  # = U S, (n_distinct, r)
    nq = weights.size
    if r == 1:  # homogeneity: F(λ b) = |λ| F(b)
        b = basis_q @ Wt[0]
        vals = np.abs(a[:, 0]) * float(np.sqrt(b[:nq] ** 2 + b[nq:] ** 2) @ weights)
        info = {"method": "rank-1"}
    elif method == "exact":
        vals = modalforce.exact_sum(a, np.ascontiguousarray(Wt[:r] @ basis_q.T), weights, chunk)
        info = {"method": "exact"}
    else:
        vals, info = modalforce.certified_sum(a, Wt[:r], basis_q, weights, rtol, chunk)
    return Y * vals[run], info
