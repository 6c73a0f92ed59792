"""Whole-process speed (issues 13, 22): the README's commands as a user runs them, fresh processes.

    .venv/bin/python benchmarks/whole_process.py [--quick] [--no-fenics] [--fenics-runs N]
                                                 [--fenics-mesh listing|same|both]
                                                 [--fenics-from FILE [--fenics-seconds S]]
                                                 [--no-batch] [--batch-cells N] [--out FILE]

Unattended in < 12 minutes on a quiet 2-core machine with the defaults (one FEniCS run on the
listing's own mesh; 696 s on 2026-12-21, AMD EPYC); it prints the CPU model and PASS/FAIL per
target (issue 22's table). ``--fenics-from FILE`` reuses the listing-own-mesh FEniCS time a
previous run recorded (a results file of this script: its date, CPU and whole-process seconds
are read from it, or ``--fenics-seconds S`` gives the seconds) instead of running FEniCS again
(~4 minutes): the row and the 400x target then say "reused", with that run's date and CPU.

(also section 5 of ``benchmarks/run.py``). Every row is ``python -m optocell ...`` started as a
new process and timed from ``subprocess`` start to exit (interpreter start, imports, parsing,
meshing/assembly or cache loads, the computation, writing every output file and figure):

* **cold**: a new, empty ``OPTOCELL_CACHE_DIR`` per run (gmsh meshes, operators are assembled,
  reduced models built);
* **warm**: the same command again with the cache a previous run left (the second run a user
  makes).

Wall times are medians over the runs; "cpu" is user + sys of the child (``RUSAGE_CHILDREN``),
less sensitive to the other jobs on this shared machine. Side by side in the same run: legacy
FEniCS the listing's way as a whole process (``/usr/bin/python3 fenics_reference.py --mode
listing``: dolfin import, mesh, forms, JIT (dijitso cache as the machine has it), every 1-s step
with assembly + a new LU factorization (UMFPACK) + solve, writing its result): on the listing's
own mesh (``--fenics-mesh listing``, the default: mshr ``generate_mesh(Circle(0, r0), 30)`` of
the 1000-µm² disc, 1-s steps over the listing's 1005 s, -300 .. 705 s) and/or (``same``) on the
same mesh as the ``--mesh-size 0.8 --mesh-grading 1`` rows (15k P2 DOFs, 1300 steps). Debian's
dolfin uses the reference (netlib) BLAS/LAPACK, not OpenBLAS. Without dolfin (or mshr) the
FEniCS rows and their ratios are n/a.

Data (generated in-process before the clock, not timed): the 151-point curve is the Disc-1000
preset (Kelvin-Voigt + double sigmoid, Tables 2-3) from -300 to 1200 s every 10 s with 2 %
noise (seed 0, std column); the long recording is 60 frames at one per minute (-600 .. 2940 s),
same model, 2 % noise. The batch row runs ``benchmarks/batch_speed.py`` (synthetic cells, local
process engine). Issue 22's rows: the 1-h selection with ``--baseline-drift linear`` (against
the plain selection, same data), ``simulate --fields`` on the H pattern with 1-s steps (XDMF +
HDF5), and in-process ``oc.simulate`` with F_tot for the isotropic and the ``y`` motor.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
SRC = HERE.parent / "src"
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

TARGETS = {
    "sim_vs_fenics": 300.0,  # listing protocol simulate --out (figures), warm: >= 300x FEniCS, same 0.8 µm mesh
    "sim_vs_fenics_own": 400.0,  # ... >= 400x FEniCS on the listing's own mesh (issue 22)
    "sim_warm": 0.5,  # listing protocol simulate --out, warm, whole process (issue 22)
    "fit_warm": 1.0,  # fit of the 151-point curve --out --json: <= 1 s warm
    "fit_cold": 2.5,  # ... <= 2.5 s cold
    "long_sel_whole": 2.0,  # fit --select of the 1-h recording, warm, whole process (issue 22)
    "drift_ratio": 1.3,  # ... with --baseline-drift linear: <= 1.3x the plain selection (issue 22)
    "h_fields": 5.0,  # simulate --fields on the H pattern, 1-s steps, warm (issue 22)
    "long_fit": 0.1,  # one fit of the 60-frame 1-h recording, in-process
    "long_sel": 1.0,  # the 9-combination selection on it, in-process
    "simulate_warm": 0.005,  # oc.simulate with F_tot, warm system, listing protocol (every motor, issue 22)
    "batch_1000": 60.0,  # batch of 1000 synthetic cells on 2 local workers
}
LISTING_OWN_T = (-300.0, 705.0)  # the listing's 1005 s in 1-s steps, PA at 0

LISTING = ["--pattern", "disc", "--area", "1000", "--lp", "3.75", "--sigma-back", "3.91", "--motor", "isotropic",
           "--model", "kelvin-voigt", "--profile", "double-sigmoid", "--sigma0", "1.8", "--t-act", "79",
           "--t-rel", "416", "--tau-act", "33", "--tau-rel", "60", "--t-start", "-300", "--t-end", "1000",
           "--dt", "1"]
FIT_OPTS = ["--pattern", "disc", "--area", "1000", "--lp", "3.75", "--motor", "y"]
SAME_MESH = ["--mesh-size", "0.8", "--mesh-grading", "1"]


def commands(data: dict) -> list:
    """(key, label, argv with OUT for a fresh output folder) — the README's commands."""
    d151, dlong = str(data["curve151"]), str(data["long"])
    return [
        ("help", "optocell --help", ["--help"]),
        ("analytic", "analytic --area 1000 --lp 4 --sigma-back 4 --json",
         ["analytic", "--area", "1000", "--lp", "4", "--sigma-back", "4", "--json"]),
        ("static", "static --pattern disc --area 1000 --lp 4 --sigma-back 4 --motor y --json",
         ["static", "--pattern", "disc", "--area", "1000", "--lp", "4", "--sigma-back", "4", "--motor", "y", "--json"]),
        ("static_out", "static ... --motor y --out DIR (fields.xdmf, mesh.msh, static.png)",
         ["static", "--pattern", "disc", "--area", "1000", "--lp", "4", "--sigma-back", "4", "--motor", "y",
          "--out", "OUT"]),
        ("sim_preset", "simulate --preset disc1000 --out DIR", ["simulate", "--preset", "disc1000", "--out", "OUT"]),
        ("sim_listing", "simulate <listing protocol> --out DIR --json (README example, default mesh)",
         ["simulate", *LISTING, "--out", "OUT", "--json"]),
        ("sim_listing_08", "the same on the FEniCS mesh (--mesh-size 0.8 --mesh-grading 1, 15k DOFs)",
         ["simulate", *LISTING, *SAME_MESH, "--out", "OUT", "--json"]),
        ("fit151", "fit DATA151.csv --pattern disc --area 1000 --lp 3.75 --motor y --out DIR --json",
         ["fit", d151, *FIT_OPTS, "--out", "OUT", "--json"]),
        ("fit151_select", "fit DATA151.csv ... --select --out DIR --json",
         ["fit", d151, *FIT_OPTS, "--select", "--out", "OUT", "--json"]),
        ("fit_long", "fit LONG60.csv (60 frames, 1/min) ... --out DIR --json",
         ["fit", dlong, *FIT_OPTS, "--out", "OUT", "--json"]),
        ("fit_long_select", "fit LONG60.csv ... --select --out DIR --json",
         ["fit", dlong, *FIT_OPTS, "--select", "--out", "OUT", "--json"]),
        ("fit_long_select_drift", "fit LONG60.csv ... --select --baseline-drift linear --out DIR --json",
         ["fit", dlong, *FIT_OPTS, "--select", "--baseline-drift", "linear", "--out", "OUT", "--json"]),
        ("sim_h_fields", "simulate --pattern h --dt 1 --fields --out DIR --json (XDMF + HDF5, every 10th step)",
         ["simulate", "--pattern", "h", "--dt", "1", "--fields", "--out", "OUT", "--json"]),
        ("sweep", "sweep SWEEP.toml (4 runs: area 500/1000 x lp 2/4) --out DIR --workers 1",
         ["sweep", str(data["sweep"]), "--out", "OUT", "--workers", "1", "--no-progress"]),
    ]


