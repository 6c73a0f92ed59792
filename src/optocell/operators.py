"""Finite-element operators of the contractile layer (Eq. 27), assembled once per mesh.

Continuous P2 vector elements (scikit-fem) on the tagged triangle mesh. With u the nodal
displacement vector [µm]:

* ``K_lam``, ``K_mu`` — ∫ tr ε(u) tr ε(v) and ∫ 2 ε(u):ε(v); the elastic stiffness is
  K = λ K_lam + μ K_mu with the 2D plane-stress Lamé coefficients of Eq. 3 [nN/µm];
  the viscous one is τ_c K (η_c in place of E_c).
* ``M_adh`` — ∫_adh u·v over the adhesive triangles; the foundation is M_Y = Y M_adh and the
  strain-energy form (Eq. 9) is M_E = (Y²/Y_s) M_adh.
* ``f_motor`` — ∫ N(x):ε(v), the load of a unit 2D motor tension with orientation field N; the
  active load of a tension T(t) is T(t)·f. ``f_pa`` is the same restricted to the PA region.

Force balance (Eq. 1 in weak form, Eq. 27): K u + M_Y u = -T f. No point is pinned: the
foundation removes the rigid modes as long as the adhesive region is not empty.
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .mesh import Mesh
from .motor import MotorField

log = logging.getLogger(__name__)

INTORDER_MASS = 4  # exact for the P2 mass matrix (and used for |T| in F_tot)
INTORDER_STIFF = 2  # exact for ∫ ε(u):ε(v) (P1 × P1) and for ∫ N:ε(v) with N piecewise constant


@dataclass(frozen=True, eq=False)
class Operators:
    """Assembled, parameter-free FE operators of one mesh and motor field."""

    mesh: Mesh
    motor: MotorField
    K_lam: sp.csr_matrix
    K_mu: sp.csr_matrix
    M_adh: sp.csr_matrix
    f_motor: np.ndarray
    f_pa: np.ndarray
    n_dofs: int
    basis: object  # skfem CellBasis over all triangles
    basis_adh: object  # skfem CellBasis over the adhesive triangles

    def stiffness(self, lam: float, mu: float) -> sp.csr_matrix:
        return (lam * self.K_lam + mu * self.K_mu).tocsr()

    @functools.cached_property
    def adhesive_quadrature(self):
        """(P, w): sparse P maps u to its (x, y) values at adhesive quadrature points, w weights."""
        b = self.basis_adh
        nel, nq = b.dx.shape
        rows, cols, vals = [], [], []
        for j in range(b.Nbfun):
            val = np.asarray(b.basis[j][0])  # (2, nel, nq)
            dofs = b.element_dofs[j]  # (nel,)
            for c in range(2):
                v = val[c]
                nz = np.abs(v) > 0
                if not np.any(nz):
                    continue
                e_idx, q_idx = np.nonzero(nz)
                rows.append(c * nel * nq + e_idx * nq + q_idx)
                cols.append(dofs[e_idx])
                vals.append(v[nz])
        P = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(2 * nel * nq, self.n_dofs))
        return P, b.dx.ravel()


def assemble(mesh: Mesh, motor: MotorField) -> Operators:
    """Assemble every operator of ``mesh`` with motor field ``motor`` (done once per pair)."""
    from skfem import Basis, BilinearForm, ElementTriP2, ElementVector, LinearForm, asm
    from skfem.helpers import ddot, dot, sym_grad, trace

    m = mesh.skfem
    e = ElementVector(ElementTriP2())
    basis = Basis(m, e, intorder=INTORDER_STIFF)
    adh_idx = np.flatnonzero(mesh.adhesive)
    basis_adh = Basis(m, e, intorder=INTORDER_MASS, elements=adh_idx)

    @BilinearForm
    def a_lam(u, v, w):
        return trace(sym_grad(u)) * trace(sym_grad(v))

    @BilinearForm
    def a_mu(u, v, w):
        return 2.0 * ddot(sym_grad(u), sym_grad(v))

    @BilinearForm
    def a_mass(u, v, w):
        return dot(u, v)

    @LinearForm
    def l_motor(v, w):
        return ddot(w["N"], sym_grad(v))

    K_lam = asm(a_lam, basis).tocsr()
    K_mu = asm(a_mu, basis).tocsr()
    if motor.tensor_func is not None:  # a pointwise field (e.g. from an image): integrate it more accurately
        basis = Basis(m, e, intorder=INTORDER_MASS)
    M_adh = asm(a_mass, basis_adh).tocsr()
    xq = np.asarray(basis.global_coordinates())  # (2, nel, nq)
    nel, nq = xq.shape[1:]
    region = np.repeat(mesh.motor_region[:, None], nq, axis=1).ravel()
    N = motor.tensors_at(xq.reshape(2, -1), region).reshape(2, 2, nel, nq)
    f_motor = asm(l_motor, basis, N=N)
    if np.all(mesh.pa):
        f_pa = f_motor.copy()
    else:
        Npa = N * mesh.pa[None, None, :, None]
        f_pa = asm(l_motor, basis, N=Npa)
    log.info("assembled %d DOFs (%d triangles, %d adhesive)", basis.N, nel, len(adh_idx))
    return Operators(mesh, motor, K_lam, K_mu, M_adh, f_motor, f_pa, basis.N, basis, basis_adh)
