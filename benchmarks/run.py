"""Side-by-side benchmark of optocell against the legacy-FEniCS reference, in ONE run.

    .venv/bin/python benchmarks/run.py [--quick] [--no-fenics] [--out FILE]

Prints (and with ``--out`` also writes) one text report with four sections:

1. The listing protocol (issues 3 and 5): disc 1000 µm², Kelvin-Voigt, isotropic motor,
   l_p 3.75 µm, σ_back 3.91 kPa, double sigmoid σ0 1.8 kPa, t_act 79 s, t_rel 416 s,
   τ_act 33 s, τ_rel 60 s, t = -300..1000 s, dt 1 s (1300 steps), on the optocell gmsh mesh of
   size 0.8 µm (~15k P2 DOFs). The SAME points/triangles/adhesive tags (the arrays that
   ``optocell.mesh.export_npz`` writes) are handed to ``fenics_bridge.run_fenics``, so both codes
   solve the same discretization (checked by a hash of the arrays the cold workers mesh).

   a  legacy FEniCS the listing's way (fresh ``solve(a == L, u)`` every step)  [reference]
   b  legacy FEniCS, one factorization reused (PETScLUSolver)
   c  optocell full FE, cold: fresh subprocess, ``OPTOCELL_CACHE_DIR=off`` (no on-disk mesh
      cache), imports done before the clock starts; times gmsh meshing + assembly + both
      factorizations + 1300 backward-Euler steps (``simulate(..., backend="full",
      with_force=False)``)
   c' optocell full FE, warm: same system object again (mesh, operators, factorizations
      cached), i.e. the time stepping alone
   d  optocell reduced, cold: as c but ``backend="reduced"`` (meshing + assembly + one
      factorization + Lanczos/Ritz build + a-posteriori checks + 1300 modal steps)
   d' optocell reduced, warm: system and reduced model cached (what a fit sees per evaluation)

   For FEniCS, ``wall_s`` is what ``fenics_reference.py`` measures around each mode: matrix/RHS
   assembly, factorization(s), the static start and the 1300 steps incl. the U_s/F_tot
   quadratures; it excludes dolfin's mesh/function-space set-up and the one-off FFC JIT
   compilation (printed separately). U_s(t) agreement is max_t |U_s - U_ref| / U_ref over all
   1301 output times, against row a (else b, else c).

2. One 5-parameter PA fit (Kelvin-Voigt + double sigmoid) and the 9-combination model selection
   on a synthetic Disc-1000 curve (preset ``disc1000``: truth simulated with dt 0.25 s, sampled
   every 10 s from -300 to 1000 s, 2 % Gaussian noise, seed 0, the noise std given as sem).
   "first" includes everything after the system is built (Forward set-up, reduced-model checks
   for the new step size); the target is checked on the median of the following repeats.

3. Set-up scaling: for ~1e4, 1e5, 1e6 DOFs, one fresh subprocess per size (cache off): mesh,
   assembly, static factorization, reduced model (build + checks + the 1300-step run), and peak
   memory = ``resource.getrusage(RUSAGE_SELF).ru_maxrss`` of that subprocess (includes the
   ~0.1 GiB of the interpreter and imports, printed as "after imports").

4. Machine facts: cores, load average (other jobs share this machine), numpy's BLAS, the BLAS
   environment variables (OPENBLAS_CORETYPE is set by the machine and is NOT changed here),
   optocell's sparse solver backend, FEniCS's BLAS/LU from the bridge result.

5. Whole process (issue 13, ``whole_process.py``): every README command as a fresh
   ``python -m optocell`` process, cold (empty cache dir) and warm (the cache the previous run
   left), side by side with legacy FEniCS the listing's way as a whole process; the 151-point
   fit, the 60-frame 1-h recording (fit and selection, whole process and in-process),
   ``oc.simulate`` with F_tot, and ``batch_speed.py`` with 1000 cells on 2 workers; targets
   with PASS/FAIL. ``--only-whole`` runs just this section (and 4), ``--no-whole`` skips it.

``--quick``: fewer repeats, no 1e6-DOF size, no listing-way FEniCS row (row b becomes the
reference). ``--no-fenics``: skip rows a and b (row c becomes the reference). FEniCS rows are
skipped with a message when ``fenics_bridge.fenics_available()`` is False.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import hashlib
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

# --- the listing protocol (issues 3/5) --------------------------------------------------------
AREA_UM2 = 1000.0
from fenics_bridge import DT_S, LP_UM, MOTOR, PA, SIGMA_BACK_KPA, T_END_S, T_START_S, Report, fenics_case  # noqa: E402,F401
LAW = "kelvin-voigt"
MESH_SIZE_UM = 0.8  # -> ~15k P2 DOFs on the 1000 µm² disc
GRADED_GRADING = 3.0  # row e: optocell default grading; same accuracy as the uniform mesh
# set-up scaling: mesh sizes that give ~1e4, 1e5, 1e6 P2 DOFs on the disc (DOFs ~ 1.5e4 (0.8/h)²)
SCALING = (("1e4", 0.99), ("1e5", 0.305), ("1e6", 0.096))
MEM_LIMIT_GIB = 8.0

# imported in the workers BEFORE the clock starts ("imports excluded"): optocell imports these
# lazily on first use
PREIMPORT = ("skfem", "skfem.helpers", "gmsh", "scipy.linalg", "scipy.sparse.linalg",
             "cholespy")

TARGETS = {
    "i3_speed": 50.0,  # issue 3: optocell >= 50x faster than (a)
    "i3_agree": 5e-3,  # issue 3: agreement < 0.5 %
    "i5_vs_a": 1000.0,  # issue 5: reduced >= 1000x faster than (a), incl. assembly + set-up
    "i5_vs_b": 30.0,  # issue 5: reduced >= 30x faster than (b), incl. assembly + set-up
    "i5_agree": 1e-8,  # issue 5: reduced vs full <= 1e-8
    "i5_fit": 0.5,
    "i5_sel": 5.0,
    "i4_fit": 2.0,
    "i4_sel": 30.0,
}


def _protocol():
    from optocell.activation import DoubleSigmoid
    from optocell.timecourse import Protocol

    prof = DoubleSigmoid(PA["sigma0_kPa"], PA["t_act_s"], PA["t_rel_s"], PA["tau_act_s"], PA["tau_rel_s"])
    return Protocol(SIGMA_BACK_KPA, prof, LAW, T_START_S, T_END_S, DT_S)


def _uniform_kwargs(fn, name) -> dict:
    """``{name: 1.0}`` when ``fn`` takes a mesh-grading argument (uniform mesh), else ``{}``.

    Newer optocell grades the mesh (h at the boundary, up to GRADING·h inside); rows 1 and 3 use
    a uniform mesh so that h = 0.8 µm gives the ≥ 14k DOFs of the FEniCS reference and h sets
    the DOF count of the scaling sizes. The fit row keeps the library defaults.
    """
    import inspect

    try:
        return {name: 1.0} if name in inspect.signature(fn).parameters else {}
    except (TypeError, ValueError):
        return {}


def _build(h, uniform=True):
    from optocell.motor import motor_field
    from optocell.params import Model
    from optocell.patterns import disc
    from optocell.system import build_system

    pat = disc(AREA_UM2)
    kw = _uniform_kwargs(build_system, "mesh_grading") if uniform else {}
    return build_system(pat, Model(lp=LP_UM), motor_field(MOTOR, pat), mesh_size_um=h, **kw)


def mesh_hash(points, triangles, adhesive) -> str:
    import numpy as np

    h = hashlib.sha256()
    for a in (np.ascontiguousarray(points, dtype=np.float64), np.ascontiguousarray(triangles, dtype=np.int64),
              np.ascontiguousarray(adhesive, dtype=bool)):
        h.update(a.tobytes())
    return h.hexdigest()[:16]


def _maxrss_gib() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20  # KiB on Linux


# --- subprocess worker ------------------------------------------------------------------------
def worker(spec: dict) -> dict:
    """Runs in a fresh interpreter; everything after the imports is timed with perf_counter."""
    import importlib
    import logging

    logging.basicConfig(level=logging.ERROR)
    for mod in PREIMPORT:
        try:
            importlib.import_module(mod)
        except ImportError:
            pass
    import numpy as np

    import optocell.timecourse as tc_mod
    from optocell.mesh import build_mesh
    from optocell.motor import motor_field
    from optocell.params import Model
    from optocell.patterns import disc
    from optocell.system import build_system

    protocol = _protocol()
    rss_imports = _maxrss_gib()
    h = float(spec["h"])
    out = {"task": spec["task"], "h": h, "cache_dir": os.environ.get("OPTOCELL_CACHE_DIR")}
    mkw = _uniform_kwargs(build_mesh, "grading")
    skw = _uniform_kwargs(build_system, "mesh_grading")
    if spec.get("grading") is not None:  # a graded mesh (row e: same accuracy, fewer DOFs)
        mkw = {"grading": float(spec["grading"])}
        skw = {"mesh_grading": float(spec["grading"])}
    t0 = time.perf_counter()
    pat = disc(AREA_UM2)
    build_mesh(pat, h, **mkw)  # timed on its own; build_system then finds it in the in-process cache
    t1 = time.perf_counter()
    system = build_system(pat, Model(lp=LP_UM), motor_field(MOTOR, pat), mesh_size_um=h, **skw)
    t2 = time.perf_counter()
    mesh = system.mesh  # the mesh actually solved
    if spec["task"] == "cold":
        tc = tc_mod.simulate(system, protocol, backend=spec["backend"], with_force=False)
        t3 = time.perf_counter()
        out["U"] = np.asarray(tc.strain_energy_pJ).tolist()
        out["modes"] = tc.info.get("modes")
        out["simulate_s"] = t3 - t2
    else:  # setup scaling
        system.static_solver
        t3a = time.perf_counter()
        tc = tc_mod.simulate(system, protocol, backend="reduced", with_force=False)
        t3 = time.perf_counter()
        out["factorize_s"] = t3a - t2
        out["reduced_s"] = t3 - t3a
        out["modes"] = tc.info.get("modes")
    out.update({
        "total_s": t3 - t0, "mesh_s": t1 - t0, "assemble_s": t2 - t1,
        "factorizations": {k: v for k, v in system.timings_s.items() if k.startswith("factorize")},
        "n_dofs": int(system.n_dofs), "n_vertices": int(len(mesh.points)), "n_triangles": int(mesh.n_triangles),
        "grading": getattr(mesh, "grading", None),
        "mesh_hash": mesh_hash(mesh.points, mesh.triangles, mesh.adhesive),
        "solver_backend": system.static_solver.backend,
        "rss_after_imports_gib": rss_imports, "maxrss_gib": _maxrss_gib(),
    })
    return out


def run_worker(spec: dict, timeout: float = 3600) -> dict:
    env = dict(os.environ)
    env["OPTOCELL_CACHE_DIR"] = "off"  # cold: gmsh really meshes (no on-disk mesh cache)
    src = str(HERE.parent / "src")
    env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--worker", json.dumps(spec)],
                          capture_output=True, text=True, env=env, timeout=timeout)
    if proc.returncode != 0:
        tail = " | ".join((proc.stderr.strip() or proc.stdout.strip() or "no output").splitlines()[-4:])
        raise RuntimeError(f"worker {spec} failed (status {proc.returncode}): {tail}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


# --- helpers ----------------------------------------------------------------------------------
def med(xs):
    return statistics.median(xs) if xs else float("nan")


def rel_err(U, ref) -> float:
    import numpy as np

    U, ref = np.asarray(U, float), np.asarray(ref, float)
    if U.shape != ref.shape:
        return float("nan")
    return float(np.max(np.abs(U - ref) / np.abs(ref)))


def fmt_s(x) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    if x >= 100:
        return f"{x:.1f}"
    if x >= 1:
        return f"{x:.2f}"
    if x >= 0.01:
        return f"{x:.3f}"
    return f"{x:.2e}"


def fmt_ratio(x) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    return f"{x:.3g}x" if x < 1000 else f"{x:,.0f}x"


def fmt_err(x) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    return f"{x:.1e}"


def verdict(ok) -> str:
    return "n/a " if ok is None else ("PASS" if ok else "FAIL")


# --- machine facts ----------------------------------------------------------------------------
def numpy_blas() -> str:
    try:
        import threadpoolctl  # type: ignore

        infos = threadpoolctl.threadpool_info()
        return "; ".join(f"{i.get('internal_api')} {i.get('version')} ({i.get('threading_layer', '')}, "
                         f"{i.get('num_threads')} threads, {i.get('architecture', '')}) {i.get('filepath')}"
                         for i in infos if i.get("user_api") == "blas") or "threadpoolctl: no BLAS found"
    except ImportError:
        pass
    import numpy as np

    try:
        cfg = np.show_config(mode="dicts")
        b = cfg["Build Dependencies"]["blas"]
        extra = " ".join(str(b.get("openblas configuration", "")).split())
        return f"{b.get('name')} {b.get('version')} [{extra}] (numpy.show_config; threadpoolctl not installed)"
    except Exception as exc:  # older numpy
        return f"unknown ({type(exc).__name__})"


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


# --- sections ---------------------------------------------------------------------------------
def section_listing(args, R: Report, facts: dict) -> dict:
    import numpy as np

    import optocell.timecourse as tcm

    from fenics_bridge import FenicsError, FenicsUnavailable, fenics_available, run_fenics

    protocol = _protocol()
    n_cold = 1 if args.quick else 3
    n_warm = 5 if args.quick else 20
    R("=" * 100)
    R("1. Listing protocol: disc 1000 µm², Kelvin-Voigt, isotropic motor, l_p 3.75 µm, σ_back 3.91 kPa,")
    R("   double sigmoid σ0 1.8 kPa, t_act 79 s, t_rel 416 s, τ_act 33 s, τ_rel 60 s, t -300..1000 s, dt 1 s")
    R("=" * 100)

    # the mesh both codes solve (same inputs as the cold workers; gmsh is deterministic: checked)
    system = _build(MESH_SIZE_UM)  # mesh + operators, uniform grading (see _uniform_kwargs)
    mesh = system.mesh  # this exact mesh goes to FEniCS (points, triangles, adhesive: export_npz's arrays)
    mhash = mesh_hash(mesh.points, mesh.triangles, mesh.adhesive)
    rows: dict = {}
    notes: list[str] = []

    # --- optocell cold (fresh subprocesses)
    colds = {"full": [], "reduced": [], "graded": []}
    for i in range(n_cold):
        for be in ("full", "reduced"):
            colds[be].append(run_worker({"task": "cold", "backend": be, "h": MESH_SIZE_UM}))
        colds["graded"].append(run_worker({"task": "cold", "backend": "reduced", "h": MESH_SIZE_UM,
                                           "grading": GRADED_GRADING}))
    w0 = colds["full"][0]
    same = all(w["mesh_hash"] == mhash for be in ("full", "reduced") for w in colds[be])
    R(f"mesh: gmsh size {MESH_SIZE_UM} µm (grading {getattr(mesh, 'grading', 'n/a (uniform)')}), "
      f"{len(mesh.points)} vertices, {mesh.n_triangles} triangles, {system.n_dofs} P2 DOFs; hash {mhash} "
      f"({'identical' if same else 'DIFFERENT'} in every cold worker and in the arrays given to FEniCS)")
    facts["optocell_solver_backend_used"] = w0["solver_backend"]

    def cold_row(be, label, key):
        ws = colds[be]
        be = "reduced" if be == "graded" else be
        tot = [w["total_s"] for w in ws]
        i = tot.index(med(tot)) if len(tot) % 2 else int(np.argsort(tot)[len(tot) // 2])
        w = ws[i]
        fac = sum(w["factorizations"].values())
        sim_only = w["simulate_s"] - fac
        detail = (f"mesh {fmt_s(w['mesh_s'])} + assembly {fmt_s(w['assemble_s'])} + factorization(s) {fmt_s(fac)}"
                  f" + {'reduced build/check/run' if be == 'reduced' else 'time stepping'} {fmt_s(sim_only)} s"
                  + (f" ({w['modes']} modes)" if w.get("modes") else "")
                  + f"; runs {', '.join(fmt_s(t) for t in tot)} s")
        rows[key] = {"label": label, "wall": med(tot), "U": w["U"], "detail": detail}

    cold_row("full", "optocell full FE, cold (new process; mesh+assembly+factorization+steps)", "c")

    tcm.simulate(system, protocol, backend="full", with_force=False)  # warm-up (factorizations cached)
    ts = []
    for _ in range(max(3, n_cold)):
        t = time.perf_counter()
        tc_full = tcm.simulate(system, protocol, backend="full", with_force=False)
        ts.append(time.perf_counter() - t)
    rows["c'"] = {"label": "optocell full FE, warm (system + factorizations cached)", "wall": med(ts),
                  "U": tc_full.strain_energy_pJ, "detail": f"median of {len(ts)}; {1e3 * med(ts) / 1300:.2f} ms/step"}

    cold_row("reduced", "optocell reduced, cold (new process; mesh+assembly+set-up+run)", "d")
    g0 = colds["graded"][0]
    cold_row("graded", f"optocell reduced, cold, graded mesh of the same accuracy ({g0['n_dofs']} DOFs)", "e")
    # mesh accuracy: the baseline (static, isotropic disc) against the analytic Eq. 11
    from optocell import analytic as _an

    U_an = _an.strain_energy_pJ(_an.radius_from_area(AREA_UM2), LP_UM, SIGMA_BACK_KPA)
    acc = {k: float(rows[k]["U"][0]) / U_an - 1.0 for k in ("d", "e")}
    notes.append(f"mesh accuracy, baseline U_s vs analytic disc (Eq. 11, {U_an:.6f} pJ): uniform {system.n_dofs} DOFs "
                 f"{acc['d']:+.2e}; graded (h {MESH_SIZE_UM} µm at the edge, x{GRADED_GRADING:g} inside) "
                 f"{g0['n_dofs']} DOFs {acc['e']:+.2e}")

    tcm.simulate(system, protocol, backend="reduced", with_force=False)  # builds + trusts the model
    ts = []
    for _ in range(n_warm):
        t = time.perf_counter()
        tc_red = tcm.simulate(system, protocol, backend="reduced", with_force=False)
        ts.append(time.perf_counter() - t)
    t_et = []
    t_grid = protocol.times_s
    sa = protocol.profile(t_grid)
    for _ in range(n_warm):
        t = time.perf_counter()
        tcm.energy_trace(system, LAW, t_grid, SIGMA_BACK_KPA, sa)
        t_et.append(time.perf_counter() - t)
    rows["d'"] = {"label": "optocell reduced, warm (system + reduced model cached)", "wall": med(ts),
                  "U": tc_red.strain_energy_pJ,
                  "detail": f"median of {len(ts)}, simulate(); energy_trace() (the fit's forward call) "
                            f"{fmt_s(med(t_et))} s; {tc_red.info.get('modes')} modes"}

    # --- FEniCS
    fen = None
    if args.no_fenics:
        notes.append("FEniCS rows skipped: --no-fenics")
    elif not fenics_available():
        notes.append("FEniCS rows skipped: fenics_bridge.fenics_available() is False "
                     "(/usr/bin/python3 cannot import dolfin)")
    else:
        case = fenics_case()
        n_reuse = 1 if args.quick else 3
        try:
            first_mode = "reuse" if args.quick else "both"
            results = [run_fenics(mesh.points, mesh.triangles, case, mode=first_mode, adhesive=mesh.adhesive,
                                  timeout=3600)]
            for _ in range(n_reuse - 1):
                results.append(run_fenics(mesh.points, mesh.triangles, case, mode="reuse",
                                          adhesive=mesh.adhesive, timeout=3600))
            fen = results[0]
            if "listing" in fen:
                L = fen["listing"]
                rows["a"] = {"label": "legacy FEniCS, the listing's way (new solve every step)", "wall": L["wall_s"],
                             "U": L["strain_energy_pJ"],
                             "detail": f"{L['per_step_ms']:.1f} ms/step (assembly + factorization + solve); one run"}
            else:
                notes.append("row a (FEniCS the listing's way) skipped: --quick (~130 s)")
            rw = [r["reuse"]["wall_s"] for r in results]
            i = int(np.argsort(rw)[(len(rw) - 1) // 2])
            Rr = results[i]["reuse"]
            rows["b"] = {"label": "legacy FEniCS, one factorization reused", "wall": med(rw),
                         "U": Rr["strain_energy_pJ"],
                         "detail": f"setup {fmt_s(Rr['setup_s'])} s (factorization {fmt_s(Rr.get('factorization_s'))}"
                                   f" s) + {Rr['per_step_ms']:.2f} ms/step; runs {', '.join(fmt_s(x) for x in rw)} s"}
            notes.append(f"FEniCS: {fen['n_dofs']} DOFs on the same {fen['mesh']['n_vertices']} vertices / "
                         f"{fen['mesh']['n_triangles']} triangles; excluded from its wall times: dolfin mesh "
                         f"{fmt_s(fen['mesh']['build_s'])} s, spaces+forms {fmt_s(fen['spaces_and_forms_s'])} s, "
                         f"FFC JIT {fmt_s(fen['jit_s'])} s (per process)")
            if "listing_vs_reuse_max_rel_diff" in fen:
                notes.append(f"FEniCS listing vs reuse (its own check): max rel. diff U_s "
                             f"{fmt_err(fen['listing_vs_reuse_max_rel_diff']['strain_energy'])}")
            facts["fenics"] = fen
        except (FenicsUnavailable, FenicsError, subprocess.TimeoutExpired, OSError) as exc:
            notes.append(f"FEniCS rows skipped: {type(exc).__name__}: {exc}")
            if args.quick is False:
                notes.append("(FEniCS failed; the reference row falls back to optocell full)")

    ref_key = "a" if "a" in rows else ("b" if "b" in rows else "c")
    ta = rows["a"]["wall"] if "a" in rows else None
    tb = rows["b"]["wall"] if "b" in rows else None
    ref_U = rows[ref_key]["U"]
    for k, r in rows.items():
        r["err"] = rel_err(r["U"], ref_U) if k != ref_key else 0.0
        r["vs_a"] = ta / r["wall"] if ta else None
        r["vs_b"] = tb / r["wall"] if tb else None
    order = [k for k in ("a", "b", "c", "c'", "d", "d'", "e") if k in rows]
    R()
    R(f"{'row':4s} {'what':74s} {'wall [s]':>9s} {'vs (a)':>9s} {'vs (b)':>8s} "
      f"{'max|ΔU|/U vs (' + ref_key + ')':>19s}")
    R("-" * 130)
    for k in order:
        r = rows[k]
        R(f"{k:4s} {r['label']:74s} {fmt_s(r['wall']):>9s} {fmt_ratio(r['vs_a']):>9s} {fmt_ratio(r['vs_b']):>8s} "
          f"{('(reference)' if k == ref_key else fmt_err(r['err'])):>19s}")
    R()
    for k in order:
        R(f"  {k:3s} {rows[k]['detail']}")
    for n in notes:
        R(f"  note: {n}")
    d_vs_c = rel_err(rows["d"]["U"], rows["c"]["U"])
    dw_vs_cw = rel_err(rows["d'"]["U"], rows["c'"]["U"])
    R(f"  reduced vs full: max|ΔU|/U cold d vs c {fmt_err(d_vs_c)}, warm d' vs c' {fmt_err(dw_vs_cw)}")
    U = np.asarray(rows["c"]["U"])
    R(f"  U_s baseline {U[0]:.6f} pJ, peak {U.max():.6f} pJ at t = {protocol.times_s[int(U.argmax())]:.0f} s (row c)")

    # --- targets
    R()
    R("Targets (listing protocol):")
    tgt = []

    def T(name, ok, value):
        tgt.append((name, ok))
        R(f"  [{verdict(ok)}] {name}: {value}")

    ra = lambda k: rows[k]["vs_a"]  # noqa: E731
    T("issue 3: optocell full (c, cold) >= 50x faster than FEniCS listing (a)",
      None if ta is None else ra("c") >= TARGETS["i3_speed"], fmt_ratio(ra("c")))
    T("issue 3: optocell reduced (d, cold) >= 50x faster than (a)",
      None if ta is None else ra("d") >= TARGETS["i3_speed"], fmt_ratio(ra("d")))
    if ref_key != "c":
        for k in ("c", "d"):
            T(f"issue 3: agreement {k} vs ({ref_key}) < 0.5 %", rows[k]["err"] < TARGETS["i3_agree"],
              fmt_err(rows[k]["err"]))
    else:
        T("issue 3: agreement with FEniCS < 0.5 %", None, "no FEniCS row")
    T("issue 5: reduced (d, cold, incl. mesh+assembly+set-up) >= 1000x faster than (a)",
      None if ta is None else ra("d") >= TARGETS["i5_vs_a"], fmt_ratio(ra("d")))
    T("issue 5: reduced (d, cold, incl. mesh+assembly+set-up) >= 30x faster than (b)",
      None if tb is None else rows["d"]["vs_b"] >= TARGETS["i5_vs_b"], fmt_ratio(rows["d"]["vs_b"]))
    T("issue 5, same mesh accuracy: reduced on the graded mesh (e, cold) >= 1000x faster than (a)",
      None if ta is None else ra("e") >= TARGETS["i5_vs_a"], fmt_ratio(ra("e")))
    T("issue 5, same mesh accuracy: reduced on the graded mesh (e, cold) >= 30x faster than (b)",
      None if tb is None else rows["e"]["vs_b"] >= TARGETS["i5_vs_b"], fmt_ratio(rows["e"]["vs_b"]))
    if tb is not None:
        e_mesh = [w["mesh_s"] for w in colds["graded"]]
        e_nomesh = rows["e"]["wall"] - med(e_mesh)
        R(f"         (for information: FEniCS's rows exclude building their mesh; row e without gmsh meshing "
          f"{fmt_s(e_nomesh)} s = {fmt_ratio(tb / e_nomesh)} vs (b)"
          + (f", {fmt_ratio(ta / e_nomesh)} vs (a))" if ta else ")"))
    dw = rows["d'"]
    R(f"         (for information: warm d' vs (a) {fmt_ratio(dw['vs_a'])}, vs (b) {fmt_ratio(dw['vs_b'])})")
    T("issue 5: reduced vs full max|ΔU|/U <= 1e-8 (d vs c)", d_vs_c <= TARGETS["i5_agree"], fmt_err(d_vs_c))
    return {"rows": rows, "targets": tgt, "ref": ref_key}


def synthetic_curve(trace, truth, sb, every=10.0, dt=0.25, noise=0.02, seed=0):
    import numpy as np

    from optocell.fit.data import curve_from_arrays

    n = int(round((T_END_S - T_START_S) / dt)) + 1
    tg = np.linspace(T_START_S, T_END_S, n)
    U = np.asarray(trace(LAW, tg, sb, truth.sample(tg, dt)), float)
    ts = np.arange(T_START_S, T_END_S + 1e-9, every)
    Us = np.interp(ts, tg, U)
    rng = np.random.default_rng(seed)
    Un = Us * (1.0 + noise * rng.standard_normal(ts.size))
    return curve_from_arrays(ts, Un, sem_pJ=noise * Us, pa_time_s=0.0)


def section_fit(args, R: Report) -> list:
    R()
    R("=" * 100)
    R("2. Fits on a synthetic Disc-1000 curve (preset disc1000: motor y, l_p 3.75 µm, σ_back 3.91 kPa,")
    R("   Table 3 PA; sampled every 10 s from -300 to 1000 s, 2 % noise; fit dt 1 s, default mesh)")
    R("=" * 100)
    tgt = []
    try:
        from optocell.activation import DoubleSigmoid
        from optocell import presets
        from optocell.fit.forward import build_trace
        from optocell.fit.photoactivation import fit_curve
        from optocell.fit.selection import select_models
    except Exception as exc:  # the fit module may not exist yet
        R(f"  skipped: {type(exc).__name__}: {exc}")
        return [("fit rows", None)]
    import logging

    logging.getLogger("optocell").setLevel(logging.ERROR)
    try:
        p = presets.get("disc1000")
        t = time.perf_counter()
        trace = build_trace(p["pattern"], p["area_um2"], p["lp_um"], p["motor"], mesh_size_um=None)
        t_build = time.perf_counter() - t
        truth = DoubleSigmoid(p["sigma0_kPa"], p["t_act_s"], p["t_rel_s"], p["tau_act_s"], p["tau_rel_s"])
        curve = synthetic_curve(trace, truth, p["sigma_back_kPa"])
        n_fit = 3 if args.quick else 7
        n_sel = 1 if args.quick else 3
        times = []
        for i in range(n_fit + 1):
            t = time.perf_counter()
            fit = fit_curve(curve, trace, LAW, "double-sigmoid", lp_um=p["lp_um"])
            times.append(time.perf_counter() - t)
        sel_times = []
        for i in range(n_sel + 1):
            t = time.perf_counter()
            sel = select_models(curve, trace, lp_um=p["lp_um"])
            sel_times.append(time.perf_counter() - t)
    except Exception as exc:
        R(f"  skipped: {type(exc).__name__}: {exc}")
        return [("fit rows", None)]
    sysm = getattr(trace, "system", None)
    R(f"  system build (mesh + assembly, once): {fmt_s(t_build)} s"
      + (f", {sysm.n_dofs} DOFs" if sysm is not None else ""))
    c = fit.contract()
    R(f"  {'what':60s} {'first [s]':>10s} {'median [s]':>11s}  repeats")
    R(f"  {'one PA fit (kelvin-voigt + double sigmoid, 5 parameters)':60s} {fmt_s(times[0]):>10s} "
      f"{fmt_s(med(times[1:])):>11s}  {len(times) - 1}")
    R(f"  {'model selection (3 laws x 3 profiles = 9 fits)':60s} {fmt_s(sel_times[0]):>10s} "
      f"{fmt_s(med(sel_times[1:])):>11s}  {len(sel_times) - 1}")
    R(f"  fit: σ0 {c['sigma0_kPa']:.3f} (truth {p['sigma0_kPa']}), t_act {c['t_act_s']:.1f} ({p['t_act_s']}), "
      f"t_rel {c['t_rel_s']:.1f} ({p['t_rel_s']}), τ_act {c['tau_act_s']:.1f} ({p['tau_act_s']}), "
      f"τ_rel {c['tau_rel_s']:.1f} ({p['tau_rel_s']}) [kPa, s]; {fit.n_model_evaluations} model evaluations")
    best = sel.best
    R(f"  selection: best {best.law} + {best.profile_name}; {len(sel.fits)} fitted, {len(sel.failed)} failed")
    R()
    R("Targets (fits, on the median):")
    for name, val, lim in (("issue 5: one PA fit <= 0.5 s", med(times[1:]), TARGETS["i5_fit"]),
                           ("issue 5: model selection <= 5 s", med(sel_times[1:]), TARGETS["i5_sel"]),
                           ("issue 4: one PA fit <= 2 s", med(times[1:]), TARGETS["i4_fit"]),
                           ("issue 4: model selection <= 30 s", med(sel_times[1:]), TARGETS["i4_sel"])):
        ok = val <= lim
        tgt.append((name, ok))
        R(f"  [{verdict(ok)}] {name}: {fmt_s(val)} s")
    return tgt


def section_scaling(args, R: Report) -> list:
    R()
    R("=" * 100)
    R("3. Set-up scaling (fresh subprocess per size, mesh cache off): mesh + assembly + factorization +")
    R("   reduced model (build + checks + 1300-step run); peak RSS = ru_maxrss of the subprocess; times in s")
    R("=" * 100)
    sizes = [s for s in SCALING if not (args.quick and s[0] == "1e6")]
    R(f"  {'target':>6s} {'h [µm]':>7s} {'DOFs':>9s} {'mesh':>7s} {'assembly':>9s} {'factor':>7s} {'reduced':>8s} "
      f"{'total [s]':>9s} {'modes':>5s} {'peak GiB':>9s} {'after imports':>13s}")
    tgt = []
    for name, h in sizes:
        reps = 1 if (args.quick or name == "1e6") else 3
        try:
            ws = sorted((run_worker({"task": "setup", "h": h}) for _ in range(reps)), key=lambda w: w["total_s"])
            w = ws[(len(ws) - 1) // 2]  # the median run (by total)
        except Exception as exc:
            R(f"  {name:>6s} {h:7.3f} failed: {exc}")
            tgt.append((f"scaling {name}", False))
            continue
        R(f"  {name:>6s} {h:7.3f} {w['n_dofs']:9d} {fmt_s(w['mesh_s']):>7s} {fmt_s(w['assemble_s']):>9s} "
          f"{fmt_s(w['factorize_s']):>7s} {fmt_s(w['reduced_s']):>8s} {fmt_s(w['total_s']):>9s} "
          f"{str(w['modes']):>5s} {w['maxrss_gib']:9.2f} {w['rss_after_imports_gib']:13.2f}"
          + (f"  (median of {reps}; totals {', '.join(fmt_s(x['total_s']) for x in ws)})" if reps > 1 else ""))
        if name == "1e6":
            tgt.append(("1e6 DOFs: peak memory < 8 GiB", w["maxrss_gib"] < MEM_LIMIT_GIB))
    if args.quick:
        R("  (1e6 skipped: --quick)")
    for name, ok in tgt:
        R(f"  [{verdict(ok)}] {name}")
    return tgt


def section_machine(R: Report, facts: dict, load0) -> None:
    import numpy as np

    from optocell.linalg import available_backends

    R()
    R("=" * 100)
    R("4. Machine")
    R("=" * 100)
    try:
        aff = len(os.sched_getaffinity(0))
    except AttributeError:
        aff = None
    R(f"  cores: os.cpu_count() = {os.cpu_count()}, usable (affinity) = {aff}; CPU: {cpu_model()}")
    R(f"  load average (1/5/15 min) at start {', '.join(f'{x:.2f}' for x in load0)}, at end "
      f"{', '.join(f'{x:.2f}' for x in os.getloadavg())} (other jobs share the machine)")
    R(f"  python {platform.python_version()}, numpy {np.__version__}; numpy BLAS: {numpy_blas()}")
    env = {k: os.environ.get(k) for k in ("OPENBLAS_CORETYPE", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                          "MKL_NUM_THREADS", "OPTOCELL_SOLVER")}
    changed = " except OPENBLAS_NUM_THREADS (--blas-threads)" if getattr(R, "blas_threads", None) else ""
    R(f"  environment (not changed by this script{changed}): " + ", ".join(f"{k}={v if v is not None else '(unset)'}"
                                                                 for k, v in env.items()))
    R(f"  optocell sparse solver: available_backends() = {available_backends()}, used: "
      f"{facts.get('optocell_solver_backend_used', 'n/a')}")
    fen = facts.get("fenics")
    if fen:
        blas = fen.get("blas", {})
        libs = ", ".join(d["path"] for d in blas.get("loaded_libraries", []))
        R(f"  FEniCS: dolfin {fen.get('dolfin_version')}, PETSc {fen.get('petsc_version')}, LU "
          f"{fen.get('lu_method')} -> {fen.get('lu_package')}, python {fen.get('python')}")
        R(f"  FEniCS BLAS: {blas.get('summary')} [{libs}]")
    else:
        R("  FEniCS: not run")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--quick", action="store_true",
                    help="fewer repeats; skip the 1e6-DOF size and the listing-way FEniCS row")
    ap.add_argument("--no-fenics", action="store_true", help="skip the FEniCS rows")
    ap.add_argument("--out", metavar="FILE", help="also write the report to FILE")
    ap.add_argument("--blas-threads", type=int, metavar="N",
                    help="set OPENBLAS_NUM_THREADS=N for this run and its workers (default: leave the "
                         "environment alone); see README: on a shared 2-core machine threaded OpenBLAS "
                         "makes the reduced-model set-up erratic")
    ap.add_argument("--no-whole", action="store_true", help="skip section 5 (whole-process commands)")
    ap.add_argument("--only-whole", action="store_true", help="run section 5 (and the machine facts) only")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    import whole_process

    whole_process.add_arguments(ap)
    args = ap.parse_args(argv)
    if args.blas_threads is not None and not args.worker:
        if args.blas_threads < 1:
            ap.error("--blas-threads: must be >= 1")
        if "numpy" in sys.modules:  # pragma: no cover - numpy is imported lazily below
            ap.error("--blas-threads: numpy was imported before the option could take effect")
        os.environ["OPENBLAS_NUM_THREADS"] = str(args.blas_threads)
    if args.worker:
        print(json.dumps(worker(json.loads(args.worker))))
        return 0
    import logging

    logging.basicConfig(level=logging.ERROR)
    # no on-disk mesh cache in this process either: every mesh is generated by the current code
    # (and row 1's mesh is exactly the one the cold workers generate; checked by hash)
    os.environ["OPTOCELL_CACHE_DIR"] = "off"
    load0 = os.getloadavg()
    t_all = time.perf_counter()
    R = Report()
    R.blas_threads = args.blas_threads
    now = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    try:
        rev = subprocess.run(["git", "-C", str(HERE.parent), "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        rev = "?"
    try:
        dirty = subprocess.run(["git", "-C", str(HERE.parent), "status", "--porcelain", "--", "src"],
                               capture_output=True, text=True, timeout=10).stdout.split("\n")
        dirty = [ln[3:] for ln in dirty if ln.strip()]
    except (OSError, subprocess.SubprocessError):
        dirty = []
    R(f"optocell benchmark  {now}  git {rev}  mode: {'quick' if args.quick else 'full'}"
      f"{', no FEniCS' if args.no_fenics else ''}"
      f"{f', OPENBLAS_NUM_THREADS={args.blas_threads} (--blas-threads)' if args.blas_threads else ''}")
    if dirty:
        R(f"  working tree has uncommitted changes in: {', '.join(dirty)}")
    facts: dict = {}
    tgt = []
    if not args.only_whole:
        res = section_listing(args, R, facts)
        tgt += list(res["targets"])
        tgt += section_fit(args, R)
        tgt += section_scaling(args, R)
    section_machine(R, facts, load0)
    if not args.no_whole:
        import whole_process

        tgt += whole_process.section(args, R)
    R()
    R("Summary: " + ", ".join(f"{sum(1 for _, ok in tgt if ok is v)} {lab}"
                              for v, lab in ((True, "PASS"), (False, "FAIL"), (None, "n/a"))))
    R(f"benchmark wall time {time.perf_counter() - t_all:.0f} s")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(R.text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
