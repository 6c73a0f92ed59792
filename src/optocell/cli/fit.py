"""``optocell fit``: fit the model to a measured strain-energy curve (supplement Section 8).

Two stages, as in the paper: the background stress σ_back from the frames before PA (Table 2;
l_p given with --lp, or fitted from a displacement decay profile with --decay), then the PA
stress profile (Tables 3-4) with the full forward model (built once). With --select every
{elastic, kelvin-voigt, maxwell} × {rectangular, exponential, double-sigmoid} combination is
fitted and ranked by AIC (Fig. 4); the viscous fluid is excluded (no steady state).

--preset NAME (Tables 2-4, see ``optocell.presets``) sets pattern, area, l_p, motor, model
and profile (explicit options win) and adds the preset's PA parameters as a starting point.

Outputs in --out DIR (written only after everything succeeded, each file atomically):
fit.json (parameters with units and standard errors, statistics, data sha256, software
versions), fit.csv (data, model, residual), fit.png; with --select also selection.csv and
selection.png. --json prints one JSON object: sigma_back_kPa, sigma0_kPa, sigma_max_kPa,
t_act_s, t_rel_s, tau_act_s, tau_rel_s, stderr {same keys} (null where the profile has no such
parameter, and a stderr of null where it is infinite, i.e. the parameter is not identifiable),
plus model, profile, lp_um, statistics and warnings; with --select also ``ranking``
[{model, profile, aic}] best first and ``excluded`` (the viscous fluid, with the reason).
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Optional

from ..errors import InputError
from . import options
from .common import print_json, print_table
from .figures import FigureProcess, figure_process

__all__ = ["register", "check_out", "run"]

log = logging.getLogger(__name__)

def register(subparsers) -> None:
    options.add_command(subparsers, "fit", run,
                        "fit sigma_back and the PA stress profile to a strain-energy curve (Tables 2-4, Fig. 4)",
                        ("data", {"metavar": "DATA.csv", "help": "curve (time_s, strain_energy_pJ[, std_pJ|sem_pJ, n]) "
                                                                 "or long table with cell_id"}), __doc__)


def check_out(out) -> Optional[Path]:
    """``--out`` as a Path; an existing file (not a folder) is an error."""
    if out is None:
        return None
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"out: {str(out)!r} exists and is not a folder")
    return out


def run(args) -> int:
    spec = options.run_spec(args, "fit")
    out = check_out(spec.output.out)
    with figure_process(out is not None and not spec.output.no_plot) as figures:
        return _run(args, spec, out, figures)


def _run(args, spec, out, figures) -> int:
    from ..fit.baseline import lp_decay_fit
    from ..fit.columns import ReadOptions
    from ..fit.data import read_curve
    from ..fit.run import fit_one
    from ..io.provenance import software_versions
    from ..specs.assemble import fit_problem

    problem = fit_problem(spec, fit_decay=lp_decay_fit)  # l_p resolved once, here
    opts, decay = problem.options, problem.lp.decay
    curve = read_curve(args.data, pa_time_s=_pa_time(opts), condition=spec.fit.condition,
                       options=ReadOptions(**problem.read_fields()))
    problem.require_lp()
    bar = _progress(spec, opts)
    from ..fit.forward import system_trace

    trace = system_trace(problem.system())
    bar(1, bar.total)
    bar.stage(f"{opts.model} + {opts.profile}" + (" + linear drift" if opts.drift == "linear" else ""))

    def step(law, prof):  # --select: the requested fit (step 2), then each combination a step of the bar
        if bar.last < 2:
            bar(2, bar.total)
        bar(bar.last + 1, bar.total)
        bar.stage(f"--select: {law} + {prof} done")

    # one message per finding: printed by _print_result, or (--json) logged once by the fit
    done = fit_one(problem, curve, quiet=not spec.output.json, trace=trace, step=step)
    fit, selection = done.fit, done.selection
    bar.close()

    geometry = _geometry(trace, opts)
    fig_kw = _figure_kw(spec, args.data, geometry, opts)
    job = None  # the figures are drawn while the rest is assembled
    if out is not None and not spec.output.no_plot:
        job = figures.submit("optocell.fit.outputs:fit_figures", fit, curve, selection, **fig_kw)
    from ..fit.outputs import headline

    head, desc = headline(fit, selection)
    result = _printout(spec, opts, curve, head, desc, selection, geometry)

    written = []
    if out is not None:
        written = _write_outputs(spec, opts, args.data, curve, fit, selection, decay, software_versions(), job,
                                 geometry=geometry, fig_kw=fig_kw)
        result["out"] = [str(w) for w in written]
    if spec.output.json:
        print_json(result)
        return 0
    _print_result(result, head, selection, opts, desc, requested=fit)
    if written:
        print(f"wrote {len(written)} file(s) to {out}: {', '.join(Path(w).name for w in written)}")
    return 0


def _printout(spec, opts, curve, head, desc, selection, geometry) -> dict:
    """The --json object (fit.json holds all of it too): contract keys, record, geometry, fit."""
    from ..io.provenance import run_record

    result = head.contract()
    hd = head.to_dict()
    result.update({**run_record(), "model": head.law, "profile": head.profile_name, "headline": desc,
                   "lp_um": opts.lp_um, "lp_stderr_um": opts.lp_stderr_um, "lp_source": opts.lp_source,
                   **geometry, "preset": spec.preset, "statistics": hd["statistics"], "warnings": head.warnings,
                   "baseline_drift": hd["baseline_drift"], "residual_diagnostics": hd["residual_diagnostics"],
                   "data": {k: curve.describe()[k] for k in ("file_name", "sha256", "conversions", "notes")}})
    if selection is not None:
        result["ranking"] = selection.ranking()
        result["excluded"] = selection.excluded
    return result


def _progress(spec, opts):
    """The fit's progress bar (stderr, a terminal only; off with --json, --no-progress/--quiet):
    the system, the requested fit, then each combination of --select."""
    from ..activation import PROFILE_NAMES
    from ..laws import FIT_LAWS
    from .common import Progress

    bar = Progress("step", enabled=not (spec.output.json or spec.output.no_progress), desc="fit")
    bar.total = 2 + (len(FIT_LAWS) * len(PROFILE_NAMES) - 1 if spec.fit.select else 0)
    bar(0, bar.total)
    bar.stage("mesh and operators")
    return bar


def _pa_time(opts):
    """The PA onset: --pa-time, else the first --pulse-onsets value, else the file's (None)."""
    if opts.pa_time_s is None and opts.pulse_onsets_s:
        return opts.pulse_onsets_s[0]
    return opts.pa_time_s


