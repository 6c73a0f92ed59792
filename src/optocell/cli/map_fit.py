"""``optocell map fit PATH``: the layer model fitted to traction maps (issue 18).

The pattern is the cell mask (``--mask``) traced into a polygon, or ``--pattern``/``--pattern-file``
placed by ``--offset X,Y --rotation DEG`` (given, or ``fit``; for a given pattern the offset is
fitted by default). The substrate ``--E-s --nu-s --h-s`` is the one the TFM used (``--h-s``
omitted: a half-space). Fitted: σ_back (linear, eliminated), the motor (``--motor isotropic``,
``aic:free`` fits A, ``tensor:free`` the tensor, or a fixed motor spec), l_p in ``--lp-range``
(``--lp NUM`` fixes it), and the resolution width (``--map-resolution-um`` fixes it; kernel
``--map-kernel gaussian|box``). ``--compare traction`` (default) compares the blurred model
traction with the measured one; ``--compare displacement`` maps the model traction to the
substrate displacement (finite-thickness forward) and compares it with the measured one.
``--fit-region M`` is where the residual counts (default: the mask grown by the resolution).

Stacks: every frame is fitted with l_p, the resolution and the pattern shared; σ_back(t) ± error
goes to ``sigma_t.csv``; ``--dynamic LAW --profile P`` then fits that law's PA time course to the
map-derived strain energy (docs/maps.md).

Outputs (``--out DIR``, written as a whole): ``map_fit.json`` (every parameter with its standard
error and correlations, ``lp_unresolved``, ``r_squared``, AIC, RMS residual, the model's U_s,
F_tot, contractility and ``mean_normal_tension_mN_per_m``, the measured U_s and contractility,
the command line, the inputs with units and the files' sha256), ``maps.npz`` (measured, model,
residual on the grid), ``map_fit.png`` and, for stacks, ``sigma_t.csv``. ``--json`` prints the
same object as map_fit.json.
"""

from __future__ import annotations

import logging
import math
import os
import sys
from pathlib import Path

from ..errors import InputError
from . import options
from .common import print_json, print_table

__all__ = ["COMMAND", "register", "run"]

log = logging.getLogger(__name__)

_SUBJECT = ("path", {"metavar": "PATH", "help": "maps: pyTFM prefix or folder, .npz, Tx.npy/Tx.tif stack, .mat or .csv"})
COMMAND = "map fit"


def register(actions) -> None:
    """Add ``fit`` to the ``optocell map`` group (called by cli/map.py)."""
    options.add_command(actions, "fit", run, "fit the layer model (σ_back, l_p, motor, registration) to the maps",
                        _SUBJECT, __doc__, table=COMMAND)


def _settings(a):
    from ..maps.fit import MapFitSettings

    if a.E_s is None:
        raise InputError("E_s: map fit needs the substrate's Young's modulus as the TFM used it [kPa]")
    if a.lp == "series":
        raise InputError("lp: map fit takes a number [µm] (or nothing: l_p is fitted), not 'series'")
    lo, hi = a.lp_range
    if not (0 < lo < hi):
        raise InputError(f"lp_range: needs 0 < LO < HI µm, got {lo:g},{hi:g}")
    motor = str(a.motor).strip().lower()
    if motor not in ("isotropic", "aic:free", "tensor:free"):
        from ..specs.table import motor_value

        motor_value(motor, "motor")
    rotation = _rotation(a.rotation)
    compare = a.compare
    return MapFitSettings(compare=compare, motor=motor, lp_um=a.lp, lp_range_um=(lo, hi),
                          resolution_um=a.map_resolution, kernel=a.map_kernel, fit_rotation=rotation == "fit",
                          E_s_kPa=a.E_s, nu_s=a.nu_s, h_s_um=a.h_s), rotation


def _rotation(text):
    if text is None:
        return 0.0
    if str(text).strip().lower() == "fit":
        return "fit"
    try:
        r = float(text)
    except ValueError:
        raise InputError(f"rotation: expects degrees or 'fit', got {text!r}") from None
    if not math.isfinite(r):
        raise InputError(f"rotation: must be finite, got {text!r}")
    return r


def _read(a):
    from ..io.maps import read_maps
    from ..maps.masks import apply_mask

    maps = read_maps(a.path, map_pixel_um=getattr(a, "map_pixel_size", None),
                     bead_pixel_um=getattr(a, "bead_pixel_size", None), traction_unit=getattr(a, "traction_unit", None),
                     displacement_unit=getattr(a, "displacement_unit", None), frame_interval_s=a.frame_interval,
                     cell=getattr(a, "stack_cell", None))
    if a.mask:
        maps = apply_mask(maps, a.mask)
    return maps


