"""``optocell demo``: the main job end to end on built-in examples (no data needed).

1. Static: FE disc vs the analytic disc (Section 4-5), and the Section 10 comparison of the
   hazard pattern (Eq. 31 motor) with the disc (Eq. 30 motor) at σ_back = 4 kPa, l_p = 4 µm.
2. Time course: the paper's Disc 1000 µm² fit (Tables 2-3, Kelvin-Voigt + double sigmoid).
3. Fit: that curve sampled every 10 s with 2 % noise, fitted back (baseline + 5 PA parameters).
Everything is written to ``--out`` (default ``optocell-demo``).
"""

from __future__ import annotations

import time

import numpy as np

from . import options
from .common import print_json

__all__ = ["register", "run", "static_step", "time_course_step", "fit_step"]


def register(sub):
    options.add_command(sub, "demo", run, "run the built-in example end to end (static, time course, fit) into --out",
                        doc=__doc__)


def run(args) -> int:
    from ..io.jsoncsv import write_json
    from ..io.outdir import staged_dir

    t0 = time.perf_counter()
    args = options.checked(args)  # --out (default optocell-demo), --mesh-size, --seed: their rows
    h = args.mesh_size
    say = (lambda *a: None) if args.json else print
    with staged_dir(args.out, "demo") as out:
        report = {"static": static_step(out, h, say)}
        report["time_course"], tc, system, p, prof = time_course_step(out, h, say)
        report["fit"] = fit_step(out, h, say, tc, system, p, prof, args.seed)
        report["wall_s"] = time.perf_counter() - t0
        write_json(out / "demo.json", report)
    say(f"wrote {args.out}/ in {report['wall_s']:.1f} s (static_*/, timecourse/, fit/, demo.json)")
    if args.json:
        print_json(report)
    return 0


def static_step(out, h, say) -> dict:
    """1. FE disc vs the analytic disc, and the Section 10 hazard / disc comparison."""
    from .. import analytic
    from ..specs import table as T
    from ..specs.assemble import solve_static_run
    from .static import write_outputs as write_static_outputs

    say("1. static contractile disc, FE vs analytic (σ = 4 kPa, l_p = 4 µm, 1000 µm²)")
    v = {**T.defaults("static"), "pattern": "disc", "area": 1000.0, "lp": 4.0, "sigma_back": 4.0, "mesh_size": h}
    iso, _ = solve_static_run({**v, "motor": "isotropic"})
    ua = analytic.strain_energy_pJ(analytic.radius_from_area(1000), 4.0, 4.0)
    fa = analytic.total_force_nN(analytic.radius_from_area(1000), 4.0, 4.0)
    dy, _ = solve_static_run({**v, "motor": "y"})
    hz, _ = solve_static_run({**v, "pattern": "hazard", "motor": "default"})
    s = {
        "disc_isotropic_strain_energy_pJ": iso.strain_energy_pJ,
        "analytic_strain_energy_pJ": ua,
        "relative_error": iso.strain_energy_pJ / ua - 1,
        "disc_isotropic_total_force_nN": iso.total_force_nN,
        "analytic_total_force_nN": fa,
        "disc_y_strain_energy_pJ": dy.strain_energy_pJ,
        "hazard_strain_energy_pJ": hz.strain_energy_pJ,
        "hazard_over_disc_y": hz.strain_energy_pJ / dy.strain_energy_pJ,
        "effective_boundary_ratio": (1.5 * np.pi + 3) / (2 * np.pi),
        "n_dofs_disc": iso.system.n_dofs,
    }
    say(f"   U_s FE {s['disc_isotropic_strain_energy_pJ']:.5f} pJ, analytic {ua:.5f} pJ (rel. error {s['relative_error']:+.1e})")
    say(f"   Section 10: U_s hazard {s['hazard_strain_energy_pJ']:.4f} pJ, disc (σ_yy) {s['disc_y_strain_energy_pJ']:.4f} pJ, "
        f"ratio {s['hazard_over_disc_y']:.3f} (effective-boundary ratio {s['effective_boundary_ratio']:.3f})")
    write_static_outputs(out / "static_disc_isotropic", iso, iso.summary())
    write_static_outputs(out / "static_hazard", hz, hz.summary())
    return s


