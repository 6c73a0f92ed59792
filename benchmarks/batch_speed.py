"""Batch-fit speed: N synthetic cells fitted with the local process engine (issue 7).

    python benchmarks/batch_speed.py [--cells 100] [--workers 2] [--area 1000] [--mesh-size UM]

Cells: Table 2/3 Disc 1000 µm²-like parameters (l_p 3.75 µm, σ_back 3.91 kPa, double sigmoid
σ0 1.8 kPa, t_act 79 s, t_rel 416 s, τ_act 33 s, τ_rel 60 s), each varied by 10 %, simulated
with optocell on the default mesh, sampled every 10 s from -100 s to 900 s with 2 % noise.
The timed part is ``run_batch`` (spawn of the workers, one mesh + factorization per worker,
all fits, tables and the parameter figure); the data generation is timed separately.
Target: < 60 s for 100 cells on a 2-core machine. Also reports a resume run (nothing fitted).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path


def main(argv=None) -> int:
    from optocell.activation import DoubleSigmoid
    from optocell.batch.cells import run_batch
    from optocell.batch.synthetic import write_synthetic_cells
    from optocell.batch.engine import LocalEngine, default_workers

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cells", type=int, default=100)
    ap.add_argument("--workers", type=int, default=default_workers())
    ap.add_argument("--area", type=float, default=1000.0)
    ap.add_argument("--lp", type=float, default=3.75)
    ap.add_argument("--mesh-size", type=float, default=None, help="FE mesh size [µm] (default: the mesh module's)")
    ap.add_argument("--keep", metavar="DIR", help="write into DIR instead of a temporary folder")
    a = ap.parse_args(argv)

    with tempfile.TemporaryDirectory() as tmp:
        d = Path(a.keep) if a.keep else Path(tmp)
        t = time.perf_counter()
        truth = write_synthetic_cells(d / "cells.csv", n_cells=a.cells, seed=2023, area_um2=a.area, lp_um=a.lp,
                                      mesh_size_um=a.mesh_size, sigma_back_kPa=3.91,
                                      profile=DoubleSigmoid(1.8, 79.0, 416.0, 33.0, 60.0))
        t_gen = time.perf_counter() - t
        opts = dict(pattern="disc", area_um2=a.area, lp_um=a.lp, motor="y", mesh_size_um=a.mesh_size)
        t = time.perf_counter()
        with LocalEngine(a.workers) as eng:
            res = run_batch(d / "cells.csv", d / "out", opts, engine=eng)
        wall = time.perf_counter() - t
        t = time.perf_counter()
        with LocalEngine(a.workers) as eng:
            again = run_batch(d / "cells.csv", d / "out", opts, engine=eng)
        wall_resume = time.perf_counter() - t
        errs = [abs(r["sigma_max_kPa"] / truth[r["cell_id"]]["sigma_max_kPa"] - 1) for r in res.rows
                if r["status"] == "ok"]
        fit_times = [r["fit_time_s"] for r in res.rows if r.get("fit_time_s")]
        print(f"cells: {a.cells} ({res.cells_ok} ok, {res.cells_failed} failed); disc {a.area:g} µm², "
              f"mesh {'default' if a.mesh_size is None else f'{a.mesh_size:g} µm'}, {a.workers} worker process(es)")
        print(f"data generation: {t_gen:.2f} s")
        print(f"batch wall time: {wall:.2f} s ({wall / a.cells * 1e3:.0f} ms per cell; median fit in a worker "
              f"{statistics.median(fit_times):.3f} s)")
        print(f"resume (nothing to fit: {again.cells_fitted} fitted, {again.cells_reused} reused): {wall_resume:.2f} s")
        print(f"sigma_max relative error vs truth: median {statistics.median(errs):.2%}, max {max(errs):.2%}")
        print("target < 60 s:", "met" if wall < 60 else "NOT met")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