def _pattern(a, maps):
    """The given pattern (None: traced from the mask)."""
    if not (a.pattern or a.pattern_file):
        return None
    from ..specs.build import build_pattern

    v = vars(a).copy()
    if v.get("area") is None and v.get("size") is None:
        if maps.mask is None:
            raise InputError("area: a named pattern needs `area` (or `size`), or a `mask` to take the area from")
        v["area"] = float(maps.mask.sum()) * maps.pixel_um**2
    v["pattern"] = v.get("pattern") or "disc"
    return build_pattern(v)


def _native_mask(a, maps):
    """The mask file at its own resolution (None if it is at the map's): the pattern is traced
    from it (its holes filled, like the mask on the grid)."""
    if not a.mask:
        return None
    from scipy import ndimage

    from ..maps.masks import read_mask_file

    raw = read_mask_file(a.mask)
    return None if raw.shape == tuple(maps.shape) else ndimage.binary_fill_holes(raw)


def _fit_region(a, maps):
    if not a.fit_region:
        return None
    from ..maps.masks import mask_on_grid, read_mask_file

    region, _ = mask_on_grid(read_mask_file(a.fit_region, "fit_region"), maps.shape, field="fit_region",
                             name=f"fit region {str(a.fit_region)!r}")
    return region


def run(args) -> int:
    from .figures import figure_process

    a = options.checked(args)
    out = Path(a.out) if a.out is not None else None
    if out is not None and out.exists() and not out.is_dir():
        raise InputError(f"out: {str(out)!r} exists and is not a folder")
    if a.dynamic is not None and a.profile is None:
        raise InputError("profile: --dynamic needs the PA stress `profile`")
    settings, rotation = _settings(a)
    with figure_process(out is not None and not a.no_plot) as figures:  # matplotlib loads while we fit
        return _run(a, out, settings, rotation, figures)


def _progress(a, n_stages: int):
    """Stages on stderr (a terminal only; off with --json, --no-progress/--quiet): a cold fit meshes
    the pattern and builds the l_p basis (~7 s for a 190×190 map), a stack with --dynamic fits twice."""
    from .common import Progress

    bar = Progress("stage", enabled=not (a.json or getattr(a, "no_progress", False)), desc="map fit")
    bar.total = n_stages
    bar(0, n_stages)
    bar.stage("reading the maps")
    return bar


def _run(a, out, settings, rotation, figures) -> int:
    bar = _progress(a, 4 + (a.dynamic is not None))
    try:
        return _run_stages(a, out, settings, rotation, figures, bar)
    finally:
        bar.close()


def _run_stages(a, out, settings, rotation, figures, bar) -> int:
    maps = _read(a)
    from ..maps.fit import fit_maps
    from ..maps.stack import prepare
    from ..params import Cell

    bar(1, bar.total)
    bar.stage("pattern, mesh and l_p basis")
    prep = prepare(maps, settings, pattern=_pattern(a, maps), cell=Cell(E_c=a.E_c, nu_c=a.nu_c, h_c=a.h_c),
                   mesh_size_um=a.mesh_size, mesh_grading=a.mesh_grading, fit_region=_fit_region(a, maps),
                   offset_um=a.offset, rotation_deg=0.0 if rotation == "fit" else rotation, motor_spec=a.motor,
                   outline_mask=_native_mask(a, maps))
    bar(2, bar.total)
    bar.stage(f"fitting {maps.n_frames} map(s)")
    result = fit_maps(prep.data, prep.system, prep.settings, prep.registration)
    bar(3, bar.total)
    doc = _document(a, maps, prep, result)
    job = None if out is None or a.no_plot else _figure_job(figures, maps, prep, result, doc)
    if a.dynamic is not None and maps.n_frames > 1:
        from ..maps.dynamic import fit_dynamic

        bar.stage(f"{a.dynamic} + {a.profile} fit of the stack")
        doc["dynamic"] = fit_dynamic(result, prep, maps, a.dynamic, a.profile, a.pa_time)
        bar(4, bar.total)
    bar.stage("writing")
    written = _write(a, out, maps, prep, result, doc, job) if out is not None else []
    bar(bar.total, bar.total)
    if written:
        doc["out"] = [str(w) for w in written]
    if a.json:
        print_json(doc)
        return 0
    _print(doc, out, written)
    return 0