# --- process timing ------------------------------------------------------------------------------
def _env(cache_dir) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(SRC) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env["OPTOCELL_CACHE_DIR"] = str(cache_dir)
    env.pop("MPLBACKEND", None)  # as a user runs it: figures must not need it
    # as a user runs it: an installed package has its bytecode compiled (a PYTHONDONTWRITEBYTECODE
    # set by the environment would recompile optocell's sources in every process, ~0.1-0.2 s)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def timed(cmd: list, env: dict, cwd, timeout: float = 1800) -> dict:
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=cwd, timeout=timeout)
    wall = time.perf_counter() - t
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    return {"wall": wall, "cpu": cpu, "rc": p.returncode, "stdout": p.stdout, "stderr": p.stderr}


def run_optocell(argv: list, cache_dir, work: Path, tag: str) -> dict:
    out = work / f"out-{tag}"
    argv = [str(out) if a == "OUT" else a for a in argv]
    r = timed([sys.executable, "-m", "optocell", *argv], _env(cache_dir), work)
    if r["rc"] != 0:
        raise RuntimeError(f"optocell {' '.join(argv[:3])} ... exited {r['rc']}: "
                           + " | ".join((r["stderr"] or r["stdout"]).strip().splitlines()[-3:]))
    shutil.rmtree(out, ignore_errors=True)
    return r