def _print_result(result: dict, fit, selection, opts, desc, requested=None) -> None:
    if selection is not None:
        print(f"headline: {desc['text']}")
    rows = {"model": fit.law, "profile": fit.profile_name, "lp_um": f"{opts.lp_um:.4g} ({opts.lp_source})"}
    for k in ("sigma_back_kPa", "sigma0_kPa", "sigma_max_kPa", "t_act_s", "t_rel_s", "tau_act_s", "tau_rel_s"):
        v, e = result[k], result["stderr"][k]
        if v is not None:
            rows[k] = f"{v:.4g} ± {e:.2g}" if e is not None else f"{v:.4g} ± inf"
    if fit.drift is not None:
        d = fit.drift
        rows["drift_pJ_per_min"] = f"{60 * d.slope_pJ_per_s:.4g} ± {60 * d.stderr_pJ_per_s:.2g}"
    if fit.pulse_onsets_s:
        rows["pulses"] = f"{len(fit.pulse_onsets_s)} at {', '.join(f'{t:g}' for t in fit.pulse_onsets_s)} s"
    if fit.local_pa:
        rows["pa_region"] = dict(opts.system).get("pa_region")
    st = fit.statistics
    if st.get("weighted") is False:  # no std/sem: RSS/dof in pJ², not a reduced χ²
        rows["rss_per_dof_pJ2"] = f"{st['chi2_red']:.4g} (unweighted: no std/sem column)"
    else:
        rows["chi2_red"] = st["chi2_red"]
    rows.update({"aic": st["aic"], "bic": st["bic"], "n_points": st["n_points"]})
    d = fit.diagnostics
    if d is not None and getattr(d, "exact", False):
        rows["residuals"] = "exact fit (round-off level; diagnostics skipped)"
    elif d is not None:
        rows["residuals"] = ("SYSTEMATIC misfit" if d.systematic else "noise-like") + \
            f" (runs p = {d.runs_p:.2g}, lag-1 r = {d.lag1_autocorrelation:+.2f})"
    conv = result.get("data", {}).get("conversions") or []
    if conv:
        rows["data_units"] = "; ".join(f"{c['column']} → {c['to']} (× {c['factor']:g})" for c in conv)
    notes = result.get("data", {}).get("notes") or []
    if notes:
        rows["data_notes"] = "; ".join(notes)
    print_table(rows)
    for f in [fit] + ([requested] if requested is not None and requested is not fit else []):
        for w in f.warnings:
            print(f"warning: {f.law} + {f.profile_name} fit: {w}")
    if selection is not None:
        print("ranking (AIC, best first):")
        q = "χ²_red" if fit.statistics.get("weighted") is not False else "RSS/dof [pJ²]"
        for r in selection.table():
            print(f"  {r['rank']}. {r['model']:<13} {r['profile']:<15} AIC {r['aic']:10.2f}  ΔAIC {r['delta_aic']:8.2f}  "
                  f"{q} {r['chi2_red']:.3g}")
        for e in selection.excluded:
            print(f"  excluded: {e['model']}: {e['reason']}")


