"""Parameter recovery of the photoactivation fit (issue 4 check), over many noise seeds.

Truth: Kelvin-Voigt + double sigmoid on a 500 µm² disc (l_p = 2.65 µm, σ_back = 2.23 kPa), PA
parameters of Table 3 (Disc 1000 µm² column by default), simulated on a *finer* mesh
(1.5 µm) and a *finer* step (0.25 s) than the fit uses (2.0 µm, 1 s), sampled every 10 s from
-100 s to 900 s with 2 % Gaussian noise (the std is given to the fit as ``sem_pJ``).

For every seed and parameter we check |fit - truth| ≤ 2 · stderr and print the coverage rate
(the nominal rate of a 2-σ interval is 95 %; ``*`` marks a miss).

Measured (20 seeds, disc1000 truth): 85-100 % per parameter (σ_back 100, σ0 90, σ_max 85,
t_act 100, t_rel 95, τ_act 90, τ_rel 85 %); all seven inside together in 65 % of the seeds. The
small excess of misses over the nominal 5 % comes from the mesh/step difference between truth
and fit (σ_max is ≈ 0.4 % low on average), which the statistical errors do not include.

    python benchmarks/fit_recovery.py [--seeds 20] [--preset disc1000] [--noise 0.02]
        [--protocol global|half|pulses|drift]

Protocols (issue 12): ``half`` = PA on the left half of the disc only (``--pa-region
half:0,0``; truth and fit both local, meshes as above), ``pulses`` = three pulses of one
double sigmoid (1.0 kPa, 20/120 s centres, 8/25 s widths) at 0, 300, 600 s, ``drift`` = the
global curve plus a linear drift of -15 % of the baseline per 1000 s, fitted with
``--baseline-drift linear`` (the drift slope is reported as an eighth parameter).
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from test_fit_helpers import real_trace, synthetic_curve  # noqa: E402

from optocell.activation import DoubleSigmoid  # noqa: E402
from optocell import presets  # noqa: E402
from optocell.fit.photoactivation import fit_curve  # noqa: E402

SHORT = {"sigma_back_kPa": "s_back", "sigma0_kPa": "s0", "sigma_max_kPa": "s_max", "t_act_s": "t_act",
         "t_rel_s": "t_rel", "tau_act_s": "tau_act", "tau_rel_s": "tau_rel"}
KEYS = ("sigma_back_kPa", "sigma0_kPa", "sigma_max_kPa", "t_act_s", "t_rel_s", "tau_act_s", "tau_rel_s")


def _setup(protocol: str, truth, fine_mesh: float, fit_mesh: float, lp: float):
    """(fine trace, coarse trace, truth profile, pulse onsets or None)."""
    from optocell.activation import PulseTrain
    from optocell.fit.forward import build_trace
    from optocell.mesh import HalfPlane

    kw = dict(area_um2=500.0, lp_um=lp)
    if protocol == "half":
        region = HalfPlane(0.0, 0.0)
        return (build_trace("disc", motor="y", mesh_size_um=fine_mesh, pa_region=region, **kw),
                build_trace("disc", motor="y", mesh_size_um=fit_mesh, pa_region=region, **kw), truth, None)
    fine, coarse = real_trace(mesh_size_um=fine_mesh, **kw), real_trace(mesh_size_um=fit_mesh, **kw)
    if protocol == "pulses":
        onsets = (0.0, 300.0, 600.0)
        pulse = DoubleSigmoid(1.0, 20.0, 120.0, 8.0, 25.0)
        return fine, coarse, PulseTrain(tuple(pulse.with_onset(o) for o in onsets)), onsets
    return fine, coarse, truth, None


def run(seeds: int = 20, preset: str = "disc1000", noise: float = 0.02, fine_mesh: float = 1.5,
        fit_mesh: float = 2.0, quiet: bool = False, protocol: str = "global") -> dict:
    from optocell.fit.data import curve_from_arrays

    p = presets.get(preset)
    truth = DoubleSigmoid(p["sigma0_kPa"], p["t_act_s"], p["t_rel_s"], p["tau_act_s"], p["tau_rel_s"])
    sb, lp = 2.23, 2.65
    fine, coarse, prof, onsets = _setup(protocol, truth, fine_mesh, fit_mesh, lp)
    one = prof.pulses[0] if onsets else prof
    true = {"sigma_back_kPa": sb, "sigma_max_kPa": prof.sigma_max_kPa, **one.params()}
    keys = KEYS + (("drift_pJ_per_s",) if protocol == "drift" else ())
    hits = {k: 0 for k in keys}
    all_in = 0
    times = []
    for seed in range(seeds):
        curve, Us = synthetic_curve(fine, "kelvin-voigt", prof, sb, noise=noise, seed=seed, dt=0.25)
        if protocol == "drift":
            beta = -0.15 * Us[0] / 1000.0
            Ud = Us + beta * curve.time_s
            rng = np.random.default_rng(1000 + seed)
            curve = curve_from_arrays(curve.time_s, Ud * (1 + noise * rng.standard_normal(Ud.size)), sem_pJ=noise * Ud)
            true["drift_pJ_per_s"] = beta
        t0 = time.perf_counter()
        fit = fit_curve(curve, coarse, "kelvin-voigt", "double-sigmoid", lp_um=lp, pulse_onsets_s=onsets,
                        drift="linear" if protocol == "drift" else "none")
        times.append(time.perf_counter() - t0)
        c = fit.contract()
        if protocol == "drift":
            c["drift_pJ_per_s"], c["stderr"]["drift_pJ_per_s"] = fit.drift.slope_pJ_per_s, fit.drift.stderr_pJ_per_s
        ok = {k: abs(c[k] - true[k]) <= 2.0 * c["stderr"][k] for k in keys}
        for k in keys:
            hits[k] += ok[k]
        all_in += all(ok.values())
        if not quiet:
            print(f"seed {seed:2d}: " + "  ".join(f"{SHORT.get(k, k)}={c[k]:.4g}±{c['stderr'][k]:.2g}"
                                                  f"{'' if ok[k] else '*'}" for k in keys))
    rate = {k: hits[k] / seeds for k in keys}
    out = {"seeds": seeds, "coverage_2sigma": rate, "all_parameters_inside": all_in / seeds,
           "mean_coverage": float(np.mean(list(rate.values()))), "fit_time_s_median": float(np.median(times))}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--preset", default="disc1000")
    ap.add_argument("--noise", type=float, default=0.02)
    ap.add_argument("--quiet", action="store_true")
    ap.add_argument("--protocol", default="global", choices=("global", "half", "pulses", "drift"))
    a = ap.parse_args(argv)
    logging.basicConfig(level=logging.ERROR)
    res = run(a.seeds, a.preset, a.noise, quiet=a.quiet, protocol=a.protocol)
    print(f"\nrecovery over {res['seeds']} seeds ({a.protocol}, truth {a.preset}, {100 * a.noise:g} % noise, "
          "10 s sampling):")
    for k, v in res["coverage_2sigma"].items():
        print(f"  {k:<16} inside 2σ in {100 * v:5.1f} % of the seeds")
    print(f"  all {len(res['coverage_2sigma'])} inside        in {100 * res['all_parameters_inside']:5.1f} % of the seeds")
    print(f"  median fit time {res['fit_time_s_median']:.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