def med(xs):
    return statistics.median(xs) if xs else float("nan")


def fmt(x) -> str:
    if x is None or x != x:
        return "n/a"
    return f"{x:.2f}" if x >= 1 else f"{x:.3f}"


# --- data ----------------------------------------------------------------------------------------
def make_data(work: Path) -> dict:
    import numpy as np

    from optocell.activation import DoubleSigmoid
    from optocell import presets
    from optocell.fit.data import curve_from_arrays, write_curve_csv
    from optocell.mesh import build_mesh, export_npz
    from optocell.params import Model
    from optocell.patterns import disc
    from optocell.system import build_system
    from optocell.timecourse import Protocol, simulate

    p = presets.get("disc1000")
    prof = DoubleSigmoid(p["sigma0_kPa"], p["t_act_s"], p["t_rel_s"], p["tau_act_s"], p["tau_rel_s"])
    system = build_system(disc(1000), Model(lp=p["lp_um"]), p["motor"])
    rng = np.random.default_rng(0)
    out = {}
    for name, t0, t1, every in (("curve151", -300.0, 1200.0, 10.0), ("long", -600.0, 2940.0, 60.0)):
        tc = simulate(system, Protocol(p["sigma_back_kPa"], prof, "kelvin-voigt", t0, t1, 1.0), with_force=False)
        sel = np.isclose(np.mod(tc.time_s - t0, every), 0.0)
        U = tc.strain_energy_pJ[sel]
        Un = U * (1.0 + 0.02 * rng.standard_normal(U.size))
        f = work / f"{name}.csv"
        write_curve_csv(f, curve_from_arrays(tc.time_s[sel], Un, std_pJ=0.02 * U, pa_time_s=0.0))
        out[name] = f
        out[f"{name}_n"] = int(sel.sum())
    sweep = work / "sweep.toml"
    sweep.write_text('[sweep]\nmode = "grid"\n[sweep.parameters]\narea = [500, 1000]\nlp = [2, 4]\n'
                     '[base]\npattern = "disc"\nsigma_back = 3.91\nmotor = "isotropic"\n')
    out["sweep"] = sweep
    # the FEniCS input: the same uniform 0.8 µm mesh as the --mesh-size 0.8 --mesh-grading 1 rows
    m = build_mesh(disc(1000), 0.8, grading=1.0)
    export_npz(m, work / "mesh08.npz")
    out["mesh08"] = work / "mesh08.npz"
    out["mesh08_vertices"], out["mesh08_triangles"] = int(len(m.points)), int(m.n_triangles)
    return out


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``; else ``platform.processor()``) and core count."""
    name = None
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            name = next((ln.split(":", 1)[1].strip() for ln in f if ln.lower().startswith("model name")), None)
    except OSError:
        pass
    try:
        ncpu = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        ncpu = os.cpu_count()
    return f"{name or platform.processor() or platform.machine()}, {ncpu} usable cores"


def fenics_listing_whole(data: dict, work: Path, runs: int, R, own_mesh: bool = False) -> list:
    """Whole-process FEniCS listing runs: on the 0.8 µm mesh, or (``own_mesh``) on the listing's
    own mshr mesh (resolution 30) over the listing's 1005 s."""
    from fenics_bridge import SCRIPT, _clean_env, fenics_available, fenics_case, fenics_python

    if not fenics_available():
        R("  FEniCS: skipped (/usr/bin/python3 cannot import dolfin; apt-get install python3-dolfin)")
        return []
    tag = "own" if own_mesh else "08"
    case = work / f"case-{tag}.json"
    c = fenics_case()
    if own_mesh:
        c["t_start_s"], c["t_end_s"] = LISTING_OWN_T
    case.write_text(json.dumps(c))
    mesh_args = ["--mshr-resolution", "30", "--area", "1000"] if own_mesh else ["--mesh", str(data["mesh08"])]
    res = []
    for i in range(runs):
        out = work / f"fenics-{tag}-{i}.json"
        r = timed([fenics_python(), str(SCRIPT), *mesh_args, "--config", str(case),
                   "--out", str(out), "--mode", "listing"], _clean_env(), work, timeout=3600)
        if r["rc"] != 0:
            R(f"  FEniCS run {i + 1} failed (status {r['rc']}): {r['stderr'].strip().splitlines()[-1:]}")
            continue
        d = json.loads(out.read_text())
        r["inner"] = d["listing"]["wall_s"]
        r["U"] = d["listing"]["strain_energy_pJ"]
        r["n_dofs"] = d.get("n_dofs")
        r["jit_s"] = d.get("jit_s")
        r["blas"] = (d.get("blas") or {}).get("summary")
        r["lu"] = d.get("lu_package")
        r["mesh"] = d.get("mesh", {})
        r["steps"] = len(d["listing"]["strain_energy_pJ"]) - 1
        res.append(r)
    return res