def time_course_step(out, h, say):
    """2. The paper's Disc 1000 µm² time course → ``(report, time course, system, preset, profile)``."""
    from .. import presets
    from ..io.jsoncsv import write_csv, write_json
    from ..plot.timecourse import energy_figure
    from ..specs.assemble import build_run
    from ..specs.spec import RunSpec
    from ..timecourse import simulate

    p = presets.get("disc1000")
    say(f"2. time course, preset disc1000 ({p['source']}), Kelvin-Voigt + double sigmoid")
    run = RunSpec.from_preset("disc1000", "simulate", mesh_size=h, t_start=-300.0, t_end=1000.0, dt=1.0)
    system, protocol = build_run(run.values())
    prof = protocol.profile
    tc = simulate(system, protocol)
    summ = tc.summary()
    tcs = {k: summ[k] for k in ("baseline_strain_energy_pJ", "peak_strain_energy_pJ", "peak_time_s", "relative_increase",
                                "half_return_time_s", "sigma_max_kPa")}
    write_csv(out / "timecourse" / "energy.csv", {"time_s": tc.time_s, "sigma_act_kPa": tc.sigma_act_kPa,
                                                 "strain_energy_pJ": tc.strain_energy_pJ, "total_force_nN": tc.total_force_nN})
    write_json(out / "timecourse" / "summary.json", summ)
    energy_figure(tc, out / "timecourse" / "energy.png")
    say(f"   baseline {tcs['baseline_strain_energy_pJ']:.4f} pJ, peak {tcs['peak_strain_energy_pJ']:.4f} pJ at {tcs['peak_time_s']:g} s "
        f"(+{100 * tcs['relative_increase']:.0f} %), σ_max {tcs['sigma_max_kPa']:.2f} kPa")
    return tcs, tc, system, p, prof


def fit_step(out, h, say, tc, system, p, prof, seed: int) -> dict:
    """3. The time course sampled every 10 s with 2 % noise, fitted back (what ``optocell fit`` writes)."""
    from ..fit.data import curve_from_arrays, write_curve_csv
    from ..fit.outputs import fit_columns, fit_document, fit_figures, write_fit_outputs
    from ..fit.run import fit_one
    from ..io.provenance import software_versions
    from ..specs.assemble import FitProblem
    from ..specs.fitting import FitOptions

    say("3. fit: the curve sampled every 10 s with 2 % noise, fitted back")
    rng = np.random.default_rng(seed)
    sel = (tc.time_s % 10.0) == 0
    U_d = tc.strain_energy_pJ[sel] * (1 + 0.02 * rng.standard_normal(sel.sum()))
    curve = curve_from_arrays(tc.time_s[sel], U_d, std_pJ=0.02 * tc.strain_energy_pJ[sel], pa_time_s=0.0,
                              source="demo synthetic")
    write_curve_csv(out / "fit" / "data.csv", curve)
    tfit = time.perf_counter()
    problem = FitProblem.from_options(FitOptions(pattern="disc", area_um2=1000.0, lp_um=p["lp_um"], motor=p["motor"],
                                                 mesh_size_um=h))  # the system of step 2 (cached)
    res = fit_one(problem, curve, quiet=False).fit
    c = res.contract()
    truth = {k: p[k] for k in ("sigma_back_kPa", "sigma0_kPa", "t_act_s", "t_rel_s", "tau_act_s", "tau_rel_s")}
    truth["sigma_max_kPa"] = prof.sigma_max_kPa
    report = {"fitted": c, "truth": truth, "fit_time_s": time.perf_counter() - tfit}
    settings = {"lp_um": p["lp_um"], "lp_source": "given", "pattern": "disc", "area_um2": 1000.0,
                "motor": p["motor"], "preset": "disc1000", "mesh_size_um": h, "simulation_dt_max_s": 1.0}
    write_fit_outputs(out / "fit", fit_document(res, curve, settings, versions=software_versions()),
                      fit_columns(curve, res), fit_figures(res, curve))
    for k, tv in truth.items():
        v, e = c[k], c["stderr"][k]
        say(f"   {k:<15} true {tv:8.3f}   fitted {v:8.3f} ± {e if e is not None else float('nan'):.3f}")
    say(f"   fit time {report['fit_time_s']:.2f} s")
    return report
