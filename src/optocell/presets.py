"""Paper parameter sets (supplement Tables 2, 3 and 4) as named presets.

``names()`` lists them, ``get(name)`` returns a fresh dict with the keys

``pattern, area_um2, lp_um, sigma_back_kPa, motor, model, profile, sigma0_kPa, t_act_s,
t_rel_s, tau_act_s, tau_rel_s, source`` (+ ``sigma_max_kPa_printed``, ``pa_duration_ms``,
``t0_s``, ``assumptions``).

* ``disc500``, ``disc1000``, ``disc1500``, ``hazard``: l_p and σ_back from Table 2, the
  double-sigmoid PA parameters from Table 3 (100 ms PA).
* ``disc-pulse-{10,20,50,100,150,200}ms``, ``hazard-pulse-…ms``: PA parameters from Table 4
  ("long opto protocol"). Table 4 does not give a baseline, so l_p and σ_back are **assumed**
  from the Disc 1000 µm² / Hazard rows of Table 2, and the disc area is assumed to be
  1000 µm² (the pattern used to compare shapes, Fig. S1c).

Common to all: model ``kelvin-voigt`` (the one that fits, Section 7 / Fig. 4), profile
``double-sigmoid`` (Eq. 34), PA onset t0 = 0 s; motor ``y`` for discs (Eq. 30, stress fibres
along y) and ``default`` for the hazard (its region-wise tensors, Eq. 31). The hazard area is
1000 µm² (all shapes cover the same projected area, Fig. S1c). Times are measured from the PA
onset (``t_act_s``/``t_rel_s`` are the sigmoid centres).
"""

from __future__ import annotations

import copy

from .errors import InputError

__all__ = ["names", "get", "canonical_name", "default_motor", "PRESETS"]

_COMMON = {"model": "kelvin-voigt", "profile": "double-sigmoid", "t0_s": 0.0}

# Table 2: baseline fits (l_p [µm], σ_back [kPa])
_TABLE2 = {
    "disc500": ("disc", 500.0, 2.65, 2.23, "Disc 500 µm²"),
    "disc1000": ("disc", 1000.0, 3.75, 3.91, "Disc 1000 µm²"),
    "disc1500": ("disc", 1500.0, 4.62, 5.30, "Disc 1500 µm²"),
    "hazard": ("hazard", 1000.0, 2.97, 3.58, "Hazard"),
}
# Table 3 (100 ms PA): σ0, σ_max (printed), t_act, t_rel, τ_act, τ_rel
_TABLE3 = {
    "disc500": (1.2, 1.2, 46.0, 291.0, 13.0, 42.0),
    "disc1000": (1.8, 1.7, 79.0, 416.0, 33.0, 60.0),
    "disc1500": (1.8, 1.7, 66.0, 343.0, 19.0, 52.0),
    "hazard": (0.8, 0.7, 59.0, 335.0, 20.0, 78.0),
}
# Table 4 (long opto protocol), per PA duration [ms]
_DURATIONS_MS = (10, 20, 50, 100, 150, 200)
_TABLE4 = {
    "disc": {
        "sigma0_kPa": (0.6, 1.1, 1.5, 1.7, 1.9, 1.9),
        "sigma_max_kPa_printed": (0.6, 1.1, 1.4, 1.6, 1.9, 1.8),
        "t_act_s": (72.0, 71.0, 89.0, 105.0, 96.0, 105.0),
        "t_rel_s": (255.0, 324.0, 382.0, 453.0, 462.0, 465.0),
        "tau_act_s": (10.0, 21.0, 30.0, 33.0, 49.0, 48.0),
        "tau_rel_s": (34.0, 35.0, 48.0, 53.0, 39.0, 67.0),
    },
    "hazard": {
        "sigma0_kPa": (0.9, 1.0, 0.9, 0.9, 0.9, 0.9),
        "sigma_max_kPa_printed": (0.3, 0.5, 0.7, 0.8, 0.9, 0.8),
        "t_act_s": (34.0, 49.0, 50.0, 63.0, 62.0, 77.0),
        "t_rel_s": (130.0, 186.0, 267.0, 278.0, 350.0, 275.0),
        "tau_act_s": (16.0, 27.0, 16.0, 15.0, 12.0, 14.0),
        "tau_rel_s": (141.0, 102.0, 74.0, 54.0, 45.0, 57.0),
    },
}


def default_motor(pattern: str) -> str:
    """The motor a fit uses on ``pattern`` when none is given: ``y`` (Eq. 30) for discs and
    donuts, ``default`` (the pattern's own, Eq. 31 for the hazard) otherwise."""
    return "y" if pattern in ("disc", "donut") else "default"


def _build() -> dict[str, dict]:
    out: dict[str, dict] = {}
    for key, (pattern, area, lp, sb, label) in _TABLE2.items():
        s0, smax, ta, tr, wa, wr = _TABLE3[key]
        out[key] = {
            "pattern": pattern, "area_um2": area, "lp_um": lp, "sigma_back_kPa": sb, "motor": default_motor(pattern),
            **_COMMON,
            "sigma0_kPa": s0, "t_act_s": ta, "t_rel_s": tr, "tau_act_s": wa, "tau_rel_s": wr,
            "sigma_max_kPa_printed": smax, "pa_duration_ms": 100.0,
            "source": f"Table 2 + Table 3, {label}",
            "assumptions": ["hazard area 1000 µm² (Fig. S1c)"] if pattern == "hazard" else [],
        }
    for pattern, base in (("disc", "disc1000"), ("hazard", "hazard")):
        _, area, lp, sb, label = _TABLE2[base]
        cols = _TABLE4[pattern]
        for i, ms in enumerate(_DURATIONS_MS):
            name = f"{pattern}-pulse-{ms}ms"
            out[name] = {
                "pattern": pattern, "area_um2": area, "lp_um": lp, "sigma_back_kPa": sb, "motor": default_motor(pattern),
                **_COMMON,
                **{k: v[i] for k, v in cols.items()},
                "pa_duration_ms": float(ms),
                "source": f"Table 4, {'Disc' if pattern == 'disc' else 'Hazard'} {ms} ms",
                "assumptions": [
                    f"l_p and sigma_back from Table 2 ({label}); Table 4 gives no baseline",
                    "area 1000 µm²" + (" (Table 4 does not state the disc size)" if pattern == "disc" else " (Fig. S1c)"),
                ],
            }
    return out


PRESETS: dict[str, dict] = _build()


def names() -> list[str]:
    """All preset names, Tables 2-3 first, then Table 4."""
    return list(PRESETS)


def canonical_name(name: str) -> str:
    """The preset key for ``name`` (case and spaces ignored); unknown → InputError listing the names."""
    key = str(name).strip().lower()
    if key not in PRESETS:
        raise InputError(f"preset: unknown preset {name!r}; valid names: {', '.join(PRESETS)}")
    return key


def get(name: str) -> dict:
    """A copy of the preset ``name``; unknown name → InputError listing the valid names."""
    return copy.deepcopy(PRESETS[canonical_name(name)])


def profile(name: str):
    """The preset's PA stress profile as an :mod:`optocell.activation` object."""
    from .activation import make_profile

    p = get(name)
    return make_profile(p["profile"], sigma0_kPa=p["sigma0_kPa"], t_act_s=p["t_act_s"], t_rel_s=p["t_rel_s"],
                        tau_act_s=p["tau_act_s"], tau_rel_s=p["tau_rel_s"], t0_s=p["t0_s"])