_FEN_ROW = re.compile(r"legacy FEniCS the listing way, whole process, listing mesh \((?P<mesh>[^)]*)\)\s+(?P<wall>[0-9.]+)")
_CPU_LINE = re.compile(r"^Targets \(issues [^;]*; (?P<cpu>.*)\):\s*$", re.M)
_DATE_LINE = re.compile(r"benchmark (?P<date>\d{4}-\d\d-\d\d \d\d:\d\d UTC)")


def reused_fenics(path, seconds=None) -> dict:
    """The listing-own-mesh FEniCS whole-process time recorded in a results file of this script
    (``seconds`` overrides the number read), with that run's date and CPU model."""
    text = Path(path).read_text(encoding="utf-8")
    row, cpu, date = _FEN_ROW.search(text), _CPU_LINE.search(text), _DATE_LINE.search(text)
    if seconds is None and row is None:
        raise SystemExit(f"--fenics-from {path}: no 'legacy FEniCS the listing way, whole process, listing mesh' row "
                         "in it; give --fenics-seconds")
    return {"wall": float(seconds if seconds is not None else row.group("wall")),
            "mesh": row.group("mesh") if row else "listing mesh, mshr 30", "file": str(path),
            "cpu": cpu.group("cpu") if cpu else "CPU not recorded", "date": date.group("date") if date else "date not recorded"}


