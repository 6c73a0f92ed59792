"""Provenance of results: the software versions recorded in every JSON output."""

from __future__ import annotations

import platform

__all__ = ["PACKAGES", "GEOMETRY_FILES", "command_line", "file_sha256", "geometry_record", "run_record", "set_command_line",
           "software_versions"]

#: distributions whose versions a result records (None when not installed)
PACKAGES = ("numpy", "scipy", "scikit-fem", "gmsh", "meshio", "matplotlib")
_KEYS = {"scikit-fem": "skfem"}


def software_versions() -> dict:
    """Versions of the software that produced a result, without importing the packages.

    Keys: ``optocell``, ``python``, ``linear_solver`` and one per :data:`PACKAGES`
    (``skfem`` for scikit-fem).

    >>> v = software_versions()
    >>> sorted(v)[:3], v["python"] == platform.python_version()
    (['gmsh', 'linear_solver', 'matplotlib'], True)
    """
    from .. import __version__
    from ..linalg import available_backends
    from ..versions import dist_version  # importlib.metadata's answer without its start-up cost

    out = {"optocell": __version__, "python": platform.python_version(), "linear_solver": available_backends()[0]}
    for dist in PACKAGES:
        out[_KEYS.get(dist, dist)] = dist_version(dist)
    return out


# --- records helper (issue 19 item 1): what ran, exactly ---
_COMMAND_LINE: list = []


def set_command_line(argv) -> None:
    """Remember the command line being run (``optocell`` + its arguments; the CLI calls this)."""
    _COMMAND_LINE[:] = ["optocell", *[str(a) for a in argv]]


def command_line() -> list:
    """The full command line of this run as a list (``["optocell", "fit", "c.csv", ...]``);
    ``[]`` when optocell is used as a library."""
    return list(_COMMAND_LINE)


def run_record() -> dict:
    """``{"command_line": [...], "working_directory": ...}``: what a result file records so that
    ``optocell rerun`` can run it again (relative paths are relative to that folder)."""
    import os

    return {"command_line": command_line(), "working_directory": os.getcwd()}


def file_sha256(path) -> str:
    import hashlib
    from pathlib import Path

    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


#: pattern parameters (optocell.shapes.Pattern.params) → the key a record gives them
_PARAM_KEYS = {"outline": "hazard_outline", "area_um2": "pattern_area_um2"}
#: options naming files the geometry came from
GEOMETRY_FILES = ("pattern_file", "pattern_image", "outline_image", "actin")


def geometry_record(system, values: dict) -> dict:
    """The geometry a result was computed on, from the system itself (not from the options):
    pattern name and kind, its parameters (size, arm width, aspect, inner radius, ...),
    ``area_um2`` = the pattern's cell (= outline) area, ``cell_area_um2`` and
    ``adhesive_area_um2`` of its mesh (a disc's polygon is a little smaller), the files it came from with
    their SHA-256, the motor option (``motor``) and the orientations used (``motor_used``,
    ``pa_motor``; ``pa_motor_option`` the option, None: the motor's).

    ``values``: the resolved option values (``{name: value}``, :meth:`RunSpec.values`) or a
    fit's (``pattern_file``, ``motor``, ``pa_motor``, ``pixel_size`` ...)."""
    from pathlib import Path

    d = system.describe()
    p = system.pattern
    rec = {"pattern": p.name, "pattern_kind": p.kind}
    src = next((k for k in ("pattern_file", "pattern_image") if values.get(k)), None)
    rec["pattern_source"] = src or "named"
    rec.update({_PARAM_KEYS.get(k, k): v for k, v in p.params})
    area = float(p.cell_area_um2)  # the pattern's own (exact) area; the mesh's polygon may be a little smaller
    opt = values.get("area")
    if opt is not None and abs(area - float(opt)) <= 1e-9 * abs(float(opt)):
        area = float(opt)  # the option's value where it is the area (no round-off)
    rec.update({"area_um2": area, "cell_area_um2": d["cell_area_um2"], "adhesive_area_um2": d["adhesive_area_um2"]})
    for k in GEOMETRY_FILES:
        if values.get(k):
            rec[k] = str(values[k])
            rec[f"{k}_sha256"] = file_sha256(values[k]) if Path(values[k]).is_file() else None
    if values.get("pixel_size") is not None and (values.get("pattern_image") or values.get("actin")):
        rec["pixel_size_um"] = values["pixel_size"]
    rec.update({"motor": values.get("motor"), "motor_used": d["motor"], "pa_motor_option": values.get("pa_motor"),
                "pa_motor": d["pa_motor"], "mesh_size_um": d["mesh_size_um"]})
    return rec
