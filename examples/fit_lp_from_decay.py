"""Why l_p needs more than the energy level, and how a displacement decay profile fixes it.

The baseline energy is U_s = σ_back² · U_unit(l_p): for every l_p there is a σ_back that gives
the measured level, so the baseline alone cannot determine both (a fit without l_p is refused). The
*shape* of the substrate displacement near the cell edge (Fig. S1a-b) does: for the disc it is
the analytic Eq. 10, |u|(d) ∝ I1((r0 - d)/l_p) / I1(r0/l_p).

    python examples/fit_lp_from_decay.py [--out DIR]

Checks that the Bessel fit recovers l_p within 3 standard errors and writes ``decay_fit.json``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from optocell import analytic
from optocell.errors import InputError
from optocell.fit.baseline import fit_lp_from_decay
from optocell.io.jsoncsv import write_json
from optocell.specs.assemble import FitProblem
from optocell.specs.fitting import FitOptions


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("decay_fit_example"), metavar="DIR", help="output folder (default decay_fit_example)")
    a = ap.parse_args(argv)
    area = 1000.0
    r0 = analytic.radius_from_area(area)
    # same energy level from two very different (l_p, σ_back) pairs
    for lp in (3.75, 8.0):
        sb = 3.91 * np.sqrt(analytic.strain_energy_pJ(r0, 3.75, 1.0) / analytic.strain_energy_pJ(r0, lp, 1.0))
        print(f"l_p = {lp:5.2f} µm, sigma_back = {sb:5.2f} kPa -> U_s = {analytic.strain_energy_pJ(r0, lp, sb):.4f} pJ")
    try:
        FitProblem.from_options(FitOptions(lp_um=None)).require_lp()
        raise AssertionError("a fit must refuse the baseline alone")
    except InputError as exc:
        print(f"InputError: {exc}")
    d = np.linspace(0.0, 12.0, 25)
    rng = np.random.default_rng(0)
    u = np.abs(analytic.displacement(r0 - d, r0, 3.75, 3.91)) * (1 + 0.02 * rng.standard_normal(d.size))
    fit = fit_lp_from_decay(d, u, pattern="disc", radius_um=r0)
    print(f"decay-profile fit (Bessel, Eq. 10): l_p = {fit.lp_um:.3f} ± {fit.lp_stderr_um:.3f} µm (truth 3.75 µm)")
    expo = fit_lp_from_decay(d, u, pattern="disc", radius_um=r0, method="exponential")
    print(f"exponential decay (Fig. S1a dotted lines): l_p = {expo.lp_um:.3f} ± {expo.lp_stderr_um:.3f} µm")
    assert abs(fit.lp_um - 3.75) < 3 * fit.lp_stderr_um + 0.02, fit.lp_um
    write_json(a.out / "decay_fit.json", {"bessel": fit.to_dict(), "exponential": expo.to_dict()})


if __name__ == "__main__":
    main()
