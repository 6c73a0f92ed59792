"""Turn resolved option values (``RunSpec.values()``, see :mod:`optocell.specs`) into library objects.

Every builder takes the flat ``{name: value}`` mapping of the option table (names of
:data:`optocell.specs.table.OPTIONS`) and returns core objects; errors name the option
(``pixel_size: required with pattern_image``), never a command-line flag.
"""

from __future__ import annotations

import logging
import math
import warnings
from pathlib import Path
from typing import Optional

import numpy as np

from .. import activation as act
from ..errors import InputError
from ..mesh import HalfPlane
from ..motor import MotorField, motor_field
from ..params import Adhesion, Cell, Model, Substrate
from ..patterns import make_pattern
from ..shapes import Circle, Polygon

__all__ = ["build_model", "build_pattern", "build_motor", "build_pa_motor", "parse_onsets", "build_profile",
           "build_pa_region", "build_simulation"]

log = logging.getLogger(__name__)


def build_model(v: dict) -> Model:
    cell = Cell(E_c=v["E_c"], eta_c=v["eta_c"], nu_c=v["nu_c"], h_c=v["h_c"])
    sub = Substrate(E_s=v["E_s"], nu_s=v["nu_s"], h_s=v["h_s"], L_c=v["L_c"])
    adh = Adhesion(k_a=v["k_a"], d=v["bond_spacing"])
    lp = None if v["lp"] == "series" else v["lp"]
    return Model(cell, sub, adh, lp)


def build_pattern(v: dict):
    if v.get("pattern_file"):
        from ..io.geojson import read_pattern_file

        return read_pattern_file(v["pattern_file"], field="pattern_file")
    if v.get("pattern_image"):
        from ..imagefiles import read_mask
        from ..maskgeometry import mask_pattern

        if not v.get("pixel_size"):
            raise InputError("pixel_size: required with pattern_image (µm per pixel)")
        mask = read_mask(v["pattern_image"], field="pattern_image")
        om = None
        if v.get("outline_image"):
            om = read_mask(v["outline_image"], field="outline_image")
            if om.shape != mask.shape:
                raise InputError(f"outline_image: size {om.shape} differs from pattern_image {mask.shape}")
        return mask_pattern(mask, v["pixel_size"], om, name=Path(v["pattern_image"]).stem)
    from ..patterns import NAMED

    name = v["pattern"]
    wanted = {"inner_radius_um": v.get("inner_radius"), "arm_width_um": v.get("arm_width"),
              "outline": v.get("hazard_outline") or "disc", "size_um": v.get("size"), "aspect": v.get("aspect")}
    allowed = NAMED[name][1] if name in NAMED else ()
    return make_pattern(name, v["area"], **{k: val for k, val in wanted.items() if k in allowed})


def build_motor(v: dict, pattern) -> MotorField:
    if v.get("actin"):
        from ..imagefiles import read_image
        from ..orientation import orientation_field

        if not v.get("pixel_size"):
            raise InputError("pixel_size: required with actin (µm per pixel)")
        img = read_image(v["actin"], field="actin")
        field = orientation_field(img, v["pixel_size"])
        return MotorField(f"actin image {Path(v['actin']).name}", tensor_func=field)
    return motor_field(v["motor"], pattern)


def build_pa_motor(v: dict, pattern):
    """The orientation field of the photoactivated stress (``pa_motor``), or None: the same as
    the background motor."""
    spec = v.get("pa_motor")
    if spec is None:
        return None
    return motor_field(spec, pattern, "pa_motor")


def parse_onsets(text) -> Optional[tuple]:
    """``--pulse-onsets`` text (``"0,400"``) → sorted finite onsets [s]; ``None`` if unset.

    One parser for ``fit``/``batch`` and ``simulate``/sweeps (:func:`build_profile`).

    >>> parse_onsets("400, 0")
    (0.0, 400.0)
    """
    if text is None or str(text).strip() == "":
        return None
    try:
        onsets = tuple(sorted(float(s) for s in str(text).split(",") if s.strip()))
    except ValueError:
        raise InputError(f"pulse_onsets: expected comma-separated numbers [s], got {text!r}") from None
    if not onsets:
        raise InputError(f"pulse_onsets: give at least one onset time [s], got {text!r}")
    if not all(math.isfinite(o) for o in onsets):
        raise InputError(f"pulse_onsets: onset times must be finite numbers [s], got {text!r}")
    return onsets


