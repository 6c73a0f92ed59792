"""``optocell map info|energy|synth``: traction maps from TFM software (issue 18).

* ``optocell map info PATH`` — what a map file holds: format, frames, grid, pixel size, units,
  mask area, NaN fraction (``--json``);
* ``optocell map energy PATH [--mask M] [--out DIR]`` — strain energy ½∫T·u dA [pJ],
  contractility (pyTFM's definition) [nN], Σ|T|dA, net force, torque, area per frame; with
  ``--out DIR``: ``energy.csv`` (one row per frame: ``time_s`` or ``frame``,
  ``strain_energy_pJ``, ...) that ``optocell fit DIR/energy.csv ...`` reads as it is, and
  ``energy.json`` (the numbers, the command line, the inputs with units and sha256);
* ``optocell map synth MAPS --noise 0.02 --tikhonov L --out F`` — adds white noise (standard
  deviation ``noise`` × the largest displacement) to the displacement of a model map (computed
  from its traction with ``--E-s --nu-s --h-s`` when it holds none), inverts it by FTTC and
  writes the result in a format ``map`` reads (``--format``, default from the suffix of F), with
  ``F.synth.json`` recording how.

PATH: a pyTFM output prefix (``DIR/04``), a folder of pyTFM outputs, ``.npz``, ``Tx.npy``/
``Tx.tif`` stacks, an Easy-to-use TFM ``.mat`` or a long CSV (docs/maps.md).
"""

from __future__ import annotations

import math
import os
import sys
from pathlib import Path

from ..errors import InputError
from . import options
from .common import print_json, print_table

__all__ = ["register", "read_args_maps", "describe_maps", "run_info", "run_energy", "synthesise", "run_synth"]

_SUBJECT = ("path", {"metavar": "PATH", "help": "maps: pyTFM prefix or folder, .npz, Tx.npy/Tx.tif stack, .mat or .csv"})
_HELP = {"info": "what a map file holds (format, frames, grid, units, mask, NaN fraction)",
         "energy": "strain energy, contractility and forces per frame (energy.csv for optocell fit)",
         "synth": "noisy displacement + FTTC of a model map, written in a format map reads"}


def register(sub) -> None:
    p = sub.add_parser("map", help="traction maps: read, measure (energy, contractility), synthesise",
                       description=__doc__, formatter_class=__import__("argparse").RawDescriptionHelpFormatter)
    actions = p.add_subparsers(dest="action", metavar="ACTION", parser_class=type(p))
    p.set_defaults(func=lambda args: (p.print_help(), 1)[1])
    runs = {"info": run_info, "energy": run_energy, "synth": run_synth}
    for name, run in runs.items():
        q = options.add_command(actions, name, _checked(run), _HELP[name], subject=_SUBJECT, table=f"map {name}")
        q.set_defaults(out_is_file=name == "synth")
    import importlib

    try:  # the map fit (issue 18, part B) registers itself when present
        map_fit = importlib.import_module(f"{__package__}.map_fit")
    except ModuleNotFoundError as exc:
        if exc.name != f"{__package__}.map_fit":
            raise
    else:
        map_fit.register(actions)


def _checked(run):
    def handler(args) -> int:
        a = options.checked(args)
        a.argv = getattr(args, "argv", None)
        return run(a)

    handler.__name__ = handler.__qualname__ = run.__name__
    return handler


def _command_line(args) -> list:
    argv = getattr(args, "argv", None)
    return ["optocell", *(argv if argv is not None else sys.argv[1:])]


def read_args_maps(args, mask: bool = True):
    """The maps of ``args.path`` read with the command's options (and ``--mask``)."""
    from ..io.maps import read_maps

    maps = read_maps(args.path, map_pixel_um=args.map_pixel_size, bead_pixel_um=args.bead_pixel_size,
                     traction_unit=args.traction_unit, displacement_unit=args.displacement_unit,
                     frame_interval_s=args.frame_interval, cell=args.stack_cell)
    if mask and getattr(args, "mask", None):
        from ..maps.masks import apply_mask

        maps = apply_mask(maps, args.mask)
    return maps


