"""Parameter sweeps: a grid or a list of simulation parameter sets → one table.

Config (TOML)::

    [sweep]
    mode = "grid"                 # every combination of [sweep.parameters]
    [sweep.parameters]
    area = [500, 1000, 1500]
    lp = [2, 4]
    [base]                        # fixed options of every run
    pattern = "disc"
    sigma_back = 3.91
    motor = "isotropic"
    profile = "none"              # static sweep

or ``mode = "list"`` with one ``[[runs]]`` table per run (each merged over ``[base]``).

Options: every option of ``optocell simulate`` (the rows of
:data:`optocell.specs.table.OPTIONS` marked ``runs``, with their defaults), under its short name (``area``,
``lp``, ``sigma_back``, ``sigma0``, ``t_act``, ``mesh_size``, ``bond_spacing``, ...) or its
config key with the unit (``area_um2``, ``lp_um``, ``sigma_back_kPa``, ``sigma0_kPa``,
``d_um``, ...), plus ``preset`` (``optocell.presets``). Resolution: defaults < preset <
``[base]`` < the run's own values. A run that sets ``pattern`` but not ``motor`` uses that
pattern's default motor. Not available in sweeps: ``fields``, ``fields_every``.

Each run builds its system with :func:`optocell.specs.assemble.build_run` (cached per worker:
runs that share the geometry reuse mesh and assembly, runs that share the model reuse the
factorizations) exactly as ``optocell simulate`` does, and is summarised with
:func:`optocell.timecourse.summarize`. Static runs (profile ``none`` with an elastic or
Kelvin-Voigt layer) use :func:`optocell.static.solve_static`. For discs, the normalised FE
baseline (ζ_FE = 2 Y_s U_s / (π (σ h_c)²), β_FE = F_tot / (2π σ h_c l_p)) and the closed
forms of :mod:`optocell.analytic` (isotropic disc, Eqs. 11-14) are added.

The whole config is validated before anything runs or is written: an unknown key or a bad
value raises one :class:`~optocell.errors.InputError` naming the key (``base.area``,
``sweep.parameters.lp[1]``, ``runs[2].sigma0``) or the run.
"""

from __future__ import annotations

import itertools
import logging
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping, Optional

from ..errors import InputError

log = logging.getLogger(__name__)

MAX_RUNS = 100_000

#: summary columns of sweep.csv (after ``run``, ``status``, ``reason``, ``label`` and the inputs)
SUMMARY_COLUMNS = ("baseline_strain_energy_pJ", "peak_strain_energy_pJ", "peak_time_s", "relative_increase",
                   "baseline_total_force_nN", "peak_total_force_nN", "half_return_time_s", "final_strain_energy_pJ",
                   "sigma_max_kPa")
DERIVED_COLUMNS = ("lp_effective_um", "radius_um", "r0_over_lp", "Y_nN_per_um3", "Y_s_nN_per_um3", "cell_area_um2",
                   "adhesive_area_um2", "n_dofs", "zeta_fe", "beta_fe", "analytic_baseline_strain_energy_pJ",
                   "analytic_baseline_total_force_nN", "backend_used", "run_time_s")


# --------------------------------------------------------------------------- option table
def _opt(name: str):
    """The sweep-run option called ``name`` (short name or unit-carrying key), or None."""
    from ..specs import table as T

    return T.lookup(name, "runs") if (name in T.BY_NAME or name in T.BY_KEY) else None


def option_names() -> list:
    """Every option a sweep table accepts (short names; keys with units are accepted too)."""
    from ..specs import table as T

    names = [o.name for o in T.options_for("runs")]
    return ["preset"] + [n for n in names if n != "preset"]


def _check_value(name: str, value, where: str):
    """One option value → its typed value, checked by its table row (errors named ``where``)."""
    from ..specs.check import relabel

    if isinstance(value, (list, dict)):
        raise InputError(f"{where}: expects {_type_word(_opt(name))}, got {value!r}")
    try:
        return _opt(name).check(value)
    except InputError as exc:
        raise InputError(relabel(str(exc), where)) from None


def _type_word(o) -> str:
    from ..specs.table import TYPES

    return TYPES[o.type]


class _Errors(list):
    """Collects InputErrors (``collect``) or raises the first one."""

    def __init__(self, collect: bool):
        super().__init__()
        self.collect = collect

    def add(self, exc: InputError) -> None:
        if not self.collect:
            raise exc
        self.extend(getattr(exc, "errors", [str(exc)]))

    def done(self) -> None:
        from ..errors import InputErrors

        if self:
            raise InputErrors(list(self)) if len(self) > 1 else InputError(self[0])