def build_profile(v: dict):
    """The PA profile of ``profile`` with the class's own parameters: each spec value's name is
    the parameter's without its unit (``sigma0_kPa`` ← ``sigma0``, ``t0_s`` ← ``t0``)."""
    cls = act.profile_class(v["profile"])
    prof = cls.from_params({f: v[f.rsplit("_", 1)[0]] for f in cls.parameter_names(onset=True)})
    onsets = parse_onsets(v.get("pulse_onsets"))
    if onsets and not isinstance(prof, act.NoActivation):  # (finite: a NaN onset used to surface later as a --t0 error)
        prof = act.PulseTrain(tuple(prof.with_onset(t) for t in onsets))
    return prof


def build_pa_region(v: dict, pattern=None):
    """The local PA region of ``pa_region`` (µm, in the pattern file's coordinates: moved with a
    far-off pattern that was moved to the origin, see ``geometry.FAR_UM``)."""
    region = _pa_region(v)
    ox, oy = (pattern.param("offset_x_um", 0.0), pattern.param("offset_y_um", 0.0)) if pattern is not None else (0, 0)
    if region is None or (ox, oy) == (0, 0):
        return region
    if isinstance(region, Circle):
        return Circle(region.r, region.cx - ox, region.cy - oy)
    if isinstance(region, HalfPlane):
        t = math.radians(region.angle_deg)
        return HalfPlane(region.angle_deg, region.offset_um - (math.cos(t) * ox + math.sin(t) * oy))
    return Polygon(tuple((x - ox, y - oy) for x, y in region.points))


def _pa_region(v: dict):
    spec = v.get("pa_region")
    if not spec:
        return None
    kind, _, rest = str(spec).partition(":")
    kind = kind.strip().lower()
    try:
        if kind == "disc":
            cx, cy, r = (float(s) for s in rest.split(","))
            if not (r > 0 and all(math.isfinite(x) for x in (cx, cy, r))):
                raise ValueError
            return Circle(r, cx, cy)
        if kind == "half":
            ang, off = (float(s) for s in rest.split(","))
            if not (math.isfinite(ang) and math.isfinite(off)):
                raise ValueError
            return HalfPlane(ang, off)
        if kind == "polygon":
            if not Path(rest).is_file():  # (np.loadtxt would read /dev/zero forever)
                raise ValueError
            with warnings.catch_warnings():  # an empty file: numpy warns (an extra stderr line), then size 0
                warnings.simplefilter("ignore")
                pts = np.loadtxt(rest, delimiter=",", ndmin=2)
            if pts.shape[0] < 3 or pts.shape[1] != 2 or not np.all(np.isfinite(pts)):
                raise ValueError  # (fewer than 3 vertices: no polygon)
            return Polygon(tuple(map(tuple, pts)))
    except (ValueError, OSError):
        pass
    raise InputError(
        f"pa_region: expected disc:CX,CY,R (R > 0) | half:ANGLE_DEG,OFFSET | polygon:FILE.csv with finite "
        f"numbers [µm, degrees], got {spec!r}")


def build_simulation(v: dict):
    """Every library object of one ``simulate`` run, without meshing:
    ``(model, pattern, motor, profile, pa_region, protocol)``."""
    from ..timecourse import Protocol

    model = build_model(v)
    pattern = build_pattern(v)
    motor = build_motor(v, pattern)
    profile = build_profile(v)
    pa = build_pa_region(v, pattern)
    protocol = Protocol(v["sigma_back"], profile, v["model"], v["t_start"], v["t_end"], v["dt"], v["run_in"],
                        integrator=v.get("integrator") or "backward-euler")
    return model, pattern, motor, profile, pa, protocol
