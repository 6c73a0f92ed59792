"""``optocell sweep``: run a grid or list of simulation parameter sets, one summary table.

CONFIG.toml::

    [sweep]
    mode = "grid"                  # or "list" with [[runs]] tables
    [sweep.parameters]
    area = [500, 1000, 1500]
    lp = [2, 4]
    [base]
    pattern = "disc"
    sigma_back = 3.91
    motor = "isotropic"

Options: preset, pattern, area, lp, motor, sigma_back, model, profile, sigma0, t_act, t_rel,
tau_act, tau_rel, t0, t_start, t_end, dt, mesh_size, E_c, eta_c, nu_c, h_c, E_s, nu_s, h_s,
L_c, k_a, d, inner_radius, arm_width (units: µm, µm², kPa, s; also accepted with the unit
suffix, e.g. area_um2). The whole config is validated first: an unknown key or a bad value is
one error line naming the key (exit 1) and nothing is written.

Outputs in --out DIR: sweep.csv (one row per run: run, status, reason, the inputs,
baseline_strain_energy_pJ, peak_strain_energy_pJ, peak_time_s, relative_increase,
baseline/peak_total_force_nN, ...; for discs the normalised FE baseline zeta_fe, beta_fe and
the analytic closed forms), sweep.json, sweep.png, sweep_fig1.png (discs), sweep_area.png
(area swept). Engines as for ``optocell batch`` (--scheduler, --workers).
"""

from __future__ import annotations

from pathlib import Path

from . import options
from .common import Progress, print_json, print_table

__all__ = ["register", "run"]


def register(subparsers) -> None:
    options.add_command(subparsers, "sweep", run, "run a grid or list of simulation parameter sets (sweep.csv + plots)",
                        ("config", {"metavar": "CONFIG.toml", "help": "sweep configuration ([sweep], [base], [[runs]])"}),
                        __doc__)


def run(args) -> int:
    from ..batch.engine import check_scheduler, make_engine
    from ..batch.sweep import load_sweep_config, run_sweep

    from .fit import check_out

    spec = options.run_spec(args, "sweep")
    out = check_out(spec.output.out)
    check_scheduler(spec.engine.scheduler)
    runs = load_sweep_config(args.config)  # everything validated before anything runs or is written
    progress = Progress("run", enabled=not (spec.output.no_progress or spec.output.json))
    try:
        with make_engine(spec.engine.scheduler, spec.engine.workers) as engine:
            res = run_sweep(runs, out, engine=engine, progress=progress, plot=not spec.output.no_plot,
                            config_file=args.config)
    finally:
        progress.close()
    if spec.output.json:
        print_json(res.summary())
        return 0
    print_table({"runs": len(res.rows), "ok": res.runs_ok, "failed": res.runs_failed,
                 "swept": ", ".join(res.swept) or "-", "engine": res.engine.get("engine"), "wall_s": res.wall_s})
    for r in res.rows:
        if r["status"] != "ok":
            print(f"failed: run {r['run']} ({r['label']}): {r['reason']}")
    print(f"wrote {', '.join(Path(w).name for w in res.written)} to {out}")
    return 0