# --- in-process rows (the numbers behind the whole-process ones) ---------------------------------
def in_process(data: dict, R, quick: bool) -> dict:
    import logging

    import numpy as np

    logging.getLogger("optocell").setLevel(logging.ERROR)
    from optocell.activation import DoubleSigmoid
    from optocell.fit.data import read_curve
    from optocell.fit.forward import build_trace
    from optocell.fit.photoactivation import fit_curve
    from optocell.fit.selection import select_models
    from optocell.params import Model
    from optocell.patterns import disc
    from optocell.system import build_system
    from optocell.timecourse import Protocol, simulate

    out = {}
    n = 5 if quick else 21
    s = build_system(disc(1000), Model(lp=3.75), "isotropic")
    proto = Protocol(3.91, DoubleSigmoid(1.8, 79, 416, 33, 60), "kelvin-voigt", -300, 1000, 1.0)
    simulate(s, proto)
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        simulate(s, proto)
        ts.append(time.perf_counter() - t)
    out["simulate_warm"] = med(ts)
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        simulate(s, proto, with_force=False)
        ts.append(time.perf_counter() - t)
    out["simulate_warm_noforce"] = med(ts)
    sy = build_system(disc(1000), Model(lp=3.75), "y")  # the README's example motor
    simulate(sy, proto)
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        tc = simulate(sy, proto)
        ts.append(time.perf_counter() - t)
    out["simulate_warm_y"] = med(ts)
    out["force_method_y"] = tc.info.get("force_evaluation")
    out["force_method_iso"] = simulate(s, proto).info.get("force_evaluation")
    curve = read_curve(data["long"])
    trace = build_trace("disc", 1000.0, 3.75, "y", mesh_size_um=None)
    fit_curve(curve, trace, "kelvin-voigt", "double-sigmoid", lp_um=3.75)
    ts = []
    for _ in range(3 if quick else 7):
        t = time.perf_counter()
        fit_curve(curve, trace, "kelvin-voigt", "double-sigmoid", lp_um=3.75)
        ts.append(time.perf_counter() - t)
    out["long_fit"] = med(ts)
    select_models(curve, trace, lp_um=3.75)
    ts = []
    for _ in range(1 if quick else 3):
        t = time.perf_counter()
        select_models(curve, trace, lp_um=3.75)
        ts.append(time.perf_counter() - t)
    out["long_sel"] = med(ts)
    out["modes"] = None
    del np
    return out


def batch_row(cells: int, R) -> dict:
    env = _env("off")
    env["OPTOCELL_CACHE_DIR"] = tempfile.mkdtemp(prefix="optocell-bench-batch-cache-")
    r = timed([sys.executable, str(HERE / "batch_speed.py"), "--cells", str(cells), "--workers", "2"], env, HERE,
              timeout=7200)
    shutil.rmtree(env["OPTOCELL_CACHE_DIR"], ignore_errors=True)
    if r["rc"] != 0:
        raise RuntimeError("batch_speed.py failed: " + " | ".join(r["stderr"].strip().splitlines()[-3:]))
    m = re.search(r"batch wall time: ([0-9.]+) s", r["stdout"])
    r["batch_wall"] = float(m.group(1)) if m else float("nan")
    m = re.search(r"data generation: ([0-9.]+) s", r["stdout"])
    r["gen"] = float(m.group(1)) if m else float("nan")
    r["lines"] = [ln for ln in r["stdout"].splitlines() if ln.strip()]
    return r


