#!/usr/bin/python3
"""Legacy-FEniCS (dolfin 2019) reference solver for the contractile-layer time course.

Benchmark-side tool only (never imported by ``optocell``). Runs under the system Python
(``/usr/bin/python3`` with Debian's ``python3-dolfin``), not under the venv::

    /usr/bin/python3 benchmarks/fenics_reference.py --mesh MESH.npz --config CASE.json \\
        --out RESULT.json [--mode listing|reuse|both] [--pin-center] [--lu-method default]
    /usr/bin/python3 benchmarks/fenics_reference.py --mshr-resolution 30 --area 1000 --config CASE.json ...
        (the listing's own mesh, built by mshr as the supplement's listing does)

It solves the supplement's model (Sections 2, 5, 7; the listing of Section 11) with
continuous P2 vector elements on the given straight-sided triangle mesh: Kelvin-Voigt layer
(Eq. 2) on an elastic foundation Y (Eq. 6, only on adhesive triangles), active motor tension
on the right-hand side of the weak form (Eq. 27), backward Euler in time::

    [K_eta + dt (K_E + M_Y)] u_{n+1} = K_eta u_n - dt h_c (sigma_back + sigma_act(t_{n+1})) f

with ``f_i = int N : eps(v_i)`` (N = I for "isotropic", diag(1,0) for "x", diag(0,1) for
"y", Eq. 30). Units: µm, s, nN, kPa; tension nN/µm; Y nN/µm³; energies fJ internally,
reported in pJ. U_s = ½ ∫ (Y²/Y_s)|u|² dA (Eq. 9), F_tot = ∫ Y|u| dA.

Modes
-----
``listing``  the listing's way: a fresh ``solve(a == L, u)`` every step, i.e. matrix and
             RHS assembly plus a new LU factorization per step.
``reuse``    assemble K_eta, K_E + M_Y and f once, factorize the time-step matrix once
             (PETScLUSolver with the operator set once: KSP preonly + LU, factorization
             kept across solves); each step is one mat-vec, one axpy and one
             forward/back substitution.
``both``     runs both and reports the largest relative difference between them.

Differences from the listing (deliberate)
-----------------------------------------
* No Dirichlet pin at the midpoint by default: the foundation Y already removes the rigid
  modes (this is what optocell does). ``--pin-center`` adds the pin (pointwise, at the
  mesh vertex nearest to (0, 0)). NB: the listing's own ``DirichletBC(V, u0,
  DirichletBoundary)`` uses dolfin's default *topological* method, which only looks at
  boundary facets, so it constrains nothing ("Found no facets matching domain for
  boundary condition"; 0 DOFs on the test mesh) - the listing effectively ran unpinned.
* The motor tension is a ``Constant``. The listing builds the active tensor from Python
  floats, which UFL bakes into the form signature: every new sigma_act value triggers a
  fresh FFC JIT compilation (0.24-2.7 s per value for a small test form on this machine),
  which would dominate its run time and is not a property of the method. All forms are
  JIT-compiled once before the modes run (``jit_s`` in the result, ~3 s cold), so the
  per-mode wall times below exclude compilation.
* U_s and F_tot are integrated exactly from the P2 field (8th-order triangle quadrature,
  checked against dolfin ``assemble`` on the final state, ``observables_check``); the listing
  squares nodal values instead (interpolant of |u|², an O(h³) approximation).
* Time from the PA onset t0 = 0, sigma_act = 0 for t < 0; start either from the exact
  static equilibrium under sigma_back (default) or from u = 0 (the listing's run-in).
  The listing's "sigma_act < 1e-8 N/m -> 0" cut-off is not applied.

Measured on this machine (2 cores, Debian dolfin 2019.2.0.dev0, PETSc 3.18.5,
reference netlib BLAS/LAPACK from Debian ``libblas3``/``liblapack3``, i.e.
``update-alternatives`` -> /usr/lib/x86_64-linux-gnu/blas/libblas.so.3, no OpenBLAS):

* disc 1000 µm², gmsh size 0.8 µm (1908 vertices, 3673 triangles, center vertex),
  14976 P2 DOFs, isotropic, sigma_back 4 kPa, l_p 4 µm, static:
  U_s = 0.330943 pJ, F_tot = 364.078 nN. Analytic (Eqs. 11-12) at the nominal
  r0 = 17.8412 µm: 0.331009 pJ -> rel. diff -2.0e-4, which is entirely the polygonal
  boundary (mesh area 999.669 µm²): against the analytic value at the mesh's
  equal-area radius the difference is 1.3e-6 (8.5e-8 at 0.4 µm, 5.4e-9 at 0.2 µm).
  F_tot vs the numerically integrated Eq. 13: -2.2e-4 (same origin). NB Eq. 13 as printed
  has 1/l_p where dimensionally it must be l_p: F_tot = 2π σ0 h_c l_p β(r0/l_p).
  --pin-center changes U_s by 7e-15 relative (2 DOFs pinned at the center vertex).
* 1300-step protocol (l_p 3.75 µm, sigma_back 3.91 kPa, double sigmoid sigma0 1.8 kPa,
  t_act 79 s, t_rel 416 s, tau_act 33 s, tau_rel 60 s, t = -300..1000 s, dt = 1 s):
  ``--lu-method default`` (resolves to UMFPACK in serial):
      listing 128.8 s wall (99.0 ms/step: assembly + factorization + solve),
      reuse     2.77 s wall (setup 0.21 s incl. static solve and one 0.078 s factorization;
                2.0 ms/step, of which 0.6 ms are the U_s/F_tot quadratures);
  ``--lu-method mumps``: listing 152.6 s (117 ms/step), reuse 3.56 s (2.6 ms/step).
  listing vs reuse: max rel. diff 1.6e-12 (U_s), 9e-13 (F_tot); UMFPACK vs MUMPS 3e-14.
  Baseline flat from the first step (static start); peak U_s 0.70628 pJ at t = 215 s,
  baseline 0.341751 pJ. A u = 0 start needs ~200 s of run-in (tau_c = 10 s) to reach
  the static baseline to 3e-6.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import subprocess
import sys
import time

import numpy as np

# --- Table 1 (lab units: kPa, kPa·s, µm) -------------------------------------------------
DEFAULT_PARAMS = {
    "E_c_kPa": 10.0,
    "eta_c_kPa_s": 100.0,
    "nu_c": 0.5,
    "h_c_um": 1.0,
    "E_s_kPa": 4.47,
    "nu_s": 0.5,
    "h_s_um": 50.0,
    "L_c_um": 50.0,
}

MOTOR_TENSORS = {
    "isotropic": ((1.0, 0.0), (0.0, 1.0)),
    "x": ((1.0, 0.0), (0.0, 0.0)),
    "y": ((0.0, 0.0), (0.0, 1.0)),
}

QUAD_DEGREE = 8
FJ_PER_PJ = 1000.0


class InputError(Exception):
    """Bad mesh / config (exit status 1, one line)."""


# --- physics (pure python) ---------------------------------------------------------------
def derived_params(params: dict, lp_um: float) -> dict:
    Ec, eta, nu, h = params["E_c_kPa"], params["eta_c_kPa_s"], params["nu_c"], params["h_c_um"]
    Es, nus, hs, Lc = params["E_s_kPa"], params["nu_s"], params["h_s_um"], params["L_c_um"]
    lam_E = Ec * h * nu / (1.0 - nu**2)
    mu_E = Ec * h / (2.0 * (1.0 + nu))
    lam_eta = eta * h * nu / (1.0 - nu**2)
    mu_eta = eta * h / (2.0 * (1.0 + nu))
    h_eff = 1.0 / (1.0 / (hs * 2.0 * math.pi * (1.0 + nus)) + 1.0 / Lc)
    Y_s = math.pi * Es / h_eff
    Y = (lam_E + 2.0 * mu_E) / lp_um**2
    return {
        "lame_lambda_nN_per_um": lam_E,
        "lame_mu_nN_per_um": mu_E,
        "lame_lambda_eta_nN_s_per_um": lam_eta,
        "lame_mu_eta_nN_s_per_um": mu_eta,
        "h_eff_um": h_eff,
        "Y_s_nN_per_um3": Y_s,
        "Y_nN_per_um3": Y,
        "lp_um": lp_um,
        "h_c_um": h,
        "tau_c_s": eta / Ec,
    }


def _logistic(z: float) -> float:
    if z >= 0.0:
        return 1.0 / (1.0 + math.exp(-z))
    e = math.exp(z)
    return e / (1.0 + e)


def sigma_act_kPa(t: float, prof: dict | None) -> float:
    """PA stress [kPa] at time t [s] measured from the PA onset (0 for t < 0)."""
    if prof is None or prof["kind"] == "none" or t < 0.0:
        return 0.0
    s0 = prof["sigma0_kPa"]
    if prof["kind"] == "double-sigmoid":  # Eq. 34
        up = _logistic((t - prof["t_act_s"]) / prof["tau_act_s"])
        down = 1.0 - _logistic((t - prof["t_rel_s"]) / prof["tau_rel_s"])
        return s0 * up * down
    if prof["kind"] == "exponential":  # Eq. 33 / the listing, t0 = 0
        ta = prof["t_act_s"]
        if t <= ta:
            return s0 * (1.0 - math.exp(-t / prof["tau_act_s"]))
        peak = s0 * (1.0 - math.exp(-ta / prof["tau_act_s"]))
        return peak * math.exp(-(t - ta) / prof["tau_rel_s"])
    raise InputError(f"profile.kind: one of double-sigmoid, exponential, none; got {prof['kind']!r}")


# --- input -------------------------------------------------------------------------------
def _num(d: dict, key: str, where: str, positive=False, allow_zero=True) -> float:
    if key not in d:
        raise InputError(f"{where}{key}: required number")
    try:
        x = float(d[key])
    except (TypeError, ValueError):
        raise InputError(f"{where}{key}: expected a number, got {d[key]!r}") from None
    if not math.isfinite(x):
        raise InputError(f"{where}{key}: expected a finite number, got {d[key]!r}")
    if positive and not (x > 0 or (allow_zero and x == 0)):
        raise InputError(f"{where}{key}: must be {'>= 0' if allow_zero else '> 0'}, got {x}")
    return x


def load_case(path: str) -> dict:
    try:
        with open(path) as fh:
            raw = json.load(fh)
    except (OSError, ValueError) as exc:
        raise InputError(f"config: cannot read JSON {path}: {exc}") from None
    if not isinstance(raw, dict):
        raise InputError("config: expected a JSON object")
    case = {
        "lp_um": _num(raw, "lp_um", "", positive=True, allow_zero=False),
        "sigma_back_kPa": _num(raw, "sigma_back_kPa", ""),
        "motor": raw.get("motor", "isotropic"),
        "start": raw.get("start", "static"),
    }
    if case["motor"] not in MOTOR_TENSORS:
        raise InputError(f"motor: one of {', '.join(MOTOR_TENSORS)}; got {case['motor']!r}")
    if case["start"] not in ("static", "zero"):
        raise InputError(f"start: one of static, zero; got {case['start']!r}")
    prof = raw.get("profile")
    if prof is None or (isinstance(prof, dict) and prof.get("kind") == "none"):
        case["profile"] = None
    else:
        if not isinstance(prof, dict):
            raise InputError("profile: expected an object with kind, sigma0_kPa, ...")
        kind = prof.get("kind")
        if kind not in ("double-sigmoid", "exponential"):
            raise InputError(f"profile.kind: one of double-sigmoid, exponential, none; got {kind!r}")
        p = {"kind": kind, "sigma0_kPa": _num(prof, "sigma0_kPa", "profile.")}
        p["t_act_s"] = _num(prof, "t_act_s", "profile.")
        p["tau_act_s"] = _num(prof, "tau_act_s", "profile.", positive=True, allow_zero=False)
        p["tau_rel_s"] = _num(prof, "tau_rel_s", "profile.", positive=True, allow_zero=False)
        if kind == "double-sigmoid":
            p["t_rel_s"] = _num(prof, "t_rel_s", "profile.")
        elif "t_rel_s" in prof:
            p["t_rel_s"] = _num(prof, "t_rel_s", "profile.")
        case["profile"] = p
    case["t_start_s"] = _num(raw, "t_start_s", "")
    case["t_end_s"] = _num(raw, "t_end_s", "")
    case["dt_s"] = _num(raw, "dt_s", "", positive=True, allow_zero=False)
    span = case["t_end_s"] - case["t_start_s"]
    if span < 0:
        raise InputError("t_end_s: must be >= t_start_s")
    steps = int(round(span / case["dt_s"]))
    if abs(steps * case["dt_s"] - span) > 1e-9 * max(1.0, abs(span)):
        raise InputError("dt_s: (t_end_s - t_start_s) must be a whole multiple of dt_s")
    case["steps"] = steps
    params = dict(DEFAULT_PARAMS)
    for key, val in (raw.get("params") or {}).items():
        if key not in DEFAULT_PARAMS:
            raise InputError(f"params.{key}: unknown; allowed {', '.join(DEFAULT_PARAMS)}")
        params[key] = _num({key: val}, key, "params.", positive=True, allow_zero=False)
    for key in ("nu_c", "nu_s"):
        if not (-1.0 < params[key] < 1.0):
            raise InputError(f"params.{key}: Poisson ratio must lie in (-1, 1)")
    case["params"] = params
    return case


def load_mesh(path: str):
    try:
        data = np.load(path)
    except (OSError, ValueError) as exc:
        raise InputError(f"mesh: cannot read npz {path}: {exc}") from None
    if "points" not in data or "triangles" not in data:
        raise InputError("mesh: npz must hold 'points' (N,2) and 'triangles' (M,3)")
    pts = np.asarray(data["points"], dtype=np.float64)
    tri = np.asarray(data["triangles"])
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3:
        raise InputError(f"mesh.points: expected shape (N,2), got {pts.shape}")
    if tri.ndim != 2 or tri.shape[1] != 3 or len(tri) < 1 or not np.issubdtype(tri.dtype, np.integer):
        raise InputError(f"mesh.triangles: expected integer shape (M,3), got {tri.shape} {tri.dtype}")
    if tri.min() < 0 or tri.max() >= len(pts):
        raise InputError("mesh.triangles: vertex index out of range")
    if not np.all(np.isfinite(pts)):
        raise InputError("mesh.points: non-finite coordinates")
    p0, p1, p2 = pts[tri[:, 0]], pts[tri[:, 1]], pts[tri[:, 2]]
    det = (p1[:, 0] - p0[:, 0]) * (p2[:, 1] - p0[:, 1]) - (p1[:, 1] - p0[:, 1]) * (p2[:, 0] - p0[:, 0])
    if np.any(np.abs(det) <= 1e-14 * np.max(np.abs(det))):
        raise InputError("mesh.triangles: degenerate (zero-area) triangle")
    if "adhesive" in data:
        adh = np.asarray(data["adhesive"]).astype(bool).ravel()
        if adh.shape != (len(tri),):
            raise InputError(f"mesh.adhesive: expected shape ({len(tri)},), got {adh.shape}")
    else:
        adh = np.ones(len(tri), dtype=bool)
    return pts, tri.astype(np.int64), adh


def mshr_mesh(df, area_um2: float, resolution: int):
    """The mesh the supplement's listing is run on: mshr's Circle of area ``area_um2`` at
    ``resolution`` (the listing's ``generate_mesh(Circle(Point(0, 0), r0), 30)``), as arrays."""
    try:
        import mshr
    except ImportError:
        raise InputError("--mshr-resolution: python3-mshr is not installed (apt-get install python3-mshr)") from None
    if not (resolution >= 1 and area_um2 > 0):
        raise InputError("--mshr-resolution: must be >= 1 with --area > 0")
    r0 = float(np.sqrt(area_um2 / np.pi))
    m = mshr.generate_mesh(mshr.Circle(df.Point(0.0, 0.0), r0), int(resolution))
    pts = np.asarray(m.coordinates(), dtype=np.float64)[:, :2]
    tri = np.asarray(m.cells(), dtype=np.int64)
    return pts, tri, np.ones(len(tri), dtype=bool)


# --- environment report ------------------------------------------------------------------
def _run(cmd):
    try:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        return ""


def blas_report() -> dict:
    """BLAS/LAPACK really mapped into this process (after importing dolfin/PETSc)."""
    libs = set()
    try:
        with open("/proc/self/maps") as fh:
            for line in fh:
                path = line.split()[-1] if len(line.split()) >= 6 else ""
                name = os.path.basename(path).lower()
                if re.search(r"(blas|lapack|mkl|blis|atlas|flexiblas)", name) and "combblas" not in name \
                        and "graphblas" not in name:
                    libs.add(os.path.realpath(path))
    except OSError:
        pass
    loaded = []
    for lib in sorted(libs):
        pkg = _run(["dpkg", "-S", lib]).split(":")[0].strip()
        loaded.append({"path": lib, "package": pkg or None})
    alts = {}
    for alt in ("libblas.so.3-x86_64-linux-gnu", "liblapack.so.3-x86_64-linux-gnu"):
        out = _run(["update-alternatives", "--display", alt])
        m = re.search(r"link currently points to (\S+)", out)
        if m:
            alts[alt] = m.group(1)
    names = " ".join((d["package"] or "") + " " + d["path"] for d in loaded).lower()
    if "openblas" in names:
        kind = "OpenBLAS"
    elif "mkl" in names:
        kind = "Intel MKL"
    elif "blis" in names:
        kind = "BLIS"
    elif "atlas" in names:
        kind = "ATLAS"
    elif "libblas3" in names or "/blas/libblas.so" in names:
        kind = "reference netlib BLAS/LAPACK (Debian libblas3/liblapack3, unoptimized)"
    else:
        kind = "unknown"
    return {"summary": kind, "loaded_libraries": loaded, "alternatives": alts}


# --- FE machinery (dolfin) ---------------------------------------------------------------
class Problem:
    def __init__(self, df, pts, tri, adh, case, pin_center=False):
        self.df = df
        self.case = case
        self.phys = derived_params(case["params"], case["lp_um"])
        t0 = time.perf_counter()
        mesh = df.Mesh()
        ed = df.MeshEditor()
        ed.open(mesh, "triangle", 2, 2)
        ed.init_vertices(len(pts))
        for i, p in enumerate(pts):
            ed.add_vertex(i, p)
        ed.init_cells(len(tri))
        cells = tri.astype(np.uintp)
        for i, c in enumerate(cells):
            ed.add_cell(i, c)
        ed.close()
        self.mesh = mesh
        self.mesh_s = time.perf_counter() - t0
        self.adh = adh
        self.pin_center = pin_center

    # Function spaces, forms; cheap once JIT-compiled.
    def build(self):
        df, ph = self.df, self.phys
        mesh = self.mesh
        V = df.VectorFunctionSpace(mesh, "CG", 2)
        self.V = V
        W0 = df.FunctionSpace(mesh, "DG", 0)
        Yf = df.Function(W0)
        dm0 = W0.dofmap()
        idx = np.array([dm0.cell_dofs(c)[0] for c in range(mesh.num_cells())], dtype=np.int64)
        yvals = np.zeros(W0.dim())
        yvals[idx] = np.where(self.adh, ph["Y_nN_per_um3"], 0.0)
        Yf.vector().set_local(yvals)
        Yf.vector().apply("insert")
        self.Yf = Yf
        u, v = df.TrialFunction(V), df.TestFunction(V)
        self.v = v
        lamE, muE = df.Constant(ph["lame_lambda_nN_per_um"]), df.Constant(ph["lame_mu_nN_per_um"])
        lamH, muH = df.Constant(ph["lame_lambda_eta_nN_s_per_um"]), df.Constant(ph["lame_mu_eta_nN_s_per_um"])
        self.lamH, self.muH = lamH, muH

        def eps(w):
            return df.sym(df.grad(w))

        def sig(w, lam, mu):
            return lam * df.tr(eps(w)) * df.Identity(2) + 2.0 * mu * eps(w)

        self.eps, self.sig = eps, sig
        self.N = df.as_matrix(MOTOR_TENSORS[self.case["motor"]])
        self.dt = df.Constant(self.case["dt_s"])
        self.s = df.Constant(0.0)  # total motor tension h_c (sigma_back + sigma_act) [nN/µm]
        dx = df.dx
        self.k_E = df.inner(sig(u, lamE, muE), eps(v)) * dx
        self.k_eta = df.inner(sig(u, lamH, muH), eps(v)) * dx
        self.m_Y = Yf * df.inner(u, v) * dx
        self.f = df.inner(self.N, eps(v)) * dx
        self.a_static = self.k_E + self.m_Y
        self.a_step = self.k_eta + self.dt * (self.k_E + self.m_Y)
        self.bcs = self._pin_bcs() if self.pin_center else []
        self._setup_observables()

    def _pin_bcs(self):
        df = self.df
        X = self.mesh.coordinates()
        k = int(np.argmin(np.hypot(X[:, 0], X[:, 1])))
        xc, yc = float(X[k, 0]), float(X[k, 1])
        scale = float(np.ptp(X, axis=0).max())
        tol = 1e-9 * max(scale, 1.0)
        dist = math.hypot(xc, yc)
        if dist > 1e-6 * max(scale, 1.0):
            print(f"warning: no mesh vertex at (0,0); pinning the nearest vertex at "
                  f"({xc:.4g}, {yc:.4g})", file=sys.stderr)

        def at_center(x, on_boundary):
            return abs(x[0] - xc) < tol and abs(x[1] - yc) < tol

        bc = df.DirichletBC(self.V, df.Constant((0.0, 0.0)), at_center, method="pointwise")
        self.pin_info = {"method": "pointwise", "vertex_xy_um": [xc, yc], "distance_from_origin_um": dist,
                         "n_constrained_dofs": len(bc.get_boundary_values())}
        # what the listing's own BC (default topological method) would constrain:
        df.set_log_level(df.LogLevel.ERROR)  # it warns "Found no facets matching domain"
        with_listing = df.DirichletBC(self.V, df.Constant((0.0, 0.0)),
                                      lambda x, ob: df.near(x[0], 0.0) and df.near(x[1], 0.0))
        self.pin_info["listing_topological_bc_dofs"] = len(with_listing.get_boundary_values())
        df.set_log_level(df.LogLevel.WARNING)
        return [bc]

    def _setup_observables(self):
        """Exact quadrature of U_s and F_tot from the P2 dof vector (numpy, same in both modes)."""
        import FIAT

        df, mesh, V = self.df, self.mesh, self.V
        q = FIAT.create_quadrature(FIAT.ufc_simplex(2), QUAD_DEGREE)
        ref = np.asarray(q.get_points())
        w = np.asarray(q.get_weights())
        w = w / w.sum()
        ncell = mesh.num_cells()
        dm_x, dm_y = V.sub(0).dofmap(), V.sub(1).dofmap()
        self.cd_x = np.array([dm_x.cell_dofs(c) for c in range(ncell)], dtype=np.int64)
        self.cd_y = np.array([dm_y.cell_dofs(c) for c in range(ncell)], dtype=np.int64)
        X = mesh.coordinates()
        C = mesh.cells()
        v0, v1, v2 = X[C[:, 0]], X[C[:, 1]], X[C[:, 2]]
        area = 0.5 * np.abs((v1[:, 0] - v0[:, 0]) * (v2[:, 1] - v0[:, 1])
                            - (v1[:, 1] - v0[:, 1]) * (v2[:, 0] - v0[:, 0]))
        # affine P2: basis values at reference points are the same on every cell
        el = V.sub(0).element()
        cell0 = df.Cell(mesh, 0)
        coords = np.asarray(cell0.get_vertex_coordinates(), dtype=np.float64)
        c3 = coords.reshape(3, 2)
        phys = c3[0] + ref[:, :1] * (c3[1] - c3[0]) + ref[:, 1:2] * (c3[2] - c3[0])
        self.Phi = np.array([np.asarray(el.evaluate_basis_all(p, coords, 0)).ravel() for p in phys])  # (nq, 6)
        Yc = np.where(self.adh, self.phys["Y_nN_per_um3"], 0.0)
        self.wY2 = (0.5 / self.phys["Y_s_nN_per_um3"]) * (Yc**2 * area)[:, None] * w[None, :]
        self.wY = (Yc * area)[:, None] * w[None, :]

    def observables(self, uvec: np.ndarray):
        ux = uvec[self.cd_x] @ self.Phi.T
        uy = uvec[self.cd_y] @ self.Phi.T
        m2 = ux * ux + uy * uy
        U = float(np.sum(self.wY2 * m2)) / FJ_PER_PJ
        F = float(np.sum(self.wY * np.sqrt(m2)))
        return U, F

    def observables_by_forms(self, u):
        df = self.df
        Ys = self.phys["Y_s_nN_per_um3"]
        U = df.assemble(0.5 * self.Yf**2 / Ys * df.inner(u, u) * df.dx) / FJ_PER_PJ
        F = df.assemble(self.Yf * df.sqrt(df.inner(u, u))
                        * df.dx(metadata={"quadrature_degree": QUAD_DEGREE}))
        return U, F

    def tension(self, t):
        return self.case["params"]["h_c_um"] * (self.case["sigma_back_kPa"]
                                                + sigma_act_kPa(t, self.case["profile"]))

    def times(self):
        c = self.case
        return [c["t_start_s"] + n * c["dt_s"] for n in range(c["steps"] + 1)]

    def jit(self):
        """Compile every form once (kept out of the per-mode timings)."""
        df = self.df
        uold = df.Function(self.V)
        L = df.inner(self.sig(uold, self.lamH, self.muH), self.eps(self.v)) * df.dx \
            - self.dt * self.s * self.f
        for form in (self.k_E, self.k_eta, self.m_Y, self.f, self.a_static, self.a_step, L,
                     -self.s * self.f):
            df.Form(form)
        self.observables_by_forms(uold)

    # ---- modes ---------------------------------------------------------------------------
    def run_listing(self, lu_method):
        df = self.df
        t_setup = time.perf_counter()
        V = self.V
        u = df.Function(V)
        uold = df.Function(V)
        s, dt, f = self.s, self.dt, self.f
        sp = {"linear_solver": lu_method}
        times = self.times()
        if self.case["start"] == "static":
            s.assign(self.case["params"]["h_c_um"] * self.case["sigma_back_kPa"])
            df.solve(self.a_static == -s * f, u, self.bcs, solver_parameters=sp)
        uold.assign(u)
        L = df.inner(self.sig(uold, self.lamH, self.muH), self.eps(self.v)) * df.dx - dt * s * f
        U0, F0 = self.observables(u.vector().get_local())
        setup_s = time.perf_counter() - t_setup
        E, Fs = [U0], [F0]
        t_loop = time.perf_counter()
        obs_s = 0.0
        for t in times[1:]:
            s.assign(self.tension(t))
            df.solve(self.a_step == L, u, self.bcs, solver_parameters=sp)
            uold.assign(u)
            t1 = time.perf_counter()
            U, F = self.observables(u.vector().get_local())
            obs_s += time.perf_counter() - t1
            E.append(U)
            Fs.append(F)
        loop_s = time.perf_counter() - t_loop
        self.last_u = u
        return self._pack(times, E, Fs, setup_s, loop_s, obs_s, lu_method,
                          note="fresh solve(a == L, u) per step: assemble + factorize + solve")

    def run_reuse(self, lu_method):
        df = self.df
        t_setup = time.perf_counter()
        V = self.V
        u = df.Function(V)
        x = u.vector()
        times = self.times()
        A = df.PETScMatrix()
        df.assemble(self.a_step, tensor=A)
        Keta = df.PETScMatrix()
        df.assemble(self.k_eta, tensor=Keta)
        fvec = df.PETScVector()
        df.assemble(self.f, tensor=fvec)
        for bc in self.bcs:
            bc.apply(A)
        if self.case["start"] == "static":
            S = df.PETScMatrix()
            df.assemble(self.a_static, tensor=S)
            b0 = fvec.copy()
            b0 *= -self.case["params"]["h_c_um"] * self.case["sigma_back_kPa"]
            for bc in self.bcs:
                bc.apply(S, b0)
            static_solver = df.PETScLUSolver(S, lu_method)
            static_solver.solve(x, b0)
            del static_solver, S
        solver = df.PETScLUSolver(A, lu_method)
        package = _factor_package(solver)
        b = fvec.copy()
        # factorize now (setup) with a dummy solve into a scratch vector
        t_fact = time.perf_counter()
        scratch = fvec.copy()
        solver.solve(scratch, fvec)
        factor_s = time.perf_counter() - t_fact
        U0, F0 = self.observables(x.get_local())
        setup_s = time.perf_counter() - t_setup
        E, Fs = [U0], [F0]
        dtv = self.case["dt_s"]
        obs_s = 0.0
        t_loop = time.perf_counter()
        for t in times[1:]:
            Keta.mult(x, b)
            b.axpy(-dtv * self.tension(t), fvec)
            for bc in self.bcs:
                bc.apply(b)
            solver.solve(x, b)
            t1 = time.perf_counter()
            U, F = self.observables(x.get_local())
            obs_s += time.perf_counter() - t1
            E.append(U)
            Fs.append(F)
        loop_s = time.perf_counter() - t_loop
        self.last_u = u
        res = self._pack(times, E, Fs, setup_s, loop_s, obs_s, lu_method,
                         note="A = K_eta + dt (K_E + M_Y) assembled and factorized once; "
                              "per step b = K_eta u_n - dt h_c sigma(t) f and one LU solve")
        res["factorization_s"] = factor_s
        res["lu_package"] = package
        return res

    def _pack(self, times, E, Fs, setup_s, loop_s, obs_s, lu_method, note):
        return {
            "time_s": times,
            "strain_energy_pJ": E,
            "total_force_nN": Fs,
            "wall_s": setup_s + loop_s,
            "setup_s": setup_s,
            "loop_s": loop_s,
            "observables_s": obs_s,
            "per_step_ms": 1e3 * loop_s / max(1, len(times) - 1),
            "n_dofs": self.V.dim(),
            "steps": len(times) - 1,
            "lu_method": lu_method,
            "note": note,
        }


def _factor_package(solver):
    try:
        pc = solver.ksp().getPC()
        return pc.getFactorSolverType()
    except Exception:  # petsc4py missing or before setup
        return None


def resolve_default_lu(df, V, lu_method):
    """Which PETSc factorization package dolfin uses for ``lu_method`` (serial)."""
    try:
        u, v = df.TrialFunction(V), df.TestFunction(V)
        A = df.assemble(df.inner(u, v) * df.dx)
        b = df.assemble(df.inner(df.Constant((1.0, 1.0)), v) * df.dx)
        x = b.copy()
        s = df.PETScLUSolver(df.as_backend_type(A), lu_method)
        s.solve(x, df.as_backend_type(b))
        return _factor_package(s)
    except Exception:
        return None


def max_rel_diff(a, b):
    a, b = np.asarray(a), np.asarray(b)
    scale = max(np.max(np.abs(a)), np.max(np.abs(b)), 1e-300)
    return float(np.max(np.abs(a - b)) / scale)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mesh", help="npz with points (N,2) [µm], triangles (M,3), [adhesive (M,)]")
    ap.add_argument("--mshr-resolution", type=int, default=None,
                    help="instead of --mesh: the listing's own mesh, mshr.generate_mesh(Circle(0, r0), N) "
                         "of a disc of --area (the whole disc adhesive); needs python3-mshr")
    ap.add_argument("--area", type=float, default=1000.0, help="with --mshr-resolution: disc area [µm²]")
    ap.add_argument("--config", required=True, help="case JSON")
    ap.add_argument("--out", required=True, help="result JSON")
    ap.add_argument("--mode", choices=("listing", "reuse", "both"), default="both")
    ap.add_argument("--pin-center", action="store_true",
                    help="add the listing's point Dirichlet BC u = 0 at the midpoint")
    ap.add_argument("--lu-method", default="default",
                    help="dolfin LU method (default, mumps, umfpack, superlu, petsc); same for both modes")
    args = ap.parse_args(argv)

    try:
        import dolfin as df
    except Exception:
        print("python3-dolfin not installed", file=sys.stderr)
        return 3

    try:
        case = load_case(args.config)
        if args.mshr_resolution is not None:
            pts, tri, adh = mshr_mesh(df, args.area, args.mshr_resolution)
        elif args.mesh is None:
            raise InputError("give --mesh MESH.npz or --mshr-resolution N")
        else:
            pts, tri, adh = load_mesh(args.mesh)
        if args.lu_method not in [m for m in ("default", "mumps", "umfpack", "superlu", "superlu_dist", "petsc")
                                  if df.has_lu_solver_method(m)]:
            raise InputError(f"--lu-method: not available in this dolfin: {args.lu_method!r}")
    except InputError as exc:
        print(str(exc), file=sys.stderr)
        return 1

    try:
        df.set_log_level(df.LogLevel.WARNING)
        import logging

        for name in ("FFC", "UFL", "dijitso", "dolfin"):
            logging.getLogger(name).setLevel(logging.WARNING)
        t0 = time.perf_counter()
        prob = Problem(df, pts, tri, adh, case, pin_center=args.pin_center)
        prob.build()
        build_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        prob.jit()
        jit_s = time.perf_counter() - t0
        out = {
            "dolfin_version": df.__version__,
            "linear_algebra_backend": df.parameters["linear_algebra_backend"],
            "petsc_version": _petsc_version(),
            "lu_method": args.lu_method,
            "lu_package": resolve_default_lu(df, prob.V, args.lu_method),
            "python": sys.version.split()[0],
            "machine": {"nproc": os.cpu_count(), "platform": platform.platform()},
            "mesh": {"n_vertices": int(len(pts)), "n_triangles": int(len(tri)),
                     "n_adhesive": int(adh.sum()), "build_s": prob.mesh_s},
            "element": "CG2 vector",
            "n_dofs": prob.V.dim(),
            "spaces_and_forms_s": build_s,
            "jit_s": jit_s,
            "case": case,
            "derived": prob.phys,
            "pin_center": getattr(prob, "pin_info", False) if args.pin_center else False,
        }
        modes = ["listing", "reuse"] if args.mode == "both" else [args.mode]
        for mode in modes:
            res = prob.run_listing(args.lu_method) if mode == "listing" else prob.run_reuse(args.lu_method)
            out[mode] = res
            if "observables_check" not in out:
                Un, Fn = prob.observables(prob.last_u.vector().get_local())
                Uf, Ff = prob.observables_by_forms(prob.last_u)
                out["observables_check"] = {"at": "final state", "strain_energy_pJ_numpy": Un,
                                            "strain_energy_pJ_dolfin": Uf, "total_force_nN_numpy": Fn,
                                            "total_force_nN_dolfin": Ff}
        if len(modes) == 2:
            out["listing_vs_reuse_max_rel_diff"] = {
                "strain_energy": max_rel_diff(out["listing"]["strain_energy_pJ"], out["reuse"]["strain_energy_pJ"]),
                "total_force": max_rel_diff(out["listing"]["total_force_nN"], out["reuse"]["total_force_nN"]),
            }
        out["blas"] = blas_report()
        tmp = args.out + ".tmp"
        with open(tmp, "w") as fh:
            json.dump(out, fh, indent=1)
        os.replace(tmp, args.out)
    except InputError as exc:
        print(str(exc), file=sys.stderr)
        return 1
    except Exception as exc:  # runtime failure: one line, status 2
        print(f"fenics_reference: {type(exc).__name__}: {exc}".replace("\n", " "), file=sys.stderr)
        return 2
    return 0


def _petsc_version():
    try:
        from petsc4py import PETSc

        return ".".join(str(x) for x in PETSc.Sys.getVersion())
    except Exception:
        return None


if __name__ == "__main__":
    sys.exit(main())