def _write_outputs(spec, opts, data_file, curve, fit, selection, decay, versions, job=None, geometry=None,
                   fig_kw=None) -> list:
    """Build every output in memory first (``job``: the figures, being drawn meanwhile), then
    publish the folder as a whole."""
    from .. import presets
    from ..fit.outputs import fit_columns, fit_document, headline, write_fit_outputs
    from ..io.outdir import staged_dir

    if job is None and not spec.output.no_plot:
        job = FigureProcess(inline=True).submit("optocell.fit.outputs:fit_figures", fit, curve, selection,
                                                **(fig_kw or {}))

    from ..io.provenance import run_record

    settings = {
        **run_record(),
        "lp_um": opts.lp_um, "lp_stderr_um": opts.lp_stderr_um, "lp_source": opts.lp_source,
        "pattern": opts.pattern, "area_um2": opts.area_um2, "motor": opts.motor,
        "mesh_size_um": opts.mesh_size_um, "simulation_dt_max_s": opts.dt_max_s,
        "model_options": dict(opts.system), "baseline_drift_model": opts.drift,
        "pulse_onsets_s": None if opts.pulse_onsets_s is None else list(opts.pulse_onsets_s),
        "read_options": dict(opts.read),
        "preset": spec.preset, "preset_values": presets.get(spec.preset) if spec.preset else None,
    }
    settings.update(geometry or {})  # what the fitted system is, not the option defaults
    doc = fit_document(fit, curve, settings, selection=selection, decay=decay, versions=versions)
    doc["data"]["file"] = str(data_file)
    hd = doc["fit"]
    for k in ("statistics", "warnings", "baseline_drift", "residual_diagnostics"):  # as --json prints them
        doc.setdefault(k, hd.get(k))
    head, _ = headline(fit, selection)
    cols = fit_columns(curve, head)
    pngs = {} if job is None else job.result()
    out = Path(spec.output.out)
    with staged_dir(out, "fit") as tmp:  # published as a whole: no stale selection.* or fit.png
        written = write_fit_outputs(tmp, doc, cols, pngs, selection)
    return [out / Path(w).name for w in written]


def _figure_kw(spec, data_file, geometry: dict, opts) -> dict:
    """What fit.png names (data file, pattern, l_p) and its time axis."""
    from ..fit.outputs import figure_context

    return {"context": figure_context(Path(str(data_file)).name, geometry, opts.lp_um, opts.lp_source),
            "time_axis": spec.output.time_axis or "s"}


def _geometry(trace, opts) -> dict:
    """The fitted system's geometry as the results record it (:func:`optocell.io.provenance.
    geometry_record`: its own pattern name, a file's name and sha256, size, arm width, ...,
    cell and adhesive areas, motor and PA orientation), the same in fit.json and ``--json``."""
    from ..io.provenance import geometry_record

    values = {k: v for k, v in dict(opts.pattern_options or ()).items() if not k.endswith("_sha256")}
    values.update({"pattern": opts.pattern, "area": opts.area_um2, "motor": opts.motor, "pa_motor": opts.pa_motor})
    d = trace.system.describe()
    return {**geometry_record(trace.system, values), "motor_tensor": d["motor_tensor"],
            "pa_motor_tensor": d["pa_motor_tensor"]}