def _finite(v):
    return None if isinstance(v, float) and not math.isfinite(v) else v


def describe_maps(maps) -> dict:
    """The ``map info`` record of a :class:`TractionMaps`."""
    import numpy as np

    ny, nx = maps.shape
    valid = maps.valid
    region = maps.mask if maps.mask is not None else np.ones(maps.shape, bool)
    mag = np.hypot(maps.tx_kPa, maps.ty_kPa)[valid]
    rec = maps.record
    d = {"format": rec.get("format"), "path": None, "n_frames": maps.n_frames, "grid_shape": [ny, nx],
         "pixel_um": maps.pixel_um, "origin_um": list(maps.origin_um),
         "field_of_view_um": [nx * maps.pixel_um, ny * maps.pixel_um], "traction_unit": "kPa",
         "displacement_unit": "um" if maps.has_displacement else None, "has_displacement": maps.has_displacement,
         "frames": [int(f) for f in maps.frames],
         "times_s": None if maps.times_s is None else [float(t) for t in maps.times_s],
         "nan_fraction": float(1.0 - valid.mean()),
         "nan_fraction_in_mask": float(1.0 - valid[:, region].mean()) if maps.mask is not None else None,
         "mask_area_um2": float(region.sum() * maps.pixel_um**2) if maps.mask is not None else None,
         "max_traction_kPa": float(mag.max()) if mag.size else None,
         "files": rec.get("files", []), "conversions": rec.get("conversions", []), "axes": "x along columns, y up "
         "(towards row 0); the y components of image arrays are negated on reading"}
    if "mask" in rec:
        d["mask"] = rec["mask"]
    if "tfm_settings" in rec:
        d["tfm_settings"] = rec["tfm_settings"]
    return d


def run_info(args) -> int:
    maps = read_args_maps(args)
    d = describe_maps(maps)
    d["path"] = str(args.path)
    if args.json:
        print_json(d)
        return 0
    print_table({k: v for k, v in d.items() if not isinstance(v, (list, dict)) or k in ("grid_shape",)})
    return 0


# ---------------------------------------------------------------------------- energy
def _inputs(args, maps, extra: dict) -> dict:
    """The resolved inputs of a map command, with units (recorded in its JSON)."""
    d = {"path": str(args.path), "format": maps.record.get("format"), "files": maps.record.get("files", []),
         "conversions": maps.record.get("conversions", []), "map_pixel_size_um": maps.pixel_um,
         "bead_pixel_size_um": args.bead_pixel_size, "traction_unit": args.traction_unit,
         "displacement_unit": args.displacement_unit, "frame_interval_s": args.frame_interval,
         "stack_cell": args.stack_cell}
    if "mask" in maps.record:
        d["mask"] = maps.record["mask"]
    d.update(extra)
    return d


def _energy_columns(rows) -> dict:
    """energy.csv: one time column (``time_s``, else ``frame``) and the measures (units in names)."""
    from ..maps.measure import MEASURE_KEYS

    cols = {"time_s": [r.time_s for r in rows]} if rows[0].time_s is not None else {"frame": [r.frame for r in rows]}
    for k in MEASURE_KEYS:
        if k == "n_pixels":  # a column named n_* would be read as a cell count by the curve reader
            continue
        cols[k] = [getattr(r, k) for r in rows]
    return cols


