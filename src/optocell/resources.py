"""Up-front estimates of memory use, refused beyond what the machine has.

A mesh (from its size field, before gmsh runs) and an image (from its file header, before
its pixels are read) are estimated first; if the estimate exceeds the memory limit the
caller raises :class:`InputError` with the estimate and the limit, unless inside
:func:`allow_large` (the ``--force`` option).

The limit is ``OPTOCELL_MEMORY_LIMIT_GB`` if set, else 80 % of the memory available now
(``MemAvailable`` of ``/proc/meminfo``; total physical memory elsewhere).
"""

from __future__ import annotations

import contextlib
import contextvars
import logging
import os
from typing import Iterator

from .errors import InputError

__all__ = ["allow_large", "memory_limit_bytes", "check_memory", "check_mesh_memory", "check_image_file", "image_shape",
           "check_time_steps", "SECONDS_PER_DOF_STEP", "MAX_ESTIMATED_S", "check_mesh_time", "long_task", "set_progress", "mesh_seconds",
           "SECONDS_PER_DOF_STATIC", "SECONDS_PER_VERTEX2",
           "BYTES_PER_DOF", "BYTES_PER_PIXEL"]

log = logging.getLogger(__name__)

#: measured peak memory per P2 DOF of build_system + a static solve + a time course
#: (benchmarks/boundary_layer.py: peak RSS 0.5-3.9 GB for 5.5e4-5.6e5 DOFs, 7-9 kB per DOF)
BYTES_PER_DOF = 8.0e3
#: float64 working arrays per pixel of an image analysis (structure tensor: image, 3 tensor
#: components, gradients, eigen-quantities, angle, coherence, filter buffers)
BYTES_PER_PIXEL = 16 * 8  # measured: analyze actin on 2000 x 2000 px peaks at ~90 B/px

_FORCE: contextvars.ContextVar[bool] = contextvars.ContextVar("optocell_force", default=False)


@contextlib.contextmanager
def allow_large(enabled: bool = True) -> Iterator[None]:
    """Within this block estimates beyond the memory limit are only logged (``--force``)."""
    token = _FORCE.set(bool(enabled) or _FORCE.get())
    try:
        yield
    finally:
        _FORCE.reset(token)


def memory_limit_bytes() -> float:
    """The memory a single run may use (see the module docstring)."""
    env = os.environ.get("OPTOCELL_MEMORY_LIMIT_GB", "").strip()
    if env:
        try:
            v = float(env)
            if v > 0:
                return v * 1e9
        except ValueError:
            pass
        log.warning("OPTOCELL_MEMORY_LIMIT_GB=%r is not a number > 0; ignored", env)
    avail = None
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    avail = float(line.split()[1]) * 1024.0
                    break
    except OSError:
        pass
    if avail is None:
        try:
            avail = float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
        except (ValueError, OSError, AttributeError):  # pragma: no cover
            return float("inf")
    return 0.8 * avail


def _gb(b: float) -> str:
    return f"{b / 1e9:.3g} GB"


def check_memory(estimate_bytes: float, field: str, what: str, advice: str) -> None:
    """Refuse (InputError naming ``field``) an estimate beyond the limit, unless forced."""
    limit = memory_limit_bytes()
    if estimate_bytes <= limit:
        return
    msg = f"{field}: {what} needs ~{_gb(estimate_bytes)} of memory (estimate), more than the {_gb(limit)} this machine allows"
    if _FORCE.get():
        log.warning("%s; going on (`force`)", msg)
        return
    raise InputError(f"{msg}; {advice}, or pass `force`")


def check_mesh_memory(estimate: dict) -> None:
    """``estimate``: :func:`optocell.mesh.estimate_mesh`'s dict."""
    n = estimate["n_dofs"]
    check_memory(n * BYTES_PER_DOF, "mesh_size",
                 f"a mesh of ~{estimate['n_triangles']:.3g} triangles ({n:.3g} DOFs, boundary elements "
                 f"{estimate['h_boundary_um']:.3g} µm)", "use a larger `mesh_size`")


#: meshing, assembly and a static solve: measured 1.5e-4 s per P2 DOF (`static --area 1e4 / 4e4`,
#: 3.6e4 / 1.1e5 DOFs: 7.7 / 33 s on this project's shared 2-core machine; superlinear above)
SECONDS_PER_DOF_STATIC = 1.5e-4
#: gmsh on outlines with many vertices (one curve each): ~1.2e-6 s × V² (measured 2 000 vertices
#: 4.9 s, 5 000 21 s, 20 000 > 6 min; the upper envelope)
SECONDS_PER_VERTEX2 = 1.2e-6
#: an accepted mesh estimated to take longer than this is announced (one log line) [s]
ANNOUNCE_S = 20.0