def _document(a, maps, prep, result) -> dict:
    from ..io.provenance import software_versions
    from ..maps.fit import summary
    from ..maps.measure import measure_frame
    from ..specs.table import options_for

    doc = summary(result)
    f0 = maps.frame(0)
    region = maps.mask if maps.mask is not None else prep.data.region
    m = measure_frame(f0.tx_kPa[0], f0.ty_kPa[0], region, maps.pixel_um, maps.origin_um,
                      None if not maps.has_displacement else f0.ux_um[0], None if not maps.has_displacement else f0.uy_um[0])
    doc["measured"] = {k: getattr(m, k) for k in ("strain_energy_pJ", "contractility_nN", "total_abs_force_nN",
                                                 "area_um2")}
    doc["pattern_source"] = prep.pattern_source
    doc.update({k: v for k, v in prep.system.describe().items() if k in ("pattern", "cell_area_um2", "adhesive_area_um2",
                                                                        "n_dofs", "mesh_size_um")})
    doc["L_c_um"] = prep.L_c_um
    inputs = {}
    for o in options_for(COMMAND):
        v = getattr(a, o.name, None)
        inputs[o.key] = list(v) if isinstance(v, tuple) else (str(v) if isinstance(v, Path) else v)
    files = {"maps": maps.record}
    for name in ("fit_region", "pattern_file"):
        p = getattr(a, name, None)
        if p:
            import hashlib

            files[name] = {"path": str(p), "sha256": hashlib.sha256(Path(p).read_bytes()).hexdigest()}
    argv = getattr(a, "argv", None)
    doc["record"] = {"argv": ["optocell", *(argv if argv is not None else sys.argv[1:])],
                     "inputs": inputs, "files": files, "software": software_versions(),
                     "units": "traction kPa, displacement µm, lengths µm, energy pJ, force nN, tension mN/m"}
    # the keys every result file has (issue 19): the command line and where it ran (optocell rerun)
    doc["command_line"] = doc["record"]["argv"]
    doc["working_directory"] = os.getcwd()
    return doc


def _write(a, out, maps, prep, result, doc, job=None) -> list:
    import numpy as np

    from ..io.atomic import write_bytes
    from ..io.jsoncsv import write_csv, write_json
    from ..io.outdir import staged_dir
    from ..maps.stack import sigma_table

    png = None if job is None else job.result()["map_fit.png"]
    with staged_dir(out, "map fit", overwrite=a.overwrite) as tmp:
        written = [write_json(tmp / "map_fit.json", doc)]
        arrays = {"measured": prep.data.values, "model": result.model_values, "residual": result.residual,
                  "model_traction_kPa": result.model_traction, "fit_region": prep.data.region,
                  "pixel_um": np.float64(maps.pixel_um), "origin_um": np.asarray(maps.origin_um, float),
                  "compared": np.str_(prep.settings.compare)}
        if maps.mask is not None:
            arrays["mask"] = maps.mask
        npz = tmp / "maps.npz"
        np.savez(npz, **arrays)  # uncompressed: a 60-frame stack is written in ~0.1 s, not ~5 s
        written.append(npz)
        if maps.n_frames > 1:
            written.append(write_csv(tmp / "sigma_t.csv", sigma_table(result, maps)))
        if png is not None:
            written.append(write_bytes(tmp / "map_fit.png", png))
    return [out / Path(w).name for w in written]


def _figure_job(figures, maps, prep, result, doc):
    """map_fit.png of frame 0, drawn by the figure process (``.result()`` → {name: PNG bytes})."""
    unit = "kPa" if prep.settings.compare == "traction" else "µm"
    info = (f"σ_back = {doc['sigma_back_kPa']:.3g} ± {doc['sigma_back_kPa_err']:.2g} kPa, l_p = {doc['lp_um']:.3g} ± "
            f"{doc['lp_um_err']:.2g} µm{' (unresolved)' if doc['lp_unresolved'] else ''}, R² = {doc['r_squared']:.3f}")
    return figures.submit("optocell.plot.maps:map_fit_pngs", prep.data.values[0], result.model_values[0],
                          result.residual[0], maps.pixel_um, maps.origin_um, maps.mask, region=prep.data.region,
                          unit=unit, title=f"map fit ({prep.settings.compare}, frame {int(maps.frames[0])})", info=info)


def _print(doc, out, written) -> None:
    rows = {"sigma_back_kPa": f"{doc['sigma_back_kPa']:.4g} ± {doc['sigma_back_kPa_err']:.2g}",
            "lp_um": f"{doc['lp_um']:.4g} ± {doc['lp_um_err']:.2g}" + (" (UNRESOLVED)" if doc["lp_unresolved"] else "")}
    for k in ("anisotropy_A", "resolution_um"):
        if doc.get(k) is not None:
            rows[k] = f"{doc[k]:.4g}" + (f" ± {doc[k + '_err']:.2g}" if doc.get(k + "_err") is not None else "")
    rows["offset_um"] = ", ".join(f"{v:.3f}" for v in doc["offset_um"])
    for k in ("r_squared", "aic", "strain_energy_pJ", "contractility_nN", "total_force_nN",
              "mean_normal_tension_mN_per_m", "n_frames"):
        rows[k] = doc[k]
    print_table(rows)
    for w in doc["warnings"]:
        print(f"warning: {w}")
    if written:
        print(f"wrote {len(written)} file(s) to {out}: {', '.join(Path(w).name for w in written)}")
