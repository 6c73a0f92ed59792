"""Fig. S1 analyses on the synthetic sample inputs (decay, energy, actin, adhesion).

    python examples/analysis_fig_s1.py [--out DIR]

Writes the samples and every table/plot into DIR (default ./optocell-analysis-demo), prints
the recovered numbers next to the values the samples were made with and checks them. The same can
be done from the shell with ``optocell analyze samples --out DIR`` and
``optocell analyze {decay,energy,actin,adhesion} ... --out DIR``.
"""

import argparse
from pathlib import Path

from optocell import imagefiles
from optocell.analysis import actin, adhesion, decay, energy
from optocell.analysis.samples import write_samples
from optocell.io.jsoncsv import write_csv
from optocell.plot import analysis as plots, save


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("optocell-analysis-demo"), metavar="DIR", help="output folder (default optocell-analysis-demo)")
    out = ap.parse_args(argv).out
    truth = write_samples(out / "samples")
    s = out / "samples"

    # (a-b) displacement decay: three measures in one table
    grid = decay.read_displacement(s / "displacement.csv")
    res = decay.analyze_decay(grid, decay.disc_outline(1000.0))
    write_csv(out / "decay_measures.csv", decay.measures_table([res], ["1000 um2 disc"]))
    save(plots.plot_decay(res), out / "decay.png")
    t = truth["displacement"]
    print(f"decay: λ = {res.decay_length_um:.3f} µm (made with {t['decay_length_um']}), half max = {res.half_max_um:.3f} µm "
          f"(λ ln2 = {t['half_max_um']:.3f}), disc-model l_p = {res.model_lp_um:.3f} µm")
    assert abs(res.decay_length_um / t["decay_length_um"] - 1) < 0.05, res.decay_length_um
    assert abs(res.half_max_um / t["half_max_um"] - 1) < 0.15, res.half_max_um

    # (f-g) strain energy per cell, ANOVA, Tukey
    en = energy.analyze_energy(energy.read_energy_table(s / "cells.csv"), pa_time_s=0.0)
    save(plots.plot_energy_increase(en), out / "energy_increase.png")
    save(plots.plot_normalized_curves(en), out / "energy_curves.png")
    print(f"energy: ANOVA F = {en.anova['F']:.3g}, p = {en.anova['p']:.2g}; "
          + ", ".join(f"{p['a']}-{p['b']} p={p['p']:.2g}" for p in en.tukey))
    assert en.anova["p"] < 0.05, en.anova  # the samples are made with different increases per condition

    # (e) actin order
    img = imagefiles.read_image(s / "actin.tif")
    ac = actin.analyze_actin(img, imagefiles.read_mask(s / "actin_mask.png"), sigma_px=2.0)
    save(plots.plot_actin_overlay(img, ac), out / "actin_overlay.png")
    t = truth["actin"]
    print(f"actin: order {ac.order_parameter:.3f} (nominal {t['nominal_order']:.3f}), angle {ac.mean_angle_deg:.1f}° (made at {t['angle_deg']}°)")
    assert abs(ac.mean_angle_deg - t["angle_deg"]) < 2.0 and abs(ac.order_parameter - t["nominal_order"]) < 0.1

    # (d) adhesion area
    vin, cell = imagefiles.read_image(s / "vinculin.tif"), imagefiles.read_mask(s / "cell_mask.png")
    ad = adhesion.analyze_adhesion(vin, cell, pixel_size_um=0.2, threshold="otsu")
    save(plots.plot_adhesion(vin, cell, ad), out / "adhesion.png")
    print(f"adhesion: area {ad.area_um2:.2f} µm² (true {truth['adhesion']['area_um2']:.2f}), integrated signal {ad.integrated_signal:.4g}")
    assert abs(ad.area_um2 / truth["adhesion"]["area_um2"] - 1) < 0.1, ad.area_um2
    print(f"wrote everything to {out}")


if __name__ == "__main__":
    main()
