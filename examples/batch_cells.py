"""Batch fit of a synthetic cell population in two conditions, then a resumed re-run.

    python examples/batch_cells.py [OUT_DIR] [--scheduler local]

Simulates 6 cells per condition (Table 3 Disc 500 µm²-like parameters, 10 % cell-to-cell
spread, sampled every 10 s, 2 % noise) into OUT_DIR/cells.csv, fits every cell with the
local process engine (or Dask with --scheduler local), prints the per-condition means next to
the truth, and re-runs the batch to show that finished cells are not fitted again. The same
from the shell:

    optocell batch OUT_DIR/cells.csv --pattern disc --area 500 --lp 2.65 --motor y \\
        --model kelvin-voigt --profile double-sigmoid --pa-time 0 --mesh-size 2 --out OUT_DIR/fit
"""

import statistics
import sys
from pathlib import Path

from optocell.batch.cells import run_batch, write_synthetic_cells
from optocell.batch.engine import make_engine


def main(out="optocell-batch-demo", scheduler=None):
    out = Path(out)
    truth = write_synthetic_cells(out / "cells.csv", n_cells=6, conditions=("control", "blebbistatin"), seed=11)
    # the per-condition map can set pattern, area, lp, motor, ... (here it only restates the disc for one condition)
    cond_map = {"blebbistatin": {"lp": 2.65, "area": 500}}
    opts = dict(pattern="disc", area_um2=500.0, lp_um=2.65, motor="y", model="kelvin-voigt",
                profile="double-sigmoid", pa_time_s=0.0, mesh_size_um=2.0)
    with make_engine(scheduler, 2) as engine:
        res = run_batch(out / "cells.csv", out / "fit", opts, conditions_map=cond_map, engine=engine)
        print(f"fitted {res.cells_fitted} cell(s) in {res.wall_s:.1f} s on {res.engine['engine']}: "
              f"{res.cells_ok} ok, {res.cells_failed} failed")
        for cond in ("control", "blebbistatin"):
            rows = [r for r in res.rows if r["condition"] == cond and r["status"] == "ok"]
            for k in ("sigma_back_kPa", "sigma_max_kPa", "t_act_s", "t_rel_s"):
                fit = statistics.mean(r[k] for r in rows)
                true = statistics.mean(truth[r["cell_id"]][k] for r in rows)
                print(f"  {cond:<13} {k:<15} fit {fit:8.3f}   truth {true:8.3f}")
        again = run_batch(out / "cells.csv", out / "fit", opts, conditions_map=cond_map, engine=engine)
        print(f"re-run: {again.cells_fitted} fitted, {again.cells_reused} reused ({again.wall_s:.2f} s)")
    print(f"tables and figure in {out / 'fit'}: cells.csv, conditions.csv, parameters.png, cells/*.json")


if __name__ == "__main__":
    args = sys.argv[1:]
    sched = None
    if "--scheduler" in args:
        i = args.index("--scheduler")
        sched = args[i + 1]
        del args[i:i + 2]
    main(*args, scheduler=sched)