def _options_table(table, where: str, errors: _Errors) -> dict:
    """Check a table of options → ``{name: (value, location)}``."""
    if not isinstance(table, Mapping):
        raise InputError(f"{where}: expected a table of options")
    out = {}
    for k, v in table.items():
        o = _opt(k)
        if o is None:
            errors.add(InputError(f"{where}.{k}: unknown option; allowed: {', '.join(option_names())} "
                                  "(or their config keys with units, e.g. area_um2)"))
            continue
        if o.name in out:
            errors.add(InputError(f"{where}.{k}: given twice (also as {o.name})"))
            continue
        try:
            out[o.name] = (_check_value(k, v, f"{where}.{k}"), f"{where}.{k}")
        except InputError as exc:
            errors.add(exc)
    return out


def check_sweep_config(doc: Mapping, collect: bool = False) -> list:
    """Validate a sweep config (parsed TOML) and expand it → list of run dicts.

    Each run: ``{"run": i, "label": "...", "options": {name: value}, "inputs": {column: value}}``
    with every option resolved (defaults, preset) and every run's objects (pattern, model,
    motor, profile, PA region, protocol, mesh size) checked; the first problem raises one
    InputError naming the key (``collect``: every problem, as :class:`~optocell.errors.InputErrors`).
    """
    errors = _Errors(collect)
    sw = _sweep_table(doc)
    base = _options_table(doc.get("base", {}), "base", errors)
    combos = _grid_combos(doc, sw, base, errors) if sw["mode"] == "grid" else _list_combos(doc, sw, errors)
    if errors:  # bad values: resolving the runs would repeat them
        errors.done()
    out = []
    for i, (over, swept) in enumerate(combos):
        merged = dict(base)
        merged.update(over)
        label_keys = swept if swept is not None else list(over)
        label = ", ".join(f"{k}={_fmt(over[k][0])}" for k in label_keys if k in over) or "base"
        try:
            out.append(_resolve_run(i, merged, label))
        except InputError as exc:
            errors.add(exc)
    errors.done()
    return out


def _sweep_table(doc: Mapping) -> Mapping:
    """The checked ``[sweep]`` table (top-level keys, mode, name)."""
    for k in doc:
        if k not in ("sweep", "base", "runs"):
            raise InputError(f"{k}: unknown top-level key; allowed: [sweep], [base], [[runs]]")
    sw = doc.get("sweep")
    if not isinstance(sw, Mapping):
        raise InputError("sweep: missing [sweep] table (mode = \"grid\" or \"list\")")
    for k in sw:
        if k not in ("mode", "parameters", "name"):
            raise InputError(f"sweep.{k}: unknown key; allowed: mode, parameters, name")
    if sw.get("mode") not in ("grid", "list"):
        raise InputError(f"sweep.mode: must be \"grid\" or \"list\", got {sw.get('mode')!r}")
    if "name" in sw and not isinstance(sw["name"], str):
        raise InputError("sweep.name: expected a string")
    return sw


def _grid_combos(doc: Mapping, sw: Mapping, base: dict, errors: "_Errors") -> list:
    """Every combination of ``[sweep.parameters]`` → ``[({name: (value, location)}, swept names)]``."""
    if "runs" in doc:
        raise InputError("runs: [[runs]] tables need sweep.mode = \"list\"")
    params = sw.get("parameters")
    if not isinstance(params, Mapping) or not params:
        raise InputError("sweep.parameters: mode \"grid\" needs a table of parameter lists, e.g. area = [500, 1000]")
    axes = []
    for k, vals in params.items():
        o = _opt(k)
        where = f"sweep.parameters.{k}"
        if o is None:
            raise InputError(f"{where}: unknown option; allowed: {', '.join(option_names())}")
        if o.name in base:
            raise InputError(f"{where}: also fixed in [base]; give it in one place")
        if any(o.name == a[0] for a in axes):
            raise InputError(f"{where}: given twice")
        if not isinstance(vals, list) or not vals:
            raise InputError(f"{where}: expected a non-empty list of values, got {vals!r}")
        checked = []
        for i, v in enumerate(vals):
            try:
                checked.append((_check_value(k, v, f"{where}[{i}]"), f"{where}[{i}]"))
            except InputError as exc:
                errors.add(exc)
        axes.append((o.name, checked))
    n = math.prod(len(a[1]) for a in axes)
    if n > MAX_RUNS:
        raise InputError(f"sweep.parameters: {n} combinations; at most {MAX_RUNS} runs allowed")
    names = [a[0] for a in axes]
    return [(dict(zip(names, values)), names) for values in itertools.product(*[a[1] for a in axes])]