# --- the section -----------------------------------------------------------------------------------
def section(args, R) -> list:
    """Section 5 of the benchmark report; returns [(target name, ok or None)]."""
    if getattr(args, "fenics_seconds", None) is not None and not getattr(args, "fenics_from", None):
        raise SystemExit("--fenics-seconds needs --fenics-from FILE (the run it was measured in: date and CPU)")
    if getattr(args, "fenics_from", None) and getattr(args, "reused_fenics", None) is None:
        args.reused_fenics = reused_fenics(args.fenics_from, getattr(args, "fenics_seconds", None))
    n_cold = 1 if args.quick else 2
    n_warm = 2 if args.quick else 3
    t_section = time.perf_counter()
    R()
    R("=" * 100)
    R(f"5. Whole process (issues 13, 22) on {cpu_model()}; load average "
      f"{', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    R("   each README command as a fresh `python -m optocell` process;")
    R(f"   cold = new empty cache dir (median of {n_cold}), warm = run again on the cache it left (median of {n_warm});")
    R("   wall from process start to exit incl. writing every file and figure; cpu = user+sys of the child")
    R("=" * 100)
    work = Path(tempfile.mkdtemp(prefix="optocell-bench-whole-"))
    tgt = []
    try:
        saved = os.environ.get("OPTOCELL_CACHE_DIR")
        os.environ["OPTOCELL_CACHE_DIR"] = "off"
        data = make_data(work)
        if saved is not None:
            os.environ["OPTOCELL_CACHE_DIR"] = saved
        R(f"  data: 151-point curve ({data['curve151_n']} points, -300..1200 s every 10 s), long recording "
          f"({data['long_n']} frames, one per minute), FEniCS mesh {data['mesh08_vertices']} vertices / "
          f"{data['mesh08_triangles']} triangles")
        rows = {}
        for key, label, argv in commands(data):
            cold, warm = [], []
            cache = None
            for i in range(n_cold):
                cache = work / f"cache-{key}-{i}"
                cold.append(run_optocell(argv, cache, work, f"{key}-c{i}"))
            for i in range(n_warm):
                warm.append(run_optocell(argv, cache, work, f"{key}-w{i}"))
            rows[key] = {"label": label, "cold": med([r["wall"] for r in cold]), "warm": med([r["wall"] for r in warm]),
                         "cold_cpu": med([r["cpu"] for r in cold]), "warm_cpu": med([r["cpu"] for r in warm]),
                         "cold_runs": [r["wall"] for r in cold], "warm_runs": [r["wall"] for r in warm],
                         "stdout": warm[-1]["stdout"]}
            shutil.rmtree(work / f"cache-{key}-0", ignore_errors=True)
        which = getattr(args, "fenics_mesh", "listing")
        fen = [] if args.no_fenics or which == "listing" else fenics_listing_whole(data, work, args.fenics_runs, R)
        reused = getattr(args, "reused_fenics", None)
        fen_own = ([] if args.no_fenics or which == "same" or reused
                   else fenics_listing_whole(data, work, args.fenics_runs, R, own_mesh=True))
        R()
        R(f"  {'command':84s} {'cold [s]':>9s} {'cpu':>6s} {'warm [s]':>9s} {'cpu':>6s}")
        R("  " + "-" * 118)
        for key, r in rows.items():
            R(f"  {r['label'][:84]:84s} {fmt(r['cold']):>9s} {fmt(r['cold_cpu']):>6s} {fmt(r['warm']):>9s} "
              f"{fmt(r['warm_cpu']):>6s}")
        t_fen = med([r["wall"] for r in fen]) if fen else None
        if fen:
            f0 = fen[0]
            R(f"  {'legacy FEniCS the listing way, whole process (same 0.8 µm mesh, ' + str(f0['n_dofs']) + ' DOFs)':84s} "
              f"{fmt(t_fen):>9s} {fmt(med([r['cpu'] for r in fen])):>6s} {'':>9s} {'':>6s}")
            R(f"    FEniCS runs {', '.join(fmt(r['wall']) for r in fen)} s whole process, of which the 1300 listing "
              f"steps {', '.join(fmt(r['inner']) for r in fen)} s; JIT {fmt(f0['jit_s'])} s; LU {f0['lu']}; "
              f"BLAS: {f0['blas']}")
        t_own = med([r["wall"] for r in fen_own]) if fen_own else (reused["wall"] if reused else None)
        if reused:
            R(f"  {'legacy FEniCS the listing way, whole process, listing mesh (' + reused['mesh'] + ')':84s} "
              f"{fmt(t_own):>9s}  REUSED, not run here: measured {reused['date']} on {reused['cpu']} "
              f"({reused['file']})")
        if fen_own:
            f0 = fen_own[0]
            R(f"  {'legacy FEniCS the listing way, whole process, listing mesh (mshr 30, ' + str(f0['n_dofs']) + ' DOFs, ' + str(f0['steps']) + ' steps)':84s} "
              f"{fmt(t_own):>9s} {fmt(med([r['cpu'] for r in fen_own])):>6s} {'':>9s} {'':>6s}")
            R(f"    mesh {f0['mesh'].get('n_vertices')} vertices / {f0['mesh'].get('n_triangles')} triangles; steps "
              f"{', '.join(fmt(r['inner']) for r in fen_own)} s; JIT {fmt(f0['jit_s'])} s; LU {f0['lu']}")
        R("  runs [s]: " + "; ".join(f"{k} cold {'/'.join(fmt(x) for x in r['cold_runs'])} warm "
                                     f"{'/'.join(fmt(x) for x in r['warm_runs'])}" for k, r in rows.items()))
        try:  # the FE answer of the listing rows, against FEniCS
            import numpy as np

            U08 = None
            for ln in [rows["sim_listing_08"]["stdout"]]:
                U08 = json.loads(ln).get("peak_strain_energy_pJ")
            if fen and U08 is not None:
                R(f"  peak U_s: optocell (0.8 µm mesh) {U08:.6f} pJ, FEniCS {float(np.max(fen[0]['U'])):.6f} pJ "
                  f"(rel. diff {U08 / float(np.max(fen[0]['U'])) - 1:+.1e})")
        except Exception as exc:  # noqa: BLE001 - informational only
            R(f"  (peak comparison not available: {type(exc).__name__})")

        ip = in_process(data, R, args.quick)
        R()
        R("  in-process (same data; warm system): "
          f"oc.simulate listing protocol with F_tot {ip['simulate_warm'] * 1e3:.2f} ms, without F_tot "
          f"{ip['simulate_warm_noforce'] * 1e3:.2f} ms (F_tot by {ip['force_method_iso']}); motor y with F_tot "
          f"{ip['simulate_warm_y'] * 1e3:.2f} ms ({ip['force_method_y']}); long recording: one fit {fmt(ip['long_fit'])} s, "
          f"9-combination selection {fmt(ip['long_sel'])} s")
        brow = None
        if not args.no_batch:
            brow = batch_row(args.batch_cells, R)
            R(f"  batch_speed.py --cells {args.batch_cells} --workers 2 (whole process {fmt(brow['wall'])} s): "
              + " / ".join(brow["lines"][:4]))

        R()
        R(f"Targets (issues 13 and 22; {cpu_model()}):")

        def T(name, ok, value):
            tgt.append((name, ok))
            R(f"  [{'n/a ' if ok is None else ('PASS' if ok else 'FAIL')}] {name}: {value}")

        w = rows["sim_listing"]["warm"]
        T("simulate listing protocol --out (figures), warm, whole process <= 0.5 s", w <= TARGETS["sim_warm"],
          f"{fmt(w)} s")
        ratio = t_own / w if t_own else None
        T("... >= 400x legacy FEniCS the listing way on the listing's own mesh (mshr 30, 1005 s)"
          + (" [FEniCS time REUSED]" if reused else ""),
          None if ratio is None else ratio >= TARGETS["sim_vs_fenics_own"],
          f"{fmt(w)} s" + (f" vs {fmt(t_own)} s = {ratio:.0f}x (needs <= {t_own / 400:.3f} s)" if ratio else
                           " (FEniCS not run here)")
          + (f"; FEniCS {fmt(t_own)} s measured {reused['date']} on {reused['cpu']}" if reused else ""))
        if fen:
            for key in ("sim_listing_08", "sim_listing"):
                w = rows[key]["warm"]
                ratio = t_fen / w
                T(f"simulate listing --out, warm, {'FEniCS mesh' if key.endswith('08') else 'default mesh'}"
                  f": >= 300x FEniCS on the 0.8 µm mesh (whole process)", ratio >= TARGETS["sim_vs_fenics"],
                  f"{fmt(w)} s vs {fmt(t_fen)} s = {ratio:.0f}x (needs <= {t_fen / 300:.3f} s)")
        T("fit of the 151-point curve --out --json, warm <= 1 s", rows["fit151"]["warm"] <= TARGETS["fit_warm"],
          f"{fmt(rows['fit151']['warm'])} s")
        T("fit of the 151-point curve --out --json, cold <= 2.5 s", rows["fit151"]["cold"] <= TARGETS["fit_cold"],
          f"{fmt(rows['fit151']['cold'])} s")
        ws, wd = rows["fit_long_select"]["warm"], rows["fit_long_select_drift"]["warm"]
        T("fit --select of the 1-h recording, warm, whole process <= 2 s", ws <= TARGETS["long_sel_whole"],
          f"{fmt(ws)} s")
        T("... with --baseline-drift linear <= 1.3x the plain selection (warm, whole process)",
          wd <= TARGETS["drift_ratio"] * ws, f"{fmt(wd)} s = {wd / ws:.2f}x (cpu {rows['fit_long_select_drift']['warm_cpu'] / rows['fit_long_select']['warm_cpu']:.2f}x)")
        wh = rows["sim_h_fields"]["warm"]
        T("simulate --fields on the H pattern, 1-s steps, warm <= 5 s (XDMF + HDF5)", wh <= TARGETS["h_fields"],
          f"{fmt(wh)} s (cold {fmt(rows['sim_h_fields']['cold'])} s)")
        T("one fit of the 60-frame 1-h recording <= 0.1 s (in-process)", ip["long_fit"] <= TARGETS["long_fit"],
          f"{fmt(ip['long_fit'])} s")
        T("9-combination selection on it <= 1 s (in-process)", ip["long_sel"] <= TARGETS["long_sel"],
          f"{fmt(ip['long_sel'])} s")
        T("oc.simulate with F_tot, warm system, listing protocol <= 5 ms", ip["simulate_warm"] <= TARGETS["simulate_warm"],
          f"{ip['simulate_warm'] * 1e3:.2f} ms")
        T("oc.simulate with F_tot, motor y (README example) <= 5 ms", ip["simulate_warm_y"] <= TARGETS["simulate_warm"],
          f"{ip['simulate_warm_y'] * 1e3:.2f} ms ({ip['force_method_y']})")
        if brow is not None:
            T(f"batch of {args.batch_cells} synthetic cells on 2 local workers <= 60 s (run_batch wall)",
              brow["batch_wall"] <= TARGETS["batch_1000"] if args.batch_cells >= 1000 else None,
              f"{fmt(brow['batch_wall'])} s" + ("" if args.batch_cells >= 1000 else " (fewer cells than the target's)"))
        R(f"  (section wall time {time.perf_counter() - t_section:.0f} s)")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return tgt


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0], epilog=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(ap)
    ap.add_argument("--out", metavar="FILE", help="also write the report to FILE")
    args = ap.parse_args(argv)
    from fenics_bridge import Report

    R = Report()
    R(f"optocell whole-process benchmark {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; "
      f"load average {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    tgt = section(args, R)
    R()
    R("Summary: " + ", ".join(f"{sum(1 for _, ok in tgt if ok is v)} {lab}"
                              for v, lab in ((True, "PASS"), (False, "FAIL"), (None, "n/a"))))
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(R.text())
    return 0


def add_arguments(ap) -> None:
    if not any(a.dest == "quick" for a in ap._actions):
        ap.add_argument("--quick", action="store_true", help="fewer repeats")
    if not any(a.dest == "no_fenics" for a in ap._actions):
        ap.add_argument("--no-fenics", action="store_true", help="skip the FEniCS rows")
    ap.add_argument("--fenics-runs", type=int, default=1, help="whole-process FEniCS listing runs (~200 s each)")
    if not any(a.dest == "fenics_mesh" for a in ap._actions):
        ap.add_argument("--fenics-mesh", choices=("listing", "same", "both"), default="listing",
                        help="FEniCS on the listing's own mshr mesh (default), on the 0.8 µm mesh, or both")
    if not any(a.dest == "fenics_from" for a in ap._actions):
        ap.add_argument("--fenics-from", metavar="FILE",
                        help="reuse the listing-own-mesh FEniCS time recorded in FILE (a results file of this script) "
                             "instead of running FEniCS; labelled REUSED with its date and CPU")
        ap.add_argument("--fenics-seconds", type=float, metavar="S",
                        help="with --fenics-from: the recorded FEniCS whole-process seconds (default: read from FILE)")
    ap.add_argument("--no-batch", action="store_true", help="skip the batch row")
    ap.add_argument("--batch-cells", type=int, default=1000, help="cells of the batch row (default 1000)")


if __name__ == "__main__":
    sys.exit(main())