def run_energy(args) -> int:
    from ..maps.measure import measure_maps

    maps = read_args_maps(args)
    rows, info = measure_maps(maps, E_kPa=args.E_s, nu=args.nu_s, h_um=args.h_s)
    if args.out is not None and rows[0].strain_energy_pJ is None:
        raise InputError("E_s: the maps hold no displacement, so energy.csv would have no strain energy; give `E_s` "
                         "(and `nu_s`, `h_s`) to compute it from the traction")
    frames = [{k: _finite(v) for k, v in r.to_dict().items()} for r in rows]
    result = dict(frames[0]) if len(frames) == 1 else {"n_frames": len(frames), "frames": frames}
    from ..specs.spec import cli_fields

    result.update(region=info["region"], energy_from=cli_fields(info["energy_from"], "map energy"))
    written = []
    if args.out is not None:
        from ..io.jsoncsv import write_csv, write_json
        from ..io.outdir import staged_dir
        from ..io.provenance import software_versions

        record = {**result, "frames": frames, "command_line": _command_line(args), "working_directory": os.getcwd(),
                  "inputs": _inputs(args, maps, {"E_s_kPa": args.E_s, "nu_s": args.nu_s, "h_s_um": args.h_s}),
                  "software": software_versions()}
        out = Path(args.out)
        with staged_dir(out, "map energy") as tmp:
            written = [write_csv(tmp / "energy.csv", _energy_columns(rows)), write_json(tmp / "energy.json", record)]
        written = [out / Path(w).name for w in written]
        result["out"] = [str(w) for w in written]
    if args.json:
        print_json(result)
        return 0
    if len(frames) == 1:
        print_table({k: ("missing" if v is None else v) for k, v in result.items() if not isinstance(v, list)})
    else:
        _print_frames(frames)
    if written:
        print(f"wrote {len(written)} file(s) to {args.out}: {', '.join(Path(w).name for w in written)}")
    return 0


def _print_frames(frames) -> None:
    keys = ("frame", "time_s", "strain_energy_pJ", "contractility_nN", "total_abs_force_nN", "net_force_ratio")
    print("  ".join(f"{k:>18}" for k in keys))
    for f in frames:
        print("  ".join(f"{'-' if f[k] is None else format(f[k], '.6g'):>18}" for k in keys))


# ---------------------------------------------------------------------------- synth
_SUFFIX_FORMATS = {".npz": "npz", ".csv": "csv", ".mat": "mat", ".tif": "tiff", ".tiff": "tiff", ".npy": "npy"}


def _synth_target(args) -> tuple:
    """(format, path for write_maps) of ``--out F`` / ``--format``."""
    out = Path(args.out)
    fmt = args.map_format or _SUFFIX_FORMATS.get(out.suffix.lower(), "npz" if not out.suffix else None)
    if fmt is None:
        raise InputError(f"out: cannot tell the format from {out.name!r}; give `map_format` (npz, pytfm, npy, tiff, "
                         "mat or csv)")
    if fmt in ("tiff", "npy") and out.suffix.lower() in (".tif", ".tiff", ".npy"):
        out = out.with_suffix("")  # F.tif → the prefix F (F_Tx.tif ...): PREFIX + Tx.tif
        out = out.with_name(out.name + "_")
    if fmt == "npz" and not out.suffix:
        out = out.with_suffix(".npz")
    if out.exists() and out.is_dir() and fmt != "pytfm":
        raise InputError(f"out: {out} is a folder; give a file name (or a prefix for npy/tiff/pytfm)")
    return fmt, out


def synthesise(maps, *, noise: float, tikhonov: float, E_kPa: float, nu: float, h_um, seed: int):
    """Noisy displacement and its FTTC traction, frame by frame → (TractionMaps, info)."""
    import numpy as np

    from .. import tfm
    from ..tractionmaps import TractionMaps

    rng = np.random.default_rng(seed)
    tx, ty, ux, uy, sigmas, rms = [], [], [], [], [], []
    for i in range(maps.n_frames):
        if maps.has_displacement:
            u, v = np.nan_to_num(maps.ux_um[i]), np.nan_to_num(maps.uy_um[i])
        else:
            u, v = tfm.forward_displacement(maps.tx_kPa[i], maps.ty_kPa[i], maps.pixel_um, E_kPa, nu, h_um, y_up=True)
        s = float(noise * np.hypot(u, v).max())
        u, v = u + s * rng.standard_normal(u.shape), v + s * rng.standard_normal(v.shape)
        a, b = tfm.fttc_traction(u, v, maps.pixel_um, E_kPa, nu, h_um, tikhonov=tikhonov, y_up=True)
        ok = maps.valid[i]
        rms.append(float(np.sqrt(np.mean((a - maps.tx_kPa[i])[ok] ** 2 + (b - maps.ty_kPa[i])[ok] ** 2))))
        tx.append(a), ty.append(b), ux.append(u), uy.append(v), sigmas.append(s)
    out = TractionMaps(tx_kPa=np.stack(tx), ty_kPa=np.stack(ty), ux_um=np.stack(ux), uy_um=np.stack(uy),
                       pixel_um=maps.pixel_um, origin_um=maps.origin_um, times_s=maps.times_s, frames=maps.frames,
                       mask=maps.mask)
    return out, {"noise_sigma_um": sigmas, "rms_traction_error_kPa": rms}


