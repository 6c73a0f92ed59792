"""Venv-side bridge to the legacy-FEniCS reference solver (``fenics_reference.py``).

Runs under the project's Python (stdlib + numpy only, no dolfin import): the reference
script itself runs under the system interpreter that has Debian's ``python3-dolfin``
(``/usr/bin/python3``; override with the ``OPTOCELL_FENICS_PYTHON`` environment variable).

    >>> from fenics_bridge import fenics_available, run_fenics
    >>> if fenics_available():
    ...     res = run_fenics(points, triangles, case, mode="both")
    ...     res["reuse"]["strain_energy_pJ"], res["reuse"]["wall_s"]

``case`` is the CASE.json dict documented in ``fenics_reference.py`` (``lp_um``,
``sigma_back_kPa``, ``motor``, ``profile``, ``t_start_s``, ``t_end_s``, ``dt_s``, ``start``).
"""

from __future__ import annotations

import functools
import json
import os
import subprocess
import tempfile
from pathlib import Path

import numpy as np

# the listing protocol both benchmark scripts (run.py, whole_process.py) run
MOTOR = "isotropic"
LP_UM = 3.75
SIGMA_BACK_KPA = 3.91
PA = {"sigma0_kPa": 1.8, "t_act_s": 79.0, "t_rel_s": 416.0, "tau_act_s": 33.0, "tau_rel_s": 60.0}
T_START_S, T_END_S, DT_S = -300.0, 1000.0, 1.0


def fenics_case() -> dict:
    """The listing case as fenics_reference.py reads it."""
    return {"lp_um": LP_UM, "sigma_back_kPa": SIGMA_BACK_KPA, "motor": MOTOR, "start": "static",
            "profile": {"kind": "double-sigmoid", **PA},
            "t_start_s": T_START_S, "t_end_s": T_END_S, "dt_s": DT_S}


class Report:
    """Prints a benchmark's lines and keeps them for its results file."""

    def __init__(self):
        self.lines: list[str] = []

    def __call__(self, s: str = "") -> None:
        print(s, flush=True)
        self.lines.append(s)

    def text(self) -> str:
        return "\n".join(self.lines) + "\n"

SCRIPT = Path(__file__).resolve().with_name("fenics_reference.py")
EXIT_NO_DOLFIN = 3


class FenicsUnavailable(RuntimeError):
    """The system Python cannot import dolfin (reference script exit status 3)."""


class FenicsError(RuntimeError):
    """The reference script failed (bad input: status 1, runtime error: status 2)."""


def fenics_python() -> str:
    return os.environ.get("OPTOCELL_FENICS_PYTHON", "/usr/bin/python3")


def _clean_env() -> dict:
    """Environment for the system interpreter: no venv leakage into its sys.path."""
    env = dict(os.environ)
    for key in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV", "PYTHONSTARTUP", "PYTHONUSERBASE"):
        env.pop(key, None)
    return env


@functools.lru_cache(maxsize=None)
def fenics_available() -> bool:
    """True when ``/usr/bin/python3 -c "import dolfin"`` succeeds (cached per process)."""
    py = fenics_python()
    if not os.path.exists(py):
        return False
    try:
        proc = subprocess.run([py, "-c", "import dolfin"], capture_output=True, env=_clean_env(),
                              timeout=300)
    except (OSError, subprocess.SubprocessError):
        return False
    return proc.returncode == 0


def run_fenics(points, triangles, case: dict, mode: str = "both", adhesive=None,
               pin_center: bool = False, timeout: float = 1800, lu_method: str = "default") -> dict:
    """Run the reference solver on a linear-triangle mesh and return the parsed RESULT.json.

    points (N,2) µm, triangles (M,3) vertex indices, adhesive (M,) bool or None (all
    adhesive). Raises FenicsUnavailable when dolfin is missing, FenicsError on failure,
    subprocess.TimeoutExpired after ``timeout`` seconds.
    """
    if mode not in ("listing", "reuse", "both"):
        raise ValueError(f"mode: one of listing, reuse, both; got {mode!r}")
    pts = np.ascontiguousarray(points, dtype=np.float64)
    tri = np.ascontiguousarray(triangles, dtype=np.int64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"points: expected shape (N,2), got {pts.shape}")
    if tri.ndim != 2 or tri.shape[1] != 3:
        raise ValueError(f"triangles: expected shape (M,3), got {tri.shape}")
    arrays = {"points": pts, "triangles": tri}
    if adhesive is not None:
        adh = np.asarray(adhesive, dtype=bool).ravel()
        if adh.shape != (len(tri),):
            raise ValueError(f"adhesive: expected shape ({len(tri)},), got {adh.shape}")
        arrays["adhesive"] = adh
    with tempfile.TemporaryDirectory(prefix="optocell-fenics-") as tmp:
        mesh_path = os.path.join(tmp, "mesh.npz")
        cfg_path = os.path.join(tmp, "case.json")
        out_path = os.path.join(tmp, "result.json")
        np.savez(mesh_path, **arrays)
        with open(cfg_path, "w") as fh:
            json.dump(case, fh)
        cmd = [fenics_python(), str(SCRIPT), "--mesh", mesh_path, "--config", cfg_path,
               "--out", out_path, "--mode", mode, "--lu-method", lu_method]
        if pin_center:
            cmd.append("--pin-center")
        proc = subprocess.run(cmd, capture_output=True, text=True, env=_clean_env(), timeout=timeout,
                              cwd=tmp)
        if proc.returncode == EXIT_NO_DOLFIN:
            raise FenicsUnavailable((proc.stderr.strip() or "python3-dolfin not installed").splitlines()[-1])
        if proc.returncode != 0:
            tail = (proc.stderr.strip() or proc.stdout.strip() or "no output").splitlines()[-5:]
            raise FenicsError(f"fenics_reference.py exited with status {proc.returncode}: " + " | ".join(tail))
        with open(out_path) as fh:
            return json.load(fh)


__all__ = ["fenics_available", "run_fenics", "FenicsUnavailable", "FenicsError", "SCRIPT"]
