"""Parameter sweeps: a grid or a list of simulation parameter sets → one table (issue 7, part 2).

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

or ``mode = "list"`` with one ``[[runs]]`` table per run (each merged over ``[base]``).

Options (any key also accepted with its unit suffix, e.g. ``area_um2``, ``sigma0_kPa``):

==================  ==========================================================  ============
key                 meaning                                                     default
==================  ==========================================================  ============
preset              paper parameter set (``optocell.fit.presets``) for defaults  –
pattern             disc, donut, hazard                                         disc
area                pattern area [µm²]                                          1000
lp                  force penetration length l_p [µm]; "substrate": Y from      4
                    substrate and adhesion in series
motor               y, x, isotropic, default, hazard or an angle [deg]          pattern's
sigma_back          background motor stress [kPa]                               1
model               elastic, kelvin-voigt, maxwell, viscous                     kelvin-voigt
profile             none, rectangular, exponential, double-sigmoid              none
sigma0, t_act,      PA profile parameters [kPa, s] (Eqs. 32-34)                 –
t_rel, tau_act,
tau_rel, t0
t_start, t_end, dt  time grid [s]                                               -300, 1000, 1
mesh_size           FE mesh size [µm]                                           1
E_c, eta_c, nu_c,   cell (kPa, kPa·s, –, µm)                                    Table 1
h_c
E_s, nu_s, h_s,     substrate (kPa, –, µm, µm)                                  Table 1
L_c
k_a, d              adhesion (nN/µm, µm)                                        Table 1
inner_radius        donut inner radius [µm]                                     R - 5
arm_width           hazard arm width [µm]                                       5
==================  ==========================================================  ============

Each run builds its system with :func:`optocell.system.build_system` (cached per worker:
runs that share the geometry reuse mesh and assembly, runs that share the model reuse the
factorizations) and is summarised with :func:`optocell.timecourse.summarize`. Static runs
(profile ``none`` with an elastic or Kelvin-Voigt layer) use
:func:`optocell.static.solve_static`. For discs, the normalised FE baseline (ζ_FE, β_FE) and
the closed forms of :mod:`optocell.analytic` (isotropic disc, Eqs. 11-14) are added.

The whole config is validated before anything runs or is written: an unknown key or a bad
value raises one :class:`~optocell.errors.InputError` naming the key (``base.area``,
``sweep.parameters.lp``, ``runs[2].sigma0``) or the run.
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

#: option → (column name with unit, kind); kinds: "pos" > 0, "nonneg" ≥ 0, "finite", "poisson", or a str kind
OPTIONS = {
    "preset": ("preset", "preset"),
    "pattern": ("pattern", "pattern"),
    "area": ("area_um2", "pos"),
    "lp": ("lp_um", "lp"),
    "motor": ("motor", "motor"),
    "sigma_back": ("sigma_back_kPa", "nonneg"),
    "model": ("model", "model"),
    "profile": ("profile", "profile"),
    "sigma0": ("sigma0_kPa", "nonneg"),
    "t_act": ("t_act_s", "nonneg"),
    "t_rel": ("t_rel_s", "finite"),
    "tau_act": ("tau_act_s", "pos"),
    "tau_rel": ("tau_rel_s", "pos"),
    "t0": ("t0_s", "finite"),
    "t_start": ("t_start_s", "finite"),
    "t_end": ("t_end_s", "finite"),
    "dt": ("dt_s", "pos"),
    "mesh_size": ("mesh_size_um", "pos"),
    "E_c": ("E_c_kPa", "pos"),
    "eta_c": ("eta_c_kPa_s", "pos"),
    "nu_c": ("nu_c", "poisson"),
    "h_c": ("h_c_um", "pos"),
    "E_s": ("E_s_kPa", "pos"),
    "nu_s": ("nu_s", "poisson"),
    "h_s": ("h_s_um", "pos"),
    "L_c": ("L_c_um", "pos"),
    "k_a": ("k_a_nN_per_um", "pos"),
    "d": ("d_um", "pos"),
    "inner_radius": ("inner_radius_um", "pos"),
    "arm_width": ("arm_width_um", "pos"),
}
_ALIASES = {col: key for key, (col, _) in OPTIONS.items() if col != key}
_PROFILE_KEYS = ("sigma0", "t_act", "t_rel", "tau_act", "tau_rel")
_UNITS = {"pos": "a finite number > 0", "nonneg": "a finite number ≥ 0", "finite": "a finite number",
          "poisson": "a Poisson ratio in (-1, 0.5]"}
DEFAULTS = {"pattern": "disc", "area": 1000.0, "lp": 4.0, "sigma_back": 1.0, "model": "kelvin-voigt",
            "profile": "none", "t_start": -300.0, "t_end": 1000.0, "dt": 1.0, "t0": 0.0}

#: summary columns of sweep.csv (after ``run``, ``status``, ``reason`` and the inputs)
SUMMARY_COLUMNS = ("baseline_strain_energy_pJ", "peak_strain_energy_pJ", "peak_time_s", "relative_increase",
                   "baseline_total_force_nN", "peak_total_force_nN", "half_return_time_s", "final_strain_energy_pJ",
                   "sigma_max_kPa")
DERIVED_COLUMNS = ("radius_um", "r0_over_lp", "Y_nN_per_um3", "Y_s_nN_per_um3", "cell_area_um2",
                   "adhesive_area_um2", "n_dofs", "zeta_fe", "beta_fe", "analytic_baseline_strain_energy_pJ",
                   "analytic_baseline_total_force_nN", "backend", "run_time_s")


# --------------------------------------------------------------------------- validation
def _check_value(key: str, value, where: str):
    """One option value → canonical Python value; InputError ``"<where>: ..."``."""
    kind = OPTIONS[key][1]
    if kind in _UNITS:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(f"{where}: expected {_UNITS[kind]}, got {value!r}")
        v = float(value)
        ok = math.isfinite(v) and {"pos": v > 0, "nonneg": v >= 0, "finite": True,
                                   "poisson": -1.0 < v <= 0.5}[kind]
        if not ok:
            raise InputError(f"{where}: must be {_UNITS[kind]}, got {value!r}")
        return v
    if kind == "lp":
        if isinstance(value, str) and value.strip().lower() in ("substrate", "none"):
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
            raise InputError(f"{where}: expected l_p > 0 µm or \"substrate\", got {value!r}")
        return float(value)
    if kind == "pattern":
        if value not in ("disc", "donut", "hazard"):
            raise InputError(f"{where}: must be disc, donut or hazard, got {value!r}")
        return value
    if kind == "model":
        from ..laws import canonical_law

        try:
            return canonical_law(str(value)) if isinstance(value, str) else canonical_law(None)
        except Exception:
            raise InputError(f"{where}: must be elastic, kelvin-voigt, maxwell or viscous, got {value!r}") from None
    if kind == "profile":
        names = ("none", "rectangular", "exponential", "double-sigmoid")
        v = str(value).strip().lower().replace("_", "-") if isinstance(value, str) else value
        if v not in names:
            raise InputError(f"{where}: must be one of {', '.join(names)}, got {value!r}")
        return v
    if kind == "motor":
        if isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
            return float(value)
        if isinstance(value, str) and value.strip().lower() in ("y", "x", "isotropic", "default", "hazard"):
            return value.strip().lower()
        raise InputError(f"{where}: must be y, x, isotropic, default, hazard or an angle in degrees, got {value!r}")
    if kind == "preset":
        from ..fit import presets

        if not isinstance(value, str) or value.strip().lower() not in presets.PRESETS:
            raise InputError(f"{where}: unknown preset {value!r}; valid: {', '.join(presets.names())}")
        return value.strip().lower()
    raise AssertionError(kind)  # pragma: no cover


def _options_table(table, where: str) -> dict:
    """Check a table of options (keys and values) → ``{canonical key: (value, location)}``."""
    if not isinstance(table, Mapping):
        raise InputError(f"{where}: expected a table of options")
    out = {}
    for k, v in table.items():
        key = _ALIASES.get(k, k)
        if key not in OPTIONS:
            raise InputError(f"{where}.{k}: unknown option; allowed: {', '.join(OPTIONS)}")
        if key in out:
            raise InputError(f"{where}.{k}: given twice (also as {key})")
        out[key] = (_check_value(key, v, f"{where}.{k}"), f"{where}.{k}")
    return out


def check_sweep_config(doc: Mapping) -> list:
    """Validate a sweep config (parsed TOML) and expand it → list of run dicts.

    Each run: ``{"run": i, "label": "...", "options": {key: value}, "inputs": {column: value}}``
    with every option resolved (defaults, preset) and every run's objects (pattern, model,
    profile, protocol, mesh size) checked; the first problem raises one InputError.
    """
    allowed = ("sweep", "base", "runs")
    for k in doc:
        if k not in allowed:
            raise InputError(f"{k}: unknown top-level key; allowed: [sweep], [base], [[runs]]")
    sw = doc.get("sweep")
    if not isinstance(sw, Mapping):
        raise InputError("sweep: missing [sweep] table (mode = \"grid\" or \"list\")")
    for k in sw:
        if k not in ("mode", "parameters", "name"):
            raise InputError(f"sweep.{k}: unknown key; allowed: mode, parameters, name")
    mode = sw.get("mode")
    if mode not in ("grid", "list"):
        raise InputError(f"sweep.mode: must be \"grid\" or \"list\", got {mode!r}")
    if "name" in sw and not isinstance(sw["name"], str):
        raise InputError("sweep.name: expected a string")
    base = _options_table(doc.get("base", {}), "base")
    combos: list = []
    if mode == "grid":
        if "runs" in doc:
            raise InputError("runs: [[runs]] tables need sweep.mode = \"list\"")
        params = sw.get("parameters")
        if not isinstance(params, Mapping) or not params:
            raise InputError("sweep.parameters: mode \"grid\" needs a table of parameter lists, e.g. area = [500, 1000]")
        axes = []
        for k, vals in params.items():
            key = _ALIASES.get(k, k)
            where = f"sweep.parameters.{k}"
            if key not in OPTIONS:
                raise InputError(f"{where}: unknown option; allowed: {', '.join(OPTIONS)}")
            if key in base:
                raise InputError(f"{where}: also fixed in [base]; give it in one place")
            if any(key == a[0] for a in axes):
                raise InputError(f"{where}: given twice")
            if not isinstance(vals, list) or not vals:
                raise InputError(f"{where}: expected a non-empty list of values, got {vals!r}")
            axes.append((key, [(_check_value(key, v, f"{where}[{i}]"), f"{where}[{i}]") for i, v in enumerate(vals)]))
        n = math.prod(len(a[1]) for a in axes)
        if n > MAX_RUNS:
            raise InputError(f"sweep.parameters: {n} combinations; at most {MAX_RUNS} runs allowed")
        for values in itertools.product(*[a[1] for a in axes]):
            combos.append(({a[0]: v for a, v in zip(axes, values)}, [a[0] for a in axes]))
    else:
        if "parameters" in sw:
            raise InputError("sweep.parameters: only for mode = \"grid\"; use [[runs]] tables with mode = \"list\"")
        runs = doc.get("runs")
        if not isinstance(runs, list) or not runs:
            raise InputError("runs: mode \"list\" needs one or more [[runs]] tables")
        if len(runs) > MAX_RUNS:
            raise InputError(f"runs: {len(runs)} runs; at most {MAX_RUNS} allowed")
        for i, r in enumerate(runs):
            combos.append((_options_table(r, f"runs[{i}]"), None))
    out = []
    for i, (over, swept) in enumerate(combos):
        merged = dict(base)
        merged.update(over)
        label_keys = swept if swept is not None else list(over)
        label = ", ".join(f"{k}={_fmt(over[k][0])}" for k in label_keys if k in over) or "base"
        out.append(_resolve_run(i, merged, label))
    return out


def _fmt(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def _resolve_run(i: int, given: dict, label: str) -> dict:
    """Defaults + preset + given options → one run; checks the objects it will build."""
    from ..activation import make_profile
    from ..fit import presets
    from ..params import Adhesion, Cell, Model, Substrate
    from ..patterns import make_pattern
    from ..timecourse import Protocol

    vals = {k: v for k, (v, _) in given.items()}
    where = {k: loc for k, (_, loc) in given.items()}
    opts = dict(DEFAULTS)
    if "preset" in vals:
        p = presets.get(vals["preset"])
        opts.update({"pattern": p["pattern"], "area": p["area_um2"], "lp": p["lp_um"], "sigma_back": p["sigma_back_kPa"],
                     "motor": p["motor"], "model": p["model"], "profile": p["profile"], "t0": p["t0_s"]})
        opts.update({k: p[f"{k}_{'kPa' if k == 'sigma0' else 's'}"] for k in _PROFILE_KEYS})
    opts.update(vals)
    if "pattern" in vals and "motor" not in vals:
        opts.pop("motor", None)  # a run that sets the pattern gets that pattern's default motor
    if "motor" not in opts:
        opts["motor"] = "default"
    run_name = f"run {i} ({label})"

    def fail(exc: InputError, keys=()):
        msg = str(exc)
        field, _, rest = msg.partition(": ")
        for k in keys:
            if k in where:
                return InputError(f"{where[k]}: {rest or msg} ({run_name})")
        return InputError(f"{run_name}: {msg}")

    # pattern and mesh size
    kw = {}
    if opts["pattern"] == "donut" and "inner_radius" in opts:
        kw["inner_radius_um"] = opts["inner_radius"]
    if opts["pattern"] == "hazard" and "arm_width" in opts:
        kw["arm_width_um"] = opts["arm_width"]
    try:
        pat = make_pattern(opts["pattern"], opts["area"], **kw)
    except InputError as exc:
        raise fail(exc, ("inner_radius", "arm_width", "area", "pattern")) from None
    R = math.sqrt(pat.cell_area_um2 / math.pi)
    h = opts.get("mesh_size", 1.0)
    if h > R / 2 or h < R / 2000:
        raise fail(InputError(f"mesh_size: must lie in [{R / 2000:.3g}, {R / 2:.3g}] µm for this pattern, got {h:g}"),
                   ("mesh_size", "area"))
    try:
        from ..motor import motor_field

        motor_field(opts["motor"], pat)
    except InputError as exc:
        raise fail(exc, ("motor", "pattern")) from None
    # model
    try:
        cell = Cell(**{k: opts[k] for k in ("E_c", "eta_c", "nu_c", "h_c") if k in opts})
        sub = Substrate(**{k: opts[k] for k in ("E_s", "nu_s", "h_s", "L_c") if k in opts})
        adh = Adhesion(**{k: opts[k] for k in ("k_a", "d") if k in opts})
        model = Model(cell, sub, adh, opts["lp"])
    except InputError as exc:
        raise fail(exc, (str(exc).split(":")[0],)) from None
    # profile and protocol
    prof_params = {}
    if opts["profile"] != "none":
        from ..activation import param_names

        for pn in param_names(opts["profile"]):
            key = pn.rsplit("_", 1)[0]
            if key not in opts:
                raise InputError(f"{run_name}: {key}: required by the {opts['profile']} profile "
                                 f"({', '.join(n.rsplit('_', 1)[0] for n in param_names(opts['profile']))})")
            prof_params[pn] = opts[key]
        try:
            make_profile(opts["profile"], t0_s=opts["t0"], **prof_params)
        except InputError as exc:
            key = str(exc).split(":")[0].rsplit("_", 1)[0]
            raise fail(exc, (key,)) from None
    try:
        Protocol(opts["sigma_back"], law=opts["model"], t_start_s=opts["t_start"], t_end_s=opts["t_end"], dt_s=opts["dt"])
    except InputError as exc:
        key = {"t_end": "t_end", "t_start": "t_start", "dt": "dt"}.get(str(exc).split(":")[0], "t_end")
        raise fail(exc, (key, "dt")) from None
    inputs = {"pattern": opts["pattern"], "area_um2": float(opts["area"]),
              "lp_um": model.penetration_length, "lp_given": opts["lp"] is not None, "motor": opts["motor"],
              "sigma_back_kPa": float(opts["sigma_back"]), "model": opts["model"], "profile": opts["profile"]}
    for k in _PROFILE_KEYS:
        col = OPTIONS[k][0]
        inputs[col] = prof_params.get(col, float("nan"))
    inputs.update({"t0_s": float(opts["t0"]), "t_start_s": float(opts["t_start"]), "t_end_s": float(opts["t_end"]),
                   "dt_s": float(opts["dt"]), "mesh_size_um": float(h),
                   "E_c_kPa": cell.E_c, "eta_c_kPa_s": cell.eta_c, "nu_c": cell.nu_c, "h_c_um": cell.h_c,
                   "E_s_kPa": sub.E_s, "nu_s": sub.nu_s, "h_s_um": sub.h_s, "L_c_um": sub.L_c,
                   "k_a_nN_per_um": adh.k_a, "d_um": adh.d,
                   "inner_radius_um": pat.param("inner_radius_um", float("nan")),
                   "arm_width_um": pat.param("arm_width_um", float("nan")),
                   "preset": opts.get("preset", "")})
    task_opts = {k: opts[k] for k in opts}
    task_opts["mesh_size"] = h
    return {"run": i, "label": label, "options": task_opts, "inputs": inputs}


def load_sweep_config(path) -> list:
    """Read and validate a sweep TOML file → list of runs (see :func:`check_sweep_config`)."""
    import tomllib

    p = Path(path)
    if not p.is_file():
        raise InputError(f"CONFIG: file not found: {p}")
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"CONFIG: not valid TOML ({str(exc).splitlines()[0]})") from None
    return check_sweep_config(doc)


# --------------------------------------------------------------------------- one run (task)
def sweep_task(task: dict) -> dict:
    """Simulate one run (plain options in, plain summary dict out)."""
    import numpy as np

    from .. import analytic
    from ..activation import make_profile, param_names
    from ..motor import motor_field
    from ..params import FJ_PER_PJ, Adhesion, Cell, Model, Substrate
    from ..patterns import make_pattern
    from ..static import solve_static
    from ..system import build_system
    from ..timecourse import Protocol, simulate, summarize

    t0 = time.perf_counter()
    o = task["options"]
    kw = {}
    if o["pattern"] == "donut" and "inner_radius" in o:
        kw["inner_radius_um"] = o["inner_radius"]
    if o["pattern"] == "hazard" and "arm_width" in o:
        kw["arm_width_um"] = o["arm_width"]
    pat = make_pattern(o["pattern"], o["area"], **kw)
    cell = Cell(**{k: o[k] for k in ("E_c", "eta_c", "nu_c", "h_c") if k in o})
    sub = Substrate(**{k: o[k] for k in ("E_s", "nu_s", "h_s", "L_c") if k in o})
    adh = Adhesion(**{k: o[k] for k in ("k_a", "d") if k in o})
    model = Model(cell, sub, adh, o["lp"])
    system = build_system(pat, model, motor_field(o["motor"], pat), mesh_size_um=o["mesh_size"])
    sb = float(o["sigma_back"])
    out = {}
    if o["profile"] == "none" and o["model"] in ("elastic", "kelvin-voigt"):
        st = solve_static(system, sb)
        out.update({"baseline_strain_energy_pJ": st.strain_energy_pJ, "peak_strain_energy_pJ": st.strain_energy_pJ,
                    "peak_time_s": float("nan"), "relative_increase": 0.0 if st.strain_energy_pJ > 0 else None,
                    "baseline_total_force_nN": st.total_force_nN, "peak_total_force_nN": st.total_force_nN,
                    "half_return_time_s": None, "final_strain_energy_pJ": st.strain_energy_pJ,
                    "sigma_max_kPa": 0.0, "backend": "static"})
    else:
        if o["profile"] == "none":
            prof = make_profile("none")
        else:
            prof = make_profile(o["profile"], t0_s=o["t0"],
                                **{pn: o[pn.rsplit("_", 1)[0]] for pn in param_names(o["profile"])})
        tc = simulate(system, Protocol(sb, prof, o["model"], o["t_start"], o["t_end"], o["dt"]))
        s = summarize(tc)
        out.update({k: s.get(k) for k in SUMMARY_COLUMNS})
        out["backend"] = s["backend"]
    lp = model.penetration_length
    R = math.sqrt(pat.cell_area_um2 / math.pi)
    T = sb * cell.h_c
    out.update({"radius_um": R, "r0_over_lp": R / lp, "Y_nN_per_um3": model.Y, "Y_s_nN_per_um3": model.Y_s,
                "cell_area_um2": system.mesh.cell_area_um2, "adhesive_area_um2": system.mesh.adhesive_area_um2,
                "n_dofs": int(system.n_dofs)})
    if o["pattern"] == "disc" and T > 0:
        Ub = out["baseline_strain_energy_pJ"]
        Fb = out["baseline_total_force_nN"]
        out["zeta_fe"] = 2.0 * model.Y_s * Ub * FJ_PER_PJ / (math.pi * T * T)
        out["beta_fe"] = Fb / (2.0 * math.pi * T * lp) if Fb is not None else None
        out["analytic_baseline_strain_energy_pJ"] = analytic.strain_energy_pJ(R, lp, sb, cell, sub)
        out["analytic_baseline_total_force_nN"] = analytic.total_force_nN(R, lp, sb, cell)
    out["run_time_s"] = time.perf_counter() - t0
    return {k: (float(v) if isinstance(v, (np.floating,)) else v) for k, v in out.items()}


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
    cols = [c for c in runs[0]["inputs"] if c not in ("lp_given", "preset")]
    out = []
    for c in cols:
        vals = {repr(r["inputs"][c]) for r in runs}
        if len(vals) > 1:
            out.append(c)
    return out


def sweep_columns(rows: list) -> dict:
    """sweep.csv as ``{column: values}``: run, status, reason, label, inputs, summary, derived."""
    if not rows:
        return {"run": []}
    input_cols = list(rows[0]["inputs"])
    names = ["run", "status", "reason", "label"] + input_cols + list(SUMMARY_COLUMNS) + list(DERIVED_COLUMNS)
    text = {"status", "reason", "label", "pattern", "motor", "model", "profile", "backend", "preset"}
    cols = {}
    for n in names:
        vals = []
        for r in rows:
            v = r["inputs"].get(n) if n in r["inputs"] else r.get(n)
            if isinstance(v, bool):
                v = str(v).lower()
            if v is None:
                v = "" if n in text else float("nan")
            vals.append(v)
        cols[n] = vals
    return cols


def run_sweep(config, out, engine=None, progress: Optional[Callable[[int, int], None]] = None,
              plot: bool = True) -> SweepResult:
    """Run a sweep (a TOML path, a parsed config dict, or a list of runs) into ``out``.

    Writes ``sweep.csv`` (one row per run), ``sweep.json`` (config and engine) and the plots
    ``sweep.png`` (baseline/peak energy and force against every swept input), ``sweep_fig1.png``
    (discs: normalised FE baseline on the analytic ζ(x), β(x) of Fig. 1) and ``sweep_area.png``
    (baseline and peak against the cell area, when the area is swept). Everything is validated
    before anything runs or is written; a run that fails at run time is recorded with its reason.
    """
    from .. import __version__
    from ..io.atomic import atomic_path, write_csv, write_json
    from .engine import SerialEngine, TaskError, run_tasks

    t_start = time.perf_counter()
    if isinstance(config, (str, Path)):
        runs = load_sweep_config(config)
        source = str(config)
    elif isinstance(config, Mapping):
        runs = check_sweep_config(config)
        source = None
    else:
        runs = list(config)
        source = None
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out: {str(out)!r} exists and is not a folder")
    engine = engine or SerialEngine()
    tasks = [{"options": r["options"]} for r in runs]
    rows = [None] * len(runs)
    done = [0]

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
    run_tasks(sweep_task, tasks, engine, on_result=on_result)
    swept = swept_inputs(runs)
    res = SweepResult(out, rows, swept, 0.0, engine.describe())
    out.mkdir(parents=True, exist_ok=True)
    res.written.append(write_csv(out / "sweep.csv", sweep_columns(rows)))
    if plot:
        for name, data in sweep_figures(rows, swept).items():
            with atomic_path(out / name) as tmp:
                tmp.write_bytes(data)
            res.written.append(out / name)
    res.wall_s = time.perf_counter() - t_start
    res.written.append(write_json(out / "sweep.json", {
        "command": "sweep", "config": source, "swept": swept, "runs": [{k: r[k] for k in ("run", "label", "options")}
                                                                       for r in runs],
        "engine": res.engine, **res.summary(), "wall_s": res.wall_s, "optocell": __version__}))
    return res


def sweep_figures(rows: list, swept: list) -> dict:
    """``{file name: PNG bytes}`` of the figures that make this sweep readable."""
    from ..plot.batch import plot_sweep_fig1, plot_sweep_overview, plot_sweep_vs, png_bytes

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
           "swept_inputs", "OPTIONS", "SUMMARY_COLUMNS"]