def _list_combos(doc: Mapping, sw: Mapping, errors: "_Errors") -> list:
    """The ``[[runs]]`` tables → ``[({name: (value, location)}, None)]``."""
    if "parameters" in sw:
        raise InputError("sweep.parameters: only for mode = \"grid\"; use [[runs]] tables with mode = \"list\"")
    runs = doc.get("runs")
    if not isinstance(runs, list) or not runs:
        raise InputError("runs: mode \"list\" needs one or more [[runs]] tables")
    if len(runs) > MAX_RUNS:
        raise InputError(f"runs: {len(runs)} runs; at most {MAX_RUNS} allowed")
    return [(_options_table(r, f"runs[{i}]", errors), None) for i, r in enumerate(runs)]


def _fmt(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def _build(v: dict):
    """Library objects of one run, exactly as ``optocell simulate`` builds them (no mesh)."""
    from ..specs.build import build_simulation

    return build_simulation(v)


def _resolve_run(i: int, given: dict, label: str) -> dict:
    """Defaults < preset < given options → one run; checks the objects it will build."""
    from ..specs import table as T
    from ..specs.spec import RunSpec

    where = {k: loc for k, (_, loc) in given.items()}
    run = RunSpec.resolve("runs", {k: v for k, (v, _) in given.items()})
    v = run.values()
    run_name = f"run {i} ({label})"

    def located(exc: InputError) -> InputError:
        msg = str(exc)
        fld, sep, rest = msg.partition(": ")
        o = T.lookup(fld) if sep else None
        if o is not None and o.name in where:
            return InputError(f"{where[o.name]}: {rest} ({run_name})")
        return InputError(f"{run_name}: {msg}")

    try:
        model, pattern, motor, profile, pa, protocol = _build(v)
        _check_mesh(v, model, pattern, pa)
    except InputError as exc:
        raise located(exc) from None
    opts = {o.name: v[o.name] for o in T.options_for("runs") if o.name != "preset"}
    return {"run": i, "label": label, "options": opts, "inputs": run.inputs()}


def _check_mesh(v: dict, model, pattern, pa) -> None:
    """The mesh checks of the run (:func:`optocell.mesh.plan_mesh`: size bound, memory), without
    meshing; the size bound is stated as the allowed range."""
    from ..mesh import plan_mesh

    try:
        plan_mesh(pattern, v["mesh_size"], pa, v["mesh_grading"], model.penetration_length)
    except InputError as exc:
        if not str(exc).startswith("mesh_size: must be at most") or v["mesh_size"] is None:
            raise
        R = math.sqrt(pattern.cell_area_um2 / math.pi)
        raise InputError(f"mesh_size: must lie in (0, {R / 2:.3g}] µm for this pattern (half the cell radius), "
                         f"got {v['mesh_size']:g}") from None


def load_sweep_config(path) -> list:
    """Read and validate a sweep TOML file → list of runs (see :func:`check_sweep_config`)."""
    from ..specs.config import read_toml

    return check_sweep_config(read_toml(path, "CONFIG"))


# --------------------------------------------------------------------------- one run (task)
def sweep_task(task: dict) -> dict:
    """Simulate one run (plain options in, plain summary dict out)."""
    import numpy as np

    from .. import analytic
    from ..activation import NoActivation
    from ..laws import FLUIDS
    from ..params import FJ_PER_PJ
    from ..specs.assemble import build_run
    from ..static import solve_static
    from ..timecourse import simulate, summarize

    t0 = time.perf_counter()
    v = task["options"]
    system, protocol = build_run(v)  # exactly as optocell simulate builds it
    model, pattern, profile = system.model, system.pattern, protocol.profile
    sb = float(v["sigma_back"])
    out = {}
    if isinstance(profile, NoActivation) and protocol.law not in FLUIDS:
        st = solve_static(system, sb)
        U, F = st.strain_energy_pJ, st.total_force_nN
        out.update({"baseline_strain_energy_pJ": U, "peak_strain_energy_pJ": U, "peak_time_s": None,
                    "relative_increase": 0.0 if U > 0 else None, "baseline_total_force_nN": F,
                    "peak_total_force_nN": F, "half_return_time_s": None, "final_strain_energy_pJ": U,
                    "sigma_max_kPa": 0.0, "backend_used": "static"})
    else:
        tc = simulate(system, protocol, backend=v.get("backend") or "auto")
        s = summarize(tc)
        out.update({k: s.get(k) for k in SUMMARY_COLUMNS})
        out["backend_used"] = s["backend"]
    cell, sub = model.cell, model.substrate
    lp = model.penetration_length
    R = math.sqrt(pattern.cell_area_um2 / math.pi)
    T = sb * cell.h_c
    out.update({"lp_effective_um": lp, "radius_um": R, "r0_over_lp": R / lp, "Y_nN_per_um3": model.Y,
                "Y_s_nN_per_um3": model.Y_s, "cell_area_um2": system.mesh.cell_area_um2,
                "adhesive_area_um2": system.mesh.adhesive_area_um2, "n_dofs": int(system.n_dofs)})
    # what was simulated where it differs from the inputs: a file's pattern, the area a size gives (issue 19)
    out[_USED["pattern"]] = pattern.name if pattern.name != v.get("pattern") else None
    a, opt = float(pattern.cell_area_um2), v.get("area")
    out[_USED["area_um2"]] = a if opt is None or abs(a - float(opt)) > 1e-9 * abs(float(opt)) else None
    if pattern.kind == "disc" and T > 0:
        Ub = out["baseline_strain_energy_pJ"]
        Fb = out["baseline_total_force_nN"]
        out["zeta_fe"] = 2.0 * model.Y_s * Ub * FJ_PER_PJ / (math.pi * T * T)
        out["beta_fe"] = Fb / (2.0 * math.pi * T * lp) if Fb is not None else None
        out["analytic_baseline_strain_energy_pJ"] = analytic.strain_energy_pJ(R, lp, sb, cell, sub)
        out["analytic_baseline_total_force_nN"] = analytic.total_force_nN(R, lp, sb, cell)
    out["run_time_s"] = time.perf_counter() - t0
    return {k: (float(x) if isinstance(x, np.floating) else x) for k, x in out.items()}


# --------------------------------------------------------------------------- the sweep
@dataclass
class SweepResult:
    out: Path
    rows: list
    swept: list
    wall_s: float
    engine: dict = field(default_factory=dict)
    written: list = field(default_factory=list)

    @property
    def runs_ok(self) -> int:
        return sum(r["status"] == "ok" for r in self.rows)

    @property
    def runs_failed(self) -> int:
        return sum(r["status"] != "ok" for r in self.rows)

    def summary(self) -> dict:
        return {"runs": len(self.rows), "runs_ok": self.runs_ok, "runs_failed": self.runs_failed,
                "out": str(self.out), "sweep_csv": str(self.out / "sweep.csv")}


def swept_inputs(runs: list) -> list:
    """Input columns that vary between the runs (in column order)."""
    if not runs:
        return []
    cols = [c for c in runs[0]["inputs"] if c != "preset"]
    out = []
    for c in cols:
        vals = {repr(r["inputs"][c]) for r in runs}
        if len(vals) > 1:
            out.append(c)
    return out


#: input columns of sweep.csv shown as simulated (the pattern's own name and cell area: a pattern
#: file's, or the area a --size gives), not as the option's default
_USED = {"pattern": "_pattern_used", "area_um2": "_area_used_um2"}


def sweep_columns(rows: list) -> dict:
    """sweep.csv as ``{column: values}``: run, status, reason, label, inputs, summary, derived."""
    if not rows:
        return {"run": []}
    input_cols = list(rows[0]["inputs"])
    names = ["run", "status", "reason", "label"] + input_cols + list(SUMMARY_COLUMNS) + list(DERIVED_COLUMNS)
    cols = {}
    for n in names:
        vals = [r[_USED[n]] if r.get(_USED.get(n)) is not None else r["inputs"].get(n) if n in r["inputs"]
                else r.get(n) for r in rows]
        text = any(isinstance(x, str) for x in vals)
        cols[n] = [("" if text else float("nan")) if x is None else (str(x).lower() if isinstance(x, bool) else x)
                   for x in vals]
    return cols


def run_sweep(config, out, engine=None, progress: Optional[Callable[[int, int], None]] = None,
              plot: bool = True, config_file=None) -> SweepResult:
    """Run a sweep (a TOML path, a parsed config dict, or a list of runs) into ``out``.

    Writes ``sweep.csv`` (one row per run), ``sweep.json`` (config and engine) and the plots
    ``sweep.png`` (baseline/peak energy and force against every swept input), ``sweep_fig1.png``
    (discs: normalised FE baseline on the analytic ζ(x), β(x) of Fig. 1) and ``sweep_area.png``
    (baseline and peak against the cell area, when the area is swept). Everything is validated
    before anything runs or is written; a run that fails at run time is recorded with its reason.
    ``config_file``: the file already loaded runs came from (recorded with its sha256).
    """
    from ..io.atomic import release_output
    from ..io.outdir import claim_output

    t_start = time.perf_counter()
    if isinstance(config, (str, Path)):
        runs = load_sweep_config(config)
        source = str(config)
    elif isinstance(config, Mapping):
        runs = check_sweep_config(config)
        source = None
    else:
        runs = list(config)
        source = None if config_file is None else str(config_file)
    out = Path(out)
    claim_output(out, "sweep")  # checked (writable, not someone else's) and locked before any run
    try:
        return _run_sweep(runs, source, out, engine, progress, plot, t_start)
    finally:
        release_output(out)


def _run_sweep(runs, source, out, engine, progress, plot, t_start) -> SweepResult:
    from .. import __version__
    from ..io.atomic import write_bytes
    from ..io.jsoncsv import write_csv, write_json
    from ..io.outdir import staged_dir
    from ..io.provenance import file_sha256, run_record
    from .engine import SerialEngine, TaskError, run_tasks

    engine = engine or SerialEngine()
    tasks = [{"options": r["options"]} for r in runs]
    rows = [None] * len(runs)
    done = [0]
    if progress is not None and runs:
        progress(0, len(runs))  # the bar from the start

    def on_result(i, res):
        base = {"run": runs[i]["run"], "label": runs[i]["label"], "inputs": runs[i]["inputs"]}
        if isinstance(res, TaskError):
            log.warning("run %d (%s) failed: %s", i, runs[i]["label"], res.reason)
            rows[i] = {**base, "status": "failed", "reason": res.reason}
        else:
            rows[i] = {**base, "status": "ok", "reason": "", **res}
        done[0] += 1
        if progress is not None:
            progress(done[0], len(runs))

    log.info("sweep: %d run(s) on engine %s", len(runs), engine.name)
    try:
        run_tasks(sweep_task, tasks, engine, on_result=on_result)
    except RuntimeError as exc:  # tasks lost on a cluster: keep the finished runs, mark the others failed
        if all(r is None for r in rows):
            raise
        log.error("%s", exc)
        for i, r in enumerate(rows):
            if r is None:
                rows[i] = {"run": runs[i]["run"], "label": runs[i]["label"], "inputs": runs[i]["inputs"],
                           "status": "failed", "reason": f"lost on the cluster: {exc}"}
    swept = swept_inputs(runs)
    res = SweepResult(out, rows, swept, 0.0, engine.describe())
    figures = sweep_figures(rows, swept) if plot else {}
    with staged_dir(out, "sweep") as tmp:  # published as a whole: no plots of an earlier sweep survive
        written = [write_csv(tmp / "sweep.csv", sweep_columns(rows))]
        for name, data in figures.items():
            written.append(write_bytes(tmp / name, data))
        res.wall_s = time.perf_counter() - t_start
        written.append(write_json(tmp / "sweep.json", {
            "command": "sweep", **run_record(), "config": source,
            "config_sha256": file_sha256(source) if isinstance(source, str) and Path(source).is_file() else None,
            "swept": swept,
            "runs": [{k: r[k] for k in ("run", "label", "options")} for r in runs],
            "engine": res.engine, **res.summary(), "wall_s": res.wall_s, "optocell": __version__}))
    res.written = [out / Path(w).name for w in written]
    return res


def sweep_figures(rows: list, swept: list) -> dict:
    """``{file name: PNG bytes}`` of the figures that make this sweep readable."""
    from ..plot.batch import plot_sweep_fig1, plot_sweep_overview, plot_sweep_vs
    from ..plot.common import png_bytes

    flat = [{**r["inputs"], **{k: v for k, v in r.items() if k != "inputs"}} for r in rows if r["status"] == "ok"]
    figs = {}
    if not flat:
        return figs
    numeric = [c for c in swept if all(isinstance(r.get(c), (int, float)) and not isinstance(r.get(c), bool)
                                       for r in flat)]
    figs["sweep.png"] = png_bytes(plot_sweep_overview(flat, numeric or ["run"]))
    if any(r.get("pattern") == "disc" and r.get("zeta_fe") is not None for r in flat):
        figs["sweep_fig1.png"] = png_bytes(plot_sweep_fig1(flat))
    if "area_um2" in swept:
        others = [c for c in numeric if c != "area_um2"]
        figs["sweep_area.png"] = png_bytes(plot_sweep_vs(flat, "area_um2", ("baseline_strain_energy_pJ",
                                                                             "peak_strain_energy_pJ"),
                                                         group=others[0] if others else None,
                                                         ylabel="strain energy $U_s$ [pJ]"))
    return figs


__all__ = ["load_sweep_config", "check_sweep_config", "run_sweep", "sweep_task", "SweepResult", "sweep_columns",
           "swept_inputs", "option_names", "SUMMARY_COLUMNS"]
