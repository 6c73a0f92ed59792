"""Finite-element operators of the contractile layer (Eq. 27), assembled once per mesh.

Continuous P2 vector elements (scikit-fem) on the tagged triangle mesh. With u the nodal
displacement vector [µm]:

* ``K_lam``, ``K_mu`` — ∫ tr ε(u) tr ε(v) and ∫ 2 ε(u):ε(v); the elastic stiffness is
  K = λ K_lam + μ K_mu with the 2D plane-stress Lamé coefficients of Eq. 3 [nN/µm];
  the viscous one is τ_c K (η_c in place of E_c).
* ``M_adh`` — ∫_adh u·v over the adhesive triangles; the foundation is M_Y = Y M_adh and the
  strain-energy form (Eq. 9) is M_E = (Y²/Y_s) M_adh.
* ``f_motor`` — ∫ N(x):ε(v), the load of a unit 2D motor tension with orientation field N; the
  active load of a tension T(t) is T(t)·f. ``f_pa`` is the load of a unit photoactivated
  tension: ∫_PA N_pa:ε(v) over the PA region with the PA orientation field N_pa (default
  N_pa = N). The active load is T_bck(t)·f_motor + T_act(t)·f_pa; when PA is global and
  N_pa = N both are the same field (``pa_separate`` is False) and one load suffices.

Force balance (Eq. 1 in weak form, Eq. 27): K u + M_Y u = -T f. No point is pinned: the
foundation removes the rigid modes as long as the adhesive region is not empty.
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .mesh import Mesh
from .motor import MotorField
from .scipy_import import sparse_module

__all__ = ["INTORDER_MASS", "INTORDER_STIFF", "Operators", "assemble", "mesh_digest", "persistent", "load_or_assemble",
           "assemble_reference"]

log = logging.getLogger(__name__)
#: the matrices an operator set loaded from the disk cache builds on first use (scipy.sparse)
_MATRICES = ("K_lam", "K_mu", "M_adh")

INTORDER_MASS = 4  # exact for the P2 mass matrix (and used for |T| in F_tot)
INTORDER_STIFF = 2  # exact for ∫ ε(u):ε(v) (P1 × P1) and for ∫ N:ε(v) with N piecewise constant


@dataclass(frozen=True, eq=False)
class Operators:
    """Assembled, parameter-free FE operators of one mesh and motor field."""

    mesh: Mesh
    motor: MotorField
    K_lam: "scipy.sparse.csr_matrix"
    K_mu: "scipy.sparse.csr_matrix"
    M_adh: "scipy.sparse.csr_matrix"
    f_motor: np.ndarray
    f_pa: np.ndarray
    n_dofs: int
    pa_motor: Optional[MotorField] = None  # orientation of the photoactivated stress (None: = motor)

    def __getattr__(self, name):
        """K_lam, K_mu, M_adh of an operator set from the disk cache: :class:`optocell.csr.CSR`
        matrices (numpy; scipy's numbers, scipy's matrix on any other use), so a warm run whose
        reduced model is cached never imports scipy (issue 22.3)."""
        raw = self.__dict__.get("_raw") if name in _MATRICES else None
        if raw is None:
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        from .csr import CSR

        for k in _MATRICES:  # checked by _check_csr_arrays when loaded
            self.__dict__[k] = CSR(raw[f"{k}.data"], raw[f"{k}.indices"], raw[f"{k}.indptr"], (self.n_dofs, self.n_dofs))
        del self.__dict__["_raw"]
        return self.__dict__[name]

    @property
    def pa_orientation(self) -> MotorField:
        """The motor field of the photoactivated stress (N_pa)."""
        return self.motor if self.pa_motor is None else self.pa_motor

    @property
    def pa_separate(self) -> bool:
        """True when the PA load is not the background load (local PA or N_pa ≠ N): then the
        time stepping carries two load fields, f_motor and f_pa."""
        return (not bool(np.all(self.mesh.pa))) or self.pa_motor is not None

    def stiffness(self, lam: float, mu: float) -> "scipy.sparse.csr_matrix":
        return (lam * self.K_lam + mu * self.K_mu).tocsr()

    @functools.cached_property
    def basis(self):
        """skfem CellBasis (vector P2) over all triangles; built on first use (imports skfem)."""
        return _bases(self.mesh)[0]

    @functools.cached_property
    def basis_adh(self):
        """skfem CellBasis over the adhesive triangles (mass quadrature order)."""
        return _bases(self.mesh)[1]

    @functools.cached_property
    def adhesive_quadrature(self):
        """(P, w): sparse P maps u to its (x, y) values at adhesive quadrature points, w weights.

        Depends on the mesh only; kept in the disk cache (kind ``adhq``) next to the operators.
        """
        from .cache import load_or_build

        return load_or_build("adhq", [_ASSEMBLY_VERSION, mesh_digest(self.mesh), INTORDER_MASS], self._build_adhesive_quadrature,
                             encode=lambda pw: {**_sparse_arrays("P", pw[0]), "w": pw[1]},
                             decode=lambda z: (_csr_from("P", z, (None, self.n_dofs)), z["w"]),
                             persist=persistent(self.mesh), describe=f"mesh {self.mesh.key}")

    def _build_adhesive_quadrature(self):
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
        P = sparse_module().csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(2 * nel * nq, self.n_dofs))
        return P, b.dx.ravel()


def _bases(mesh: Mesh):
    from skfem import Basis, ElementTriP2, ElementVector

    m = mesh.skfem
    e = ElementVector(ElementTriP2())
    return Basis(m, e, intorder=INTORDER_STIFF), Basis(m, e, intorder=INTORDER_MASS, elements=np.flatnonzero(mesh.adhesive))


def _local(basis):
    """Per-element data of a vector P2 basis: gradients (nb,2,2,nel,nq), values, weights, DOFs."""
    nb = basis.Nbfun
    G = np.stack([np.asarray(basis.basis[j][0].grad) for j in range(nb)])
    V = np.stack([np.asarray(basis.basis[j][0]) for j in range(nb)])
    return G, V, np.asarray(basis.dx), np.asarray(basis.element_dofs)


def _to_csr(Ke: np.ndarray, dofs: np.ndarray, n: int) -> "scipy.sparse.csr_matrix":
    """Sum element matrices Ke (nel, nb, nb) with local→global ``dofs`` (nb, nel) into CSR."""
    nel, nb, _ = Ke.shape
    d = dofs.T  # (nel, nb)
    rows = np.broadcast_to(d[:, :, None], (nel, nb, nb)).ravel()
    cols = np.broadcast_to(d[:, None, :], (nel, nb, nb)).ravel()
    M = sparse_module().csr_matrix((Ke.ravel(), (rows, cols)), shape=(n, n))
    M.sum_duplicates()
    return M


def _motor_element_loads(mesh: Mesh, motor: MotorField, basis, e, local=None):
    """Element loads ∫_e N:ε(v_i), shape (nb, nel), and their DOFs; ``local`` = _local(basis)."""
    from skfem import Basis

    lbasis = basis
    if motor.tensor_func is not None:  # a pointwise field (e.g. from an image): integrate it more accurately
        lbasis = Basis(mesh.skfem, e, intorder=INTORDER_MASS)
        local = None
    G, _, w, dofs = local if local is not None else _local(lbasis)
    eps = 0.5 * (G + G.transpose(0, 2, 1, 3, 4))
    xq = np.asarray(lbasis.global_coordinates())  # (2, nel, nq)
    nel, nq = xq.shape[1:]
    region = np.repeat(mesh.motor_region[:, None], nq, axis=1).ravel()
    N = motor.tensors_at(xq.reshape(2, -1), region).reshape(2, 2, nel, nq)
    return np.einsum("abeq,iabeq,eq->ie", N, eps, w, optimize=True), dofs


def _load(fe, dofs, n, weights=None) -> np.ndarray:
    if weights is not None:
        fe = fe * weights[None, :]
    return np.bincount(dofs.ravel(), weights=fe.ravel(), minlength=n)


def assemble(mesh: Mesh, motor: MotorField, pa_motor: Optional[MotorField] = None) -> Operators:
    """Assemble every operator of ``mesh`` with motor field ``motor`` (done once per pair).

    ``pa_motor`` (default: ``motor``) is the orientation of the photoactivated stress; it
    only changes ``f_pa``.

    The forms are those of the module docstring; they are evaluated directly from the basis
    data of scikit-fem (element matrices by ``einsum``, one sparse conversion per operator),
    which is about 2x faster than one ``asm`` call per form and gives the same matrices to
    round-off (tested against ``skfem.asm``).
    """
    from skfem import Basis, ElementTriP2, ElementVector

    m = mesh.skfem
    e = ElementVector(ElementTriP2())
    basis = Basis(m, e, intorder=INTORDER_STIFF)
    adh_idx = np.flatnonzero(mesh.adhesive)
    basis_adh = Basis(m, e, intorder=INTORDER_MASS, elements=adh_idx)
    n = basis.N

    G, _, w, dofs = _local(basis)
    div = G[:, 0, 0] + G[:, 1, 1]  # (nb, nel, nq)
    eps = 0.5 * (G + G.transpose(0, 2, 1, 3, 4))  # (nb, 2, 2, nel, nq)
    K_lam = _to_csr(np.einsum("ieq,jeq,eq->eij", div, div, w, optimize=True), dofs, n)
    K_mu = _to_csr(2.0 * np.einsum("iabeq,jabeq,eq->eij", eps, eps, w, optimize=True), dofs, n)
    _, Va, wa, dofs_a = _local(basis_adh)
    M_adh = _to_csr(np.einsum("iaeq,jaeq,eq->eij", Va, Va, wa, optimize=True), dofs_a, n)

    loc = (G, None, w, dofs)
    fe, fdofs = _motor_element_loads(mesh, motor, basis, e, loc)
    f_motor = _load(fe, fdofs, n)
    if pa_motor is motor:
        pa_motor = None
    pa_w = None if np.all(mesh.pa) else mesh.pa.astype(float)
    if pa_motor is None:
        f_pa = f_motor.copy() if pa_w is None else _load(fe, fdofs, n, pa_w)
    else:
        fe_pa, fdofs = _motor_element_loads(mesh, pa_motor, basis, e, loc)
        f_pa = _load(fe_pa, fdofs, n, pa_w)
    nel = mesh.n_triangles
    log.info("assembled %d DOFs (%d triangles, %d adhesive)", n, nel, len(adh_idx))
    ops = Operators(mesh, motor, K_lam, K_mu, M_adh, f_motor, f_pa, int(n), pa_motor)
    ops.__dict__["basis"], ops.__dict__["basis_adh"] = basis, basis_adh  # already built: keep them
    return ops


# -- persistent cache of the assembled operators ----------------------------------------------

#: bump when assembly changes numerically (old disk-cache entries then miss)
_ASSEMBLY_VERSION = "1"


def mesh_digest(mesh: Mesh) -> str:
    """Hash of the mesh's arrays and tags (the operators' key is the mesh content, not its inputs)."""
    import hashlib

    h = hashlib.sha256()
    for a in (mesh.points, mesh.triangles, mesh.adhesive, mesh.motor_region, mesh.pa):
        a = np.ascontiguousarray(a)
        h.update(f"{a.dtype.str}{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def persistent(mesh: Mesh, motor: MotorField = None) -> bool:
    """Only content-keyed inputs go to the disk cache.

    Region tensors are content; a pointwise field qualifies when its function computes its own
    content key from its data (e.g. :class:`optocell.orientation.OrientationField` hashes the image
    and parameters). A hand-given ``content_key`` is trusted within a process, not across them.
    """
    if not getattr(mesh, "key", None):
        return False
    if motor is None or motor.tensor_func is None:
        return True
    own = getattr(motor.tensor_func, "content_key", None)
    try:
        return callable(own) and str(own()) == motor.content_key
    except Exception:
        return False


def _sparse_arrays(name: str, M) -> dict:
    M = sparse_module().csr_matrix(M)
    return {f"{name}.data": M.data, f"{name}.indices": M.indices, f"{name}.indptr": M.indptr,
            f"{name}.shape": np.asarray(M.shape, dtype=np.int64)}


def _check_csr_arrays(name: str, z: dict, expect=(None, None)) -> tuple:
    """What ``csr_matrix.check_format(full_check=True)`` checks, on the raw arrays (numpy only):
    the shape (``expect``: None = any), index dtypes, monotone ``indptr``, column indices in range."""
    shape = tuple(int(v) for v in z[f"{name}.shape"])
    data, ind, ptr = z[f"{name}.data"], z[f"{name}.indices"], z[f"{name}.indptr"]
    if len(shape) != 2 or any(e is not None and e != s for e, s in zip(expect, shape)):
        raise ValueError(f"{name} has shape {shape}, expected {expect}")
    if ind.dtype.kind != "i" or ptr.dtype.kind != "i" or data.ndim != 1 or ind.ndim != 1 or ptr.shape != (shape[0] + 1,):
        raise ValueError(f"{name}: malformed CSR arrays")
    if ptr[0] != 0 or ptr[-1] != len(ind) or len(ind) != len(data) or np.any(np.diff(ptr) < 0):
        raise ValueError(f"{name}: index pointer does not match the data")
    if len(ind) and (ind.min() < 0 or ind.max() >= shape[1]):
        raise ValueError(f"{name}: column index out of range")
    return shape


def _csr_from(name: str, z: dict, expect=(None, None)):
    """A checked :class:`optocell.csr.CSR` (numpy) of stored arrays: no scipy on a warm run."""
    from .csr import CSR

    shape = _check_csr_arrays(name, z, expect)
    return CSR(z[f"{name}.data"], z[f"{name}.indices"], z[f"{name}.indptr"], shape)


def load_or_assemble(mesh: Mesh, motor: MotorField, pa_motor: Optional[MotorField] = None) -> Operators:
    """:func:`assemble`, through the disk cache (:mod:`optocell.cache`, kind ``ops``).

    The key is the mesh's content (points, triangles, tags), the motor's (and PA motor's) tensors and the assembly version (and, via
    the cache, the optocell version). A hit needs neither gmsh nor scikit-fem: the skfem
    bases are rebuilt only when something asks for them (fields, stress maps, probes).
    """
    from .cache import load_or_build

    def encode(ops: Operators) -> dict:
        return {**_sparse_arrays("K_lam", ops.K_lam), **_sparse_arrays("K_mu", ops.K_mu),
                **_sparse_arrays("M_adh", ops.M_adh), "f_motor": ops.f_motor, "f_pa": ops.f_pa}

    def decode(z: dict) -> Operators:
        n = len(z["f_motor"])
        if z["f_pa"].shape != (n,) or not (np.all(np.isfinite(z["f_motor"])) and np.all(np.isfinite(z["f_pa"]))):
            raise ValueError("load vectors do not match")
        for k in _MATRICES:
            _check_csr_arrays(k, z, (n, n))
        ops = Operators(mesh, motor, None, None, None, z["f_motor"], z["f_pa"], n, pa_motor)
        for k in _MATRICES:  # built on first use (Operators.__getattr__): no scipy on a warm reduced run
            del ops.__dict__[k]
        ops.__dict__["_raw"] = {k: v for k, v in z.items() if k.split(".")[0] in _MATRICES}
        return ops

    if pa_motor is motor:
        pa_motor = None
    pa_key = None if pa_motor is None else pa_motor.key()
    return load_or_build("ops", [_ASSEMBLY_VERSION, mesh_digest(mesh), motor.key(), pa_key, INTORDER_MASS, INTORDER_STIFF],
                         lambda: assemble(mesh, motor, pa_motor), encode=encode, decode=decode,
                         persist=persistent(mesh, motor) and (pa_motor is None or persistent(mesh, pa_motor)),
                         describe=f"mesh {mesh.key}, motor {motor.label}"
                                  + ("" if pa_motor is None else f", PA motor {pa_motor.label}"))


def assemble_reference(mesh: Mesh, motor: MotorField):
    """The same operators with ``skfem.asm`` and UFL-like forms (used to test :func:`assemble`)."""
    from skfem import Basis, BilinearForm, ElementTriP2, ElementVector, LinearForm, asm
    from skfem.helpers import ddot, dot, sym_grad, trace

    m = mesh.skfem
    e = ElementVector(ElementTriP2())
    basis = Basis(m, e, intorder=INTORDER_STIFF if motor.tensor_func is None else INTORDER_MASS)
    basis_adh = Basis(m, e, intorder=INTORDER_MASS, elements=np.flatnonzero(mesh.adhesive))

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

    xq = np.asarray(basis.global_coordinates())
    nel, nq = xq.shape[1:]
    region = np.repeat(mesh.motor_region[:, None], nq, axis=1).ravel()
    N = motor.tensors_at(xq.reshape(2, -1), region).reshape(2, 2, nel, nq)
    return {
        "K_lam": asm(a_lam, basis).tocsr(),
        "K_mu": asm(a_mu, basis).tocsr(),
        "M_adh": asm(a_mass, basis_adh).tocsr(),
        "f_motor": asm(l_motor, basis, N=N),
        "f_pa": asm(l_motor, basis, N=N * mesh.pa[None, None, :, None]),
    }