def _publish_files(write, target: Path, overwrite: bool) -> list:
    """Files written by ``write(path)`` into a staging folder beside ``target``, then renamed into
    place; an existing file of the same name is refused unless ``overwrite`` (issue 20 item 3:
    a user's file is never replaced without asking), and nothing is written then."""
    import os
    import shutil
    import tempfile

    parent = target.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"out: cannot create the folder {parent} ({exc.strerror})") from None
    tmp = Path(tempfile.mkdtemp(dir=parent, prefix=f".{target.name}.staging."))
    try:
        staged = [Path(w) for w in write(tmp / target.name)]
        finals = [parent / w.relative_to(tmp) for w in staged]
        clash = [f for f in finals if f.exists()]
        if clash and not overwrite:
            raise InputError(f"out: {clash[0]} exists; pass `overwrite` to replace it, or choose another name")
        for w, f in zip(staged, finals):
            f.parent.mkdir(parents=True, exist_ok=True)
            os.replace(w, f)
        return finals
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def run_synth(args) -> int:
    from ..io.jsoncsv import write_json
    from ..io.maps import write_maps
    from ..io.provenance import software_versions

    if args.E_s is None:
        raise InputError("E_s: map synth inverts the noisy displacement by FTTC; give the substrate's `E_s` [kPa] "
                         "(and `nu_s`, `h_s`)")
    fmt, target = _synth_target(args)
    maps = read_args_maps(args, mask=False)
    synth, info = synthesise(maps, noise=args.noise, tikhonov=args.tikhonov, E_kPa=args.E_s, nu=args.nu_s,
                             h_um=args.h_s, seed=args.seed)
    record = {"command_line": _command_line(args), "working_directory": os.getcwd(), "format": fmt, "noise": args.noise,
              "noise_definition": "white Gaussian noise on each displacement component, standard deviation = noise x "
                                  "the largest |u| of the frame", "tikhonov": args.tikhonov, "seed": args.seed,
              "E_s_kPa": args.E_s, "nu_s": args.nu_s, "h_s_um": args.h_s, **info,
              "inputs": _inputs(args, maps, {}), "software": software_versions()}
    import dataclasses

    synth = dataclasses.replace(synth, record={"synthesis": {k: v for k, v in record.items() if k != "software"}})
    side = f"{target.name}.synth.json" if fmt not in ("npy", "tiff") else f"{target.name}synth.json"

    def write(at: Path) -> list:
        return [*write_maps(synth, at, fmt, bead_pixel_um=args.bead_pixel_size),
                write_json(at.parent / side, record)]

    written = _publish_files(write, target, bool(getattr(args, "overwrite", False)))
    result = {k: record[k] for k in ("format", "noise", "tikhonov", "seed", "E_s_kPa", "nu_s", "h_s_um",
                                     "noise_sigma_um", "rms_traction_error_kPa")}
    result["out"] = [str(w) for w in written]
    if args.json:
        print_json(result)
        return 0
    print_table({k: v for k, v in result.items() if not isinstance(v, list)})
    print(f"wrote {len(written)} file(s): {', '.join(str(w) for w in written)}")
    return 0
