"""Speed of the fits (issue 4 targets: one 5-parameter PA fit ≤ 0.5 s including set-up, the
9-combination model selection ≤ 5 s).

Data: Kelvin-Voigt + double sigmoid (Table 3, Disc 1000 µm² PA parameters), -100 … 900 s every
10 s, 2 % noise; fit on a 1 s simulation grid. "set-up" = building the system (mesh, assembly,
factorizations, reduced model) for the fit's l_p in a fresh process + the baseline fit.

    python benchmarks/fit_speed.py [--mesh-size 2.0] [--area 500] [--repeat 5]

Measured (this machine): 500 µm² disc, mesh 2 µm (1338 dofs): one PA fit incl. cold set-up
0.15-0.33 s, warm 0.05 s, selection 0.8-1.0 s. 1000 µm² disc, default mesh (9824 dofs): warm fit
0.05-0.1 s and selection 1.4-1.9 s, but the *first* fit on a new system costs ≈ 2-2.4 s because
the reduced model (``optocell.reduced``) enriches its mode basis on first use; that one-time cost
is outside the fit code, and the 0.5 s target is met there only once the system is warm.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from test_fit_helpers import synthetic_curve  # noqa: E402

from optocell.activation import DoubleSigmoid  # noqa: E402
from optocell.fit.forward import build_trace  # noqa: E402
from optocell.fit.photoactivation import fit_curve  # noqa: E402
from optocell.fit.selection import select_models  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mesh-size", type=float, default=None, help="µm (default: the mesh module's default)")
    ap.add_argument("--area", type=float, default=1000.0)
    ap.add_argument("--lp", type=float, default=3.75)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args(argv)
    logging.basicConfig(level=logging.ERROR)
    truth = DoubleSigmoid(1.8, 79.0, 416.0, 33.0, 60.0)
    # the data come from a different l_p so that the fit's system is not in the cache
    tc = time.perf_counter()
    data_trace = build_trace("disc", a.area, a.lp * 1.001, "y", mesh_size_um=a.mesh_size)
    t_cold = time.perf_counter() - tc
    curve, _ = synthetic_curve(data_trace, "kelvin-voigt", truth, 3.91, seed=0, dt=0.5)

    t0 = time.perf_counter()
    trace = build_trace("disc", a.area, a.lp, "y", mesh_size_um=a.mesh_size)
    t_build = time.perf_counter() - t0
    t1 = time.perf_counter()
    grid = np.linspace(curve.time_s[0], curve.time_s[-1], 11)
    trace("kelvin-voigt", grid, 1.0, np.zeros(grid.size))  # first call builds the reduced model
    t_reduced = time.perf_counter() - t1
    t1 = time.perf_counter()
    fit = fit_curve(curve, trace, "kelvin-voigt", "double-sigmoid", lp_um=a.lp)
    t_first = time.perf_counter() - t1
    t_build += t_reduced
    sysm = getattr(trace, "system", None)
    ndofs = getattr(sysm, "n_dofs", "?")
    print(f"disc {a.area:g} µm², mesh size {a.mesh_size or 'default'} µm ({ndofs} dofs), {len(curve)} data points, "
          f"{fit.t_grid_s.size} simulation steps")
    print(f"cold set-up (mesh + assembly + factorizations, first system in the process) {t_cold:7.3f} s")
    print(f"set-up (build system for the fit's l_p; mesh/assembly cached) {t_build:7.3f} s")
    print(f"reduced model (first trace call)   {t_reduced:7.3f} s")
    print(f"PA fit (baseline + 5 params)       {t_first:7.3f} s  ({fit.n_model_evaluations} model evaluations)")
    print(f"one PA fit incl. set-up            {t_build + t_first:7.3f} s   (target ≤ 0.5 s)")
    print(f"one PA fit incl. cold set-up       {t_cold + t_reduced + t_first:7.3f} s")
    times = []
    for _ in range(a.repeat):
        t1 = time.perf_counter()
        fit_curve(curve, trace, "kelvin-voigt", "double-sigmoid", lp_um=a.lp)
        times.append(time.perf_counter() - t1)
    print(f"PA fit, warm (median of {a.repeat})      {np.median(times):7.3f} s")
    t2 = time.perf_counter()
    sel = select_models(curve, trace, lp_um=a.lp)
    t_sel = time.perf_counter() - t2
    print(f"model selection, 9 combinations    {t_sel:7.3f} s   (target ≤ 5 s); best: {sel.best.law} + {sel.best.profile_name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
