"""Options of the model and of a simulation: one table for CLI flags, TOML configs and sweeps.

Every option has a flag (``--sigma-back``), a config key that carries its unit
(``sigma_back_kPa`` in the ``[simulate]`` table), a type and a default. Resolution order:
built-in defaults < ``--preset`` < config file < flags given on the command line.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Optional

from ..errors import InputError


@dataclass(frozen=True)
class Opt:
    dest: str
    flag: str
    key: str  # TOML key (with unit)
    type: Callable
    default: Any
    help: str
    commands: tuple = ("static", "simulate")
    choices: Optional[tuple] = None


def _lp(text):
    if isinstance(text, str) and text.strip().lower() == "series":
        return "series"
    return float(text)


def _motor(text):
    return str(text)


OPTIONS = [
    # geometry
    Opt("pattern", "--pattern", "pattern", str, "disc", "micropattern: disc, donut or hazard", choices=("disc", "donut", "hazard")),
    Opt("area", "--area", "area_um2", float, 1000.0, "projected cell area [µm²]"),
    Opt("inner_radius", "--inner-radius", "inner_radius_um", float, None, "donut inner radius [µm] (default R - 5 µm)"),
    Opt("arm_width", "--arm-width", "arm_width_um", float, 5.0, "hazard arm width w [µm] (Eq. 28)"),
    Opt("hazard_outline", "--hazard-outline", "hazard_outline", str, "disc", "hazard cell outline: disc (paper) or hull", choices=("disc", "hull")),
    Opt("pattern_image", "--pattern-image", "pattern_image", str, None, "binary mask image of the adhesive region (overrides --pattern)"),
    Opt("outline_image", "--outline-image", "outline_image", str, None, "binary mask of the cell outline (default: convex hull of the pattern)"),
    Opt("pixel_size", "--pixel-size", "pixel_size_um", float, None, "pixel size of the images [µm]"),
    Opt("actin", "--actin", "actin_image", str, None, "actin image: motor tensor σ·S(x) n⊗n from its orientation field"),
    Opt("mesh_size", "--mesh-size", "mesh_size_um", float, None, "element size at boundaries and interfaces [µm] (default 1)"),
    Opt("mesh_grading", "--mesh-grading", "mesh_grading", float, None, "interior / boundary element size ratio (default 3; 1 = uniform)"),
    # mechanics
    Opt("lp", "--lp", "lp_um", _lp, 4.0, "force penetration length l_p [µm], or 'series' for Y from 1/Y = 1/Y_s + 1/Y_a"),
    Opt("sigma_back", "--sigma-back", "sigma_back_kPa", float, 4.0, "background motor stress σ_back [kPa] (tension = σ × h_c)"),
    Opt("motor", "--motor", "motor", _motor, "default", "motor orientation: isotropic, x, y, an angle in degrees, or default"),
    Opt("E_c", "--E-c", "E_c_kPa", float, 10.0, "cell Young's modulus [kPa]"),
    Opt("eta_c", "--eta-c", "eta_c_kPa_s", float, 100.0, "cell viscosity [kPa·s]"),
    Opt("nu_c", "--nu-c", "nu_c", float, 0.5, "cell Poisson ratio"),
    Opt("h_c", "--h-c", "h_c_um", float, 1.0, "contractile layer thickness [µm]"),
    Opt("E_s", "--E-s", "E_s_kPa", float, 4.47, "substrate Young's modulus [kPa]"),
    Opt("nu_s", "--nu-s", "nu_s", float, 0.5, "substrate Poisson ratio"),
    Opt("h_s", "--h-s", "h_s_um", float, 50.0, "substrate thickness [µm]"),
    Opt("L_c", "--L-c", "L_c_um", float, 50.0, "lateral cell size in h_eff, Eq. 8 [µm]"),
    Opt("k_a", "--k-a", "k_a_nN_per_um", float, 2.5, "adhesion bond stiffness [nN/µm]"),
    Opt("bond_spacing", "--bond-spacing", "d_um", float, 1.0, "adhesion bond spacing d [µm]"),
    # time course
    Opt("model", "--model", "model", str, "kelvin-voigt", "constitutive law", ("simulate",), ("kelvin-voigt", "elastic", "maxwell", "viscous")),
    Opt("profile", "--profile", "profile", str, "double-sigmoid", "PA stress profile", ("simulate",), ("rectangular", "exponential", "double-sigmoid", "none")),
    Opt("sigma0", "--sigma0", "sigma0_kPa", float, 1.8, "peak PA stress σ0 [kPa]", ("simulate",)),
    Opt("t_act", "--t-act", "t_act_s", float, 79.0, "activation: duration (rectangular, exponential) or sigmoid centre [s]", ("simulate",)),
    Opt("t_rel", "--t-rel", "t_rel_s", float, 416.0, "relaxing sigmoid centre [s] (double sigmoid)", ("simulate",)),
    Opt("tau_act", "--tau-act", "tau_act_s", float, 33.0, "activation time constant / sigmoid width [s]", ("simulate",)),
    Opt("tau_rel", "--tau-rel", "tau_rel_s", float, 60.0, "relaxation time constant / sigmoid width [s]", ("simulate",)),
    Opt("t0", "--t0", "t0_s", float, 0.0, "PA onset [s]", ("simulate",)),
    Opt("pulse_onsets", "--pulse-onsets", "pulse_onsets_s", str, None, "several PA pulses: comma-separated onsets [s] of the same profile (stresses add)", ("simulate",)),
    Opt("pa_region", "--pa-region", "pa_region", str, None, "local PA: disc:CX,CY,R | half:ANGLE_DEG,OFFSET | polygon:FILE.csv (µm)", ("simulate",)),
    Opt("t_start", "--t-start", "t_start_s", float, -300.0, "first time [s] (relative to PA onset)", ("simulate",)),
    Opt("t_end", "--t-end", "t_end_s", float, 1000.0, "last time [s]", ("simulate",)),
    Opt("dt", "--dt", "dt_s", float, 1.0, "time step [s]", ("simulate",)),
    Opt("run_in", "--run-in", "run_in_s", float, None, "fluids: run-in from rest before t_start [s] (default 3 τ_c)", ("simulate",)),
    Opt("backend", "--backend", "backend", str, "auto", "auto (reduced model, verified), reduced, or full FE time stepping", ("simulate",), ("auto", "reduced", "full")),
    Opt("fields", "--fields", "fields", bool, False, "write displacement/traction/stress fields over time (XDMF)", ("simulate",)),
    Opt("fields_every", "--fields-every", "fields_every", int, 10, "with --fields: write every N-th step", ("simulate",)),
]

BY_DEST = {o.dest: o for o in OPTIONS}
BY_KEY = {o.key: o for o in OPTIONS}


def _type_word(o: Opt) -> str:
    if o.dest == "lp":
        return "a number [µm] or 'series'"
    return {float: "a number", int: "an integer", str: "a string"}.get(o.type, "a value")


def from_config(table: dict, command: str, source: str) -> dict:
    """Validate a config table (keys with units) → {dest: value}; unknown keys are errors."""
    out = {}
    for key, value in table.items():
        o = BY_KEY.get(key)
        if o is None or command not in o.commands:
            known = ", ".join(sorted(k.key for k in OPTIONS if command in k.commands))
            raise InputError(f"{source}: unknown key {key!r} (known keys: {known})")
        try:
            if o.type is bool:
                if not isinstance(value, bool):
                    raise ValueError
                v = value
            elif o.type is float and isinstance(value, bool):
                raise ValueError
            else:
                v = o.type(value)
        except (TypeError, ValueError):
            raise InputError(f"{source}: {key} expects {_type_word(o)}, got {value!r}") from None
        if o.choices and v not in o.choices:
            raise InputError(f"{source}: {key} must be one of {', '.join(o.choices)}, got {v!r}")
        if isinstance(v, float) and (v != v or abs(v) == float("inf")):
            raise InputError(f"{source}: {key} must be finite, got {value!r}")
        out[o.dest] = v
    return out


def resolve(args, command: str, preset: Optional[dict] = None, config: Optional[dict] = None) -> dict:
    """Merge defaults < preset < config < explicit flags into {dest: value}."""
    values = {o.dest: o.default for o in OPTIONS if command in o.commands}
    if preset:
        for k, v in preset.items():
            o = BY_KEY.get(k)
            if o is not None and command in o.commands:
                values[o.dest] = v
    if config:
        values.update(config)
    for o in OPTIONS:
        if command in o.commands and getattr(args, o.dest, None) is not None:
            values[o.dest] = getattr(args, o.dest)
    return values


def template(command: str = "simulate") -> str:
    """An annotated TOML template with every option at its default."""
    lines = [
        "# optocell configuration (TOML). Units are part of every key.",
        "# Command-line flags override these values; --preset NAME sets paper values first.",
        "# Validate with: optocell validate-config FILE",
        "",
        f"[{command}]",
    ]
    for o in OPTIONS:
        if command not in o.commands:
            continue
        d = o.default
        if d is None:
            lines.append(f"# {o.key} =   # {o.help}")
            continue
        if isinstance(d, bool):
            val = "true" if d else "false"
        elif isinstance(d, str):
            val = f'"{d}"'
        else:
            val = repr(d)
        choices = f" ({' | '.join(o.choices)})" if o.choices else ""
        lines.append(f"{o.key} = {val}   # {o.help}{choices}")
    return "\n".join(lines) + "\n"


def read_toml(path, field: str) -> dict:
    """Parse a TOML file; a missing or malformed file is an :class:`InputError` naming ``field``."""
    import tomllib
    from pathlib import Path

    p = Path(path)
    if not p.is_file():
        raise InputError(f"{field}: file not found: {p}")
    try:
        return tomllib.loads(p.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{field}: not valid TOML in {p} ({str(exc).splitlines()[0]})") from None


def read_config(path: str, command: str) -> dict:
    """Read and validate a TOML config file for ``command`` → {dest: value} (+ 'preset')."""
    from pathlib import Path

    p = Path(path)
    data = read_toml(p, "config")
    tables = [k for k in data if isinstance(data[k], dict)]
    extra = [k for k in data if not isinstance(data[k], dict)]
    if extra:
        raise InputError(f"config: {path}: keys must be inside a [{command}] table, found top-level {extra[0]!r}")
    for t in tables:
        if t not in ("static", "simulate"):
            raise InputError(f"config: {path}: unknown table [{t}] (expected [static] or [simulate])")
    table = dict(data.get(command) or data.get("simulate") or data.get("static") or {})
    preset = table.pop("preset", None)
    out = from_config(table, command, f"config {p.name} [{command}]")
    if preset is not None:
        out["preset"] = str(preset)
    return out