def mesh_seconds(estimate: dict, n_vertices: int) -> float:
    """Estimated time [s] of meshing and a static solve (see the constants above)."""
    n = float(estimate["n_dofs"])
    return n * SECONDS_PER_DOF_STATIC * max(1.0, n / 1e5) ** 0.2 + SECONDS_PER_VERTEX2 * float(n_vertices) ** 2


def check_mesh_time(estimate: dict, n_vertices: int) -> float:
    """Refuse a mesh (+ static solve) estimated to take longer than MAX_ESTIMATED_S unless forced;
    announce one longer than ANNOUNCE_S. Returns the estimate [s]."""
    n = float(estimate["n_dofs"])
    t = mesh_seconds(estimate, n_vertices)
    verts = f" of a pattern with {n_vertices} vertices" if n_vertices > 100 else ""
    what = (f"meshing and solving ~{estimate['n_triangles']:.3g} triangles ({n:.3g} DOFs){verts} would take "
            f"~{t:.3g} s (estimate)")
    if t > MAX_ESTIMATED_S:
        msg = f"mesh_size: {what}, more than the {MAX_ESTIMATED_S:g} s bound"
        if not _FORCE.get():
            raise InputError(f"{msg}; use a larger `mesh_size`, a smaller pattern or fewer vertices (simplify the "
                             "outline), or pass `force`")
        log.warning("%s; going on (`force`)", msg)
    elif t > ANNOUNCE_S:
        log.warning("mesh: %s", what)
    return t


#: the progress display of long tasks, set by the command line (None: library use, no display)
_PROGRESS = None


def set_progress(factory) -> None:
    """``factory(what, estimate_s)`` → a context manager showing progress while a long task runs
    (the CLI's elapsed-time bar on stderr); None switches the display off."""
    global _PROGRESS
    _PROGRESS = factory


@contextlib.contextmanager
def long_task(what: str, estimate_s: float) -> Iterator[None]:
    """Run a block that may take ``estimate_s`` seconds: with a progress display when one is set
    and the estimate is over 2 s (gmsh gives no progress of its own)."""
    factory = _PROGRESS
    if factory is None or not estimate_s > 2.0:
        yield
        return
    with factory(what, float(estimate_s)):
        yield


#: full FE time stepping: measured ~1.2e-7 s per DOF and step (6.8k DOFs, 0.85 ms per step)
SECONDS_PER_DOF_STEP = 1.2e-7
#: at most this long an estimated computation may run without --force [s]
MAX_ESTIMATED_S = 300.0


def check_time_steps(n_steps: int, n_dofs: int, field: str = "backend") -> None:
    """Refuse full FE time stepping estimated to take longer than MAX_ESTIMATED_S (unless forced)."""
    t = float(n_steps) * float(n_dofs) * SECONDS_PER_DOF_STEP
    if t <= MAX_ESTIMATED_S:
        return
    msg = (f"{field}: full FE time stepping of {n_steps:.3g} steps × {n_dofs} DOFs would take ~{t:.3g} s "
           f"(estimate), more than the {MAX_ESTIMATED_S:g} s bound")
    if _FORCE.get():
        log.warning("%s; going on (`force`)", msg)
        return
    raise InputError(f"{msg}; use `backend` auto (reduced model), a larger `dt`, a shorter run-in or a coarser "
                     "mesh, or pass `force`")


def image_shape(path) -> tuple | None:
    """(rows, cols, ...) of an image file from its header (TIFF via tifffile, else Pillow);
    None if it cannot be told without reading the pixels."""
    p = str(path)
    try:
        if p.lower().endswith((".tif", ".tiff")):
            import tifffile

            with tifffile.TiffFile(p) as t:
                return tuple(t.series[0].shape)
        from PIL import Image

        with Image.open(p) as im:
            return (im.size[1], im.size[0])
    except Exception:  # unreadable here: the reader itself reports it
        return None


def check_image_file(path, field: str) -> None:
    """Refuse an image whose analysis would not fit in memory, before reading it."""
    shape = image_shape(path)
    if not shape:
        return
    n = 1
    for k in shape:
        n *= int(k)
    check_memory(n * BYTES_PER_PIXEL, field, f"the image {os.fspath(path)!r} ({' × '.join(map(str, shape))} pixels)",
                 "crop or downsample it")
