"""One batch task: fit one cell (plain data in, plain result dict out; runs in a worker)."""

from __future__ import annotations

import math
import time

from ..errors import InputError
from .celldata import PA, CellData

__all__ = ["PARAMETERS", "STATISTICS", "cell_task", "GEOMETRY_COLUMNS", "finite_or_none", "failed_result"]

#: fitted parameters: the keys of ``optocell fit --json``
PARAMETERS = ("sigma_back_kPa", "sigma0_kPa", "sigma_max_kPa", "t_act_s", "t_rel_s", "tau_act_s", "tau_rel_s")
#: fit statistics in cells.csv
STATISTICS = ("rss", "reduced_chi2", "aic", "bic")


def cell_task(task: dict) -> dict:
    """Fit one cell. ``task``: ``{"cell": {...CellData fields}, "options": FitOptions.to_dict()}``.

    Returns the cell's result dict (status ``ok``) with the fitted ``curve`` (data and model at
    the data times) and, with ``select``, the cell's own ranking of every (law, profile)
    combination; raises on invalid data or a failed fit (the engine turns that into a failed
    record). Runs in a worker: plain data in and out.
    """
    from ..fit.data import curve_from_arrays
    from ..fit.run import fit_one
    from ..specs.assemble import FitProblem
    from ..specs.fitting import FitOptions

    t0 = time.perf_counter()
    c = task["cell"]
    o = task["options"]
    opts = FitOptions.from_dict(o)
    if c.get("data_error"):
        raise InputError(c["data_error"])
    pa = c.get("pa_time_s")
    if o["pa_time_s"] is not None:
        if pa is not None and abs(float(o["pa_time_s"]) - pa) > 1e-9 * max(1.0, abs(pa)):
            raise InputError(f"pa_time: {float(o['pa_time_s']):g} s contradicts the cell's {PA} column ({pa:g} s)")
        pa = o["pa_time_s"]
    if pa is None and opts.pulse_onsets_s:
        pa = opts.pulse_onsets_s[0]
    curve = curve_from_arrays(c["time_s"], c["strain_energy_pJ"], pa_time_s=0.0 if pa is None else pa,
                              source=c.get("source"), condition=c.get("condition"))
    done = fit_one(FitProblem.from_options(opts), curve, quiet=True)  # as optocell fit fits one curve
    res = _result(c, o, done.fit, curve)
    res.update(_geometry(done.trace, opts))  # what was fitted: the system's pattern and areas
    if done.selection is not None:
        sel = done.selection
        res["ranking"] = [{**r, "aic": finite_or_none(r["aic"])} for r in sel.ranking()]
        res["aic_winner"] = f"{sel.best.law} + {sel.best.profile_name}"
    res["fit_time_s"] = time.perf_counter() - t0
    return res


def _result(c: dict, o: dict, fit, curve) -> dict:
    con = fit.contract()
    st = fit.statistics
    res = {"cell_id": c["cell_id"], "condition": c["condition"], "status": "ok", "reason": ""}
    for k in PARAMETERS:
        res[k] = con[k]
    for k in PARAMETERS:
        res[f"{k}_stderr"] = con["stderr"][k]
    res.update({"rss": finite_or_none(st["rss"]), "reduced_chi2": finite_or_none(st["chi2_red"]),
                "aic": finite_or_none(st["aic"]), "bic": finite_or_none(st["bic"]), "n_points": int(st["n_points"]),
                "n_params": int(st["n_params"])})
    d = fit.drift
    res.update({"model": fit.law, "profile": fit.profile_name, "pattern": o["pattern"], "area_um2": o["area_um2"],
                "lp_um": o["lp_um"], "lp_source": o["lp_source"], "motor": o["motor"], "pa_time_s": curve.pa_time_s,
                "drift_pJ_per_s": None if d is None else finite_or_none(d.slope_pJ_per_s),
                "drift_stderr_pJ_per_s": None if d is None else finite_or_none(d.stderr_pJ_per_s),
                "residuals_systematic": bool(fit.diagnostics.systematic) if fit.diagnostics else None,
                "warnings": list(fit.warnings), "optimizer_success": bool(fit.success),
                "dropped_rows": int(curve.dropped_rows),
                "curve": {"time_s": [float(x) for x in curve.time_s],
                          "strain_energy_pJ": [float(x) for x in curve.strain_energy_pJ],
                          "model_strain_energy_pJ": [float(x) for x in fit.model_pJ]}})
    return res


#: geometry columns of cells.csv (from the fitted system, :func:`optocell.io.provenance.geometry_record`)
GEOMETRY_COLUMNS = ("pattern", "area_um2", "adhesive_area_um2", "size_um", "arm_width_um", "pa_motor",
                    "pattern_file_sha256")


def _geometry(trace, opts) -> dict:
    from ..io.provenance import geometry_record

    values = {k: v for k, v in dict(opts.pattern_options or ()).items() if not k.endswith("_sha256")}
    values.update({"pattern": opts.pattern, "area": opts.area_um2, "motor": opts.motor, "pa_motor": opts.pa_motor})
    rec = geometry_record(trace.system, values)
    return {k: rec.get(k) for k in GEOMETRY_COLUMNS}


def finite_or_none(v):
    """``float(v)``, or None for None, NaN and ±inf."""
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def failed_result(cell: CellData, reason: str) -> dict:
    res = {"cell_id": cell.cell_id, "condition": cell.condition, "status": "failed", "reason": reason}
    for k in PARAMETERS:
        res[k] = None
        res[f"{k}_stderr"] = None
    for k in STATISTICS:
        res[k] = None
    res["warnings"] = []
    return res
