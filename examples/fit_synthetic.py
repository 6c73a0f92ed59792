"""Fit a strain-energy curve end to end, on synthetic data from a paper preset.

1. simulate the preset (Table 2 baseline + Table 3 PA parameters) with the full model,
   sample every 10 s with 2 % noise and write it as ``curve.csv`` (time_s, strain_energy_pJ, sem_pJ);
2. read it back, fit σ_back (baseline) and the double-sigmoid PA parameters;
3. run the 9-combination model selection (Fig. 4) and write the tables and figures.

    python examples/fit_synthetic.py [--out DIR] [--mesh-size 2.0] [--preset disc500]

Checks every fitted parameter against the truth (within 4 standard errors) and that the
simulated law ranks first.

The same fit from the command line:

    optocell fit fit_example/curve.csv --preset disc500 --mesh-size 2.0 --select --out fit_example/cli
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import numpy as np

from optocell import presets
from optocell.fit.data import curve_from_arrays, read_curve, write_curve_csv
from optocell.fit.forward import build_trace
from optocell.fit.photoactivation import fit_curve
from optocell.fit.selection import select_models
from optocell.io.jsoncsv import write_csv, write_json
from optocell.plot import save
from optocell.plot.fit import plot_fit_summary, plot_selection


def simulate(preset: str, mesh_size_um: float, seed: int = 0):
    p = presets.get(preset)
    trace = build_trace(p["pattern"], p["area_um2"], p["lp_um"], p["motor"], mesh_size_um=mesh_size_um)
    prof = presets.profile(preset)
    tg = np.linspace(-100.0, 900.0, 4001)  # fine step 0.25 s
    U = trace(p["model"], tg, p["sigma_back_kPa"], prof.sample(tg, tg[1] - tg[0]))
    t = np.arange(-100.0, 900.1, 10.0)
    Us = np.interp(t, tg, U)
    rng = np.random.default_rng(seed)
    return curve_from_arrays(t, Us * (1 + 0.02 * rng.standard_normal(t.size)), sem_pJ=0.02 * Us), p, prof


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("fit_example"), metavar="DIR", help="output folder (default fit_example)")
    ap.add_argument("--mesh-size", type=float, default=2.0, metavar="UM", help="FE mesh size [µm] (default 2)")
    ap.add_argument("--preset", default="disc500", help="paper preset simulated as the data (default disc500)")
    a = ap.parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")

    curve, p, truth = simulate(a.preset, a.mesh_size)
    write_curve_csv(a.out / "curve.csv", curve)
    curve = read_curve(a.out / "curve.csv", pa_time_s=0.0)

    trace = build_trace(p["pattern"], p["area_um2"], p["lp_um"], p["motor"], mesh_size_um=a.mesh_size)
    fit = fit_curve(curve, trace, "kelvin-voigt", "double-sigmoid", lp_um=p["lp_um"])
    c = fit.contract()
    print(f"preset {a.preset} ({p['source']}):")
    for k in ("sigma_back_kPa", "sigma0_kPa", "sigma_max_kPa", "t_act_s", "t_rel_s", "tau_act_s", "tau_rel_s"):
        true = p["sigma_back_kPa"] if k == "sigma_back_kPa" else truth.sigma_max_kPa if k == "sigma_max_kPa" else p[k]
        print(f"  {k:<15} fit {c[k]:8.4g} ± {c['stderr'][k]:.2g}   truth {true:8.4g}")
        assert abs(c[k] - true) <= 4 * c["stderr"][k] + 0.02 * abs(true), (k, c[k], true)

    sel = select_models(curve, trace, lp_um=p["lp_um"], precomputed=[fit])
    print("ranking by AIC:")
    for r in sel.table():
        print(f"  {r['rank']}. {r['model']:<13} {r['profile']:<15} AIC {r['aic']:9.2f}  ΔAIC {r['delta_aic']:8.2f}")
    write_json(a.out / "fit.json", fit.to_dict())
    write_csv(a.out / "selection.csv", sel.columns())
    save(plot_fit_summary(fit, curve), a.out / "fit.png")
    save(plot_selection(sel, curve), a.out / "selection.png")
    assert sel.table()[0]["model"] == "kelvin-voigt", sel.table()[0]  # the simulated law ranks first
    print(f"wrote {a.out}/curve.csv, fit.json, selection.csv, fit.png, selection.png")


if __name__ == "__main__":
    main()
