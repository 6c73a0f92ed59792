"""Batch fit of a synthetic cell population in two conditions, then a resumed re-run.

    python examples/batch_cells.py [--out DIR] [--mesh-size 2] [--scheduler local]

Simulates 6 cells per condition (Table 3 Disc 500 µm²-like parameters, 10 % cell-to-cell
spread, sampled every 10 s, 2 % noise) into DIR/cells.csv, fits every cell with the
local process engine (or Dask with --scheduler local), prints the per-condition means next to
the truth (checked: within 10 %), and re-runs the batch to check that finished cells are not
fitted again. The same
from the shell:

    optocell batch DIR/cells.csv --pattern disc --area 500 --lp 2.65 --motor y \\
        --model kelvin-voigt --profile double-sigmoid --pa-time 0 --mesh-size 2 --out DIR/fit
"""

import argparse
import statistics
from pathlib import Path

from optocell.batch.cells import run_batch
from optocell.batch.synthetic import write_synthetic_cells
from optocell.batch.engine import make_engine


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("optocell-batch-demo"), metavar="DIR", help="output folder (default optocell-batch-demo)")
    ap.add_argument("--mesh-size", type=float, default=2.0, metavar="UM", help="FE mesh size [µm] (default 2)")
    ap.add_argument("--scheduler", default=None, help="'local' for a Dask LocalCluster (default: local processes)")
    ap.add_argument("--cells", type=int, default=6, help="cells per condition (default 6)")
    a = ap.parse_args(argv)
    out, scheduler = a.out, a.scheduler
    truth = write_synthetic_cells(out / "cells.csv", n_cells=a.cells, conditions=("control", "blebbistatin"), seed=11,
                                  mesh_size_um=a.mesh_size)
    # the per-condition map can set pattern, area, lp, motor, ... (here it only restates the disc for one condition)
    cond_map = {"blebbistatin": {"lp": 2.65, "area": 500}}
    opts = dict(pattern="disc", area_um2=500.0, lp_um=2.65, motor="y", model="kelvin-voigt",
                profile="double-sigmoid", pa_time_s=0.0, mesh_size_um=a.mesh_size)
    with make_engine(scheduler, 2) as engine:
        res = run_batch(out / "cells.csv", out / "fit", opts, conditions_map=cond_map, engine=engine)
        print(f"fitted {res.cells_fitted} cell(s) in {res.wall_s:.1f} s on {res.engine['engine']}: "
              f"{res.cells_ok} ok, {res.cells_failed} failed")
        assert res.cells_failed == 0
        for cond in ("control", "blebbistatin"):
            rows = [r for r in res.rows if r["condition"] == cond and r["status"] == "ok"]
            for k in ("sigma_back_kPa", "sigma_max_kPa", "t_act_s", "t_rel_s"):
                fit = statistics.mean(r[k] for r in rows)
                true = statistics.mean(truth[r["cell_id"]][k] for r in rows)
                print(f"  {cond:<13} {k:<15} fit {fit:8.3f}   truth {true:8.3f}")
                assert abs(fit / true - 1) < 0.1, (cond, k, fit, true)
        again = run_batch(out / "cells.csv", out / "fit", opts, conditions_map=cond_map, engine=engine)
        print(f"re-run: {again.cells_fitted} fitted, {again.cells_reused} reused ({again.wall_s:.2f} s)")
        assert again.cells_fitted == 0 and again.cells_reused == len(res.rows)
    print(f"tables and figures in {out / 'fit'}: cells.csv, conditions.csv, batch.json, cells/*.json, curves/*.csv, "
          "contact_sheet.png, parameters.png")


if __name__ == "__main__":
    main()
