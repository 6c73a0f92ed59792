"""``optocell analyze``: experiment-side analyses of Fig. S1 and sample inputs.

Subcommands: ``decay``, ``energy``, ``actin``, ``adhesion``, ``images`` (many cells,
ANOVA across conditions), ``samples``. Each prints a
short table (or ``--json``) and, with ``--out DIR``, writes its tables (CSV/JSON, columns
with units) and plots (PNG) atomically into DIR. All inputs are validated before anything
is written, so a bad input leaves no file behind.
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from ..errors import InputError
from .common import print_json, print_table

__all__ = ["register", "run_decay", "run_energy", "run_actin", "run_adhesion", "run_images", "run_samples"]

log = logging.getLogger(__name__)


_SUBJECTS = {
    "decay": ("displacement", {"metavar": "DISP",
                               "help": "displacement field: CSV (x_um,y_um,ux_um,uy_um), NPY (N,4) or NPZ"}),
    "energy": ("table", {"metavar": "CELLS.csv", "help": "long table with cell_id, condition, time_s, strain_energy_pJ"}),
    "actin": ("image", {"metavar": "IMAGE", "help": "actin image, TIFF/PNG, 8 or 16 bit"}),
    "adhesion": ("image", {"metavar": "IMAGE", "help": "vinculin image, TIFF/PNG, 8 or 16 bit"}),
    "images": ("manifest", {"metavar": "MANIFEST.csv",
                            "help": "CSV with cell_id, condition, image[, mask]; paths relative to the manifest"}),
    "samples": None,
}

_HELP = {
    "decay": "displacement decay from the cell edge (Fig. S1a-b)",
    "energy": "per-cell strain energy increase after PA, ANOVA, Tukey (Fig. S1f-g)",
    "actin": "actin fibre orientation and order parameter (Fig. S1e)",
    "adhesion": "integrated vinculin signal and adhesion area in a cell mask (Fig. S1d)",
    "images": "actin order or adhesion area of many cells, ANOVA + Tukey across conditions (Fig. S1d-e)",
    "samples": "write small synthetic sample inputs for every analysis",
}


def register(subparsers) -> None:
    """``optocell analyze ANALYSIS``: each analysis's options are the rows of the option table
    marked ``analyze ANALYSIS`` (:data:`optocell.specs.table.ANALYZE`)."""
    from . import options

    p = subparsers.add_parser("analyze", help="Fig. S1 analyses of experimental data (decay, energy, actin, adhesion) and sample inputs", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="analysis", metavar="ANALYSIS")
    p.set_defaults(func=lambda args: (p.print_help(), 1)[1])
    runs = {"decay": run_decay, "energy": run_energy, "actin": run_actin, "adhesion": run_adhesion,
            "images": run_images, "samples": run_samples}
    for name, run in runs.items():
        options.add_command(sub, name, _checked(run), _HELP[name], subject=_SUBJECTS[name], table=f"analyze {name}")


def _checked(run):
    """The handler ``run`` called with the options checked by their rows (``--out`` as a Path)."""
    def handler(args) -> int:
        from .options import checked

        a = checked(args)
        a.out = Path(a.out) if a.out is not None else None
        return run(a)

    handler.__name__ = handler.__qualname__ = run.__name__
    return handler


def _report(args, result: dict, keys, written):
    if args.json:
        print_json(result)
        return
    print_table({k: result[k] for k in keys if k in result})
    if written:
        print(f"wrote {len(written)} file(s) to {args.out}: {', '.join(Path(w).name for w in written)}")


def _print_tests(res, written, out) -> None:
    """ANOVA / Tukey lines and the list of written files (shared by energy and images)."""
    if res.anova:
        print(f"ANOVA ({res.metric}): F = {res.anova['F']:.4g}, p = {res.anova['p']:.3g}")
        for t in res.tukey:
            print(f"  Tukey {t['a']} vs {t['b']}: p = {t['p']:.3g}")
    if written:
        print(f"wrote {len(written)} file(s) to {out}: {', '.join(Path(w).name for w in written)}")


def _write(args, command: str, files) -> list:
    """Into ``--out`` as a whole (staged, then published): ``files(folder)`` draws and writes,
    returning the paths it wrote; → their final paths (``[]`` without ``--out``)."""
    if args.out is None:
        return []
    from ..io.outdir import staged_dir

    with staged_dir(args.out, command) as tmp:
        written = files(tmp)
    return [args.out / Path(w).name for w in written]


def _check_out(args):
    if args.out is not None and args.out.exists() and not args.out.is_dir():
        raise InputError(f"--out: {str(args.out)!r} exists and is not a folder")


# ---------------------------------------------------------------------------- decay


def run_decay(args) -> int:
    from ..analysis import decay as D

    _check_out(args)
    grid = D.read_displacement(args.displacement)
    given = [n for n, v in (("--polygon", args.polygon), ("--mask", args.mask)) if v]
    if len(given) > 1:
        raise InputError("outline: give only one of --polygon or --mask (or --pattern with --area)")
    if args.mask:
        from ..imagefiles import read_mask

        if args.pixel_size is None:
            raise InputError("--pixel-size: required with --mask (µm per pixel)")
        outline = D.mask_outline(read_mask(args.mask, field="--mask"), args.pixel_size, args.origin)
    elif args.polygon:
        outline = D.read_polygon(args.polygon)
    else:
        if args.area is None:
            raise InputError(f"--area: required with --pattern {args.pattern} (area in µm², e.g. --area 1000)")
        outline = D.pattern_outline(args.pattern, args.area, args.center)
    res = D.analyze_decay(grid, outline, bin_um=args.bin, model_profile=args.model, max_distance_um=args.max_distance)
    out = res.to_dict()

    def files(tmp):
        from ..io.jsoncsv import write_csv, write_json
        from ..plot.analysis import plot_decay
        from ..plot.common import save

        ax = plot_decay(res)
        return [write_csv(tmp / "decay_profile.csv", res.profile.as_columns()),
                write_csv(tmp / "decay_measures.csv", D.measures_table([res], [Path(args.displacement).stem])),
                write_json(tmp / "decay.json", out), save(ax, tmp / "decay.png")]

    written = _write(args, "analyze decay", files)
    _report(args, out, ["decay_length_um", "half_max_um", "model_lp_um", "decay_length_out_um", "max_displacement_um", "outline_area_um2"], written)
    return 0


# --------------------------------------------------------------------------- energy


def run_energy(args) -> int:
    from ..analysis import energy as E

    _check_out(args)
    from ..fit.columns import ReadOptions

    ropts = ReadOptions(time_col=args.time_col, energy_col=args.energy_col, time_unit=args.time_unit,
                        energy_unit=args.energy_unit, frame_interval_s=args.frame_interval, columns=args.columns)
    res = E.analyze_energy(E.read_energy_table(args.table, ropts), args.pa_time, metric=args.metric)
    out = res.to_dict()

    def files(tmp):
        from ..io.jsoncsv import write_csv, write_json
        from ..plot.analysis import plot_energy_increase, plot_normalized_curves
        from ..plot.common import save

        ax1, ax2 = plot_energy_increase(res), plot_normalized_curves(res)
        return [write_csv(tmp / "energy_cells.csv", E.cells_columns(res)),
                write_csv(tmp / "energy_curves.csv", E.curves_columns(res)), write_json(tmp / "energy.json", out),
                save(ax1, tmp / "energy_increase.png"), save(ax2, tmp / "energy_curves.png")]

    written = _write(args, "analyze energy", files)
    if args.json:
        print_json(out)
        return 0
    for cond, s in res.summary.items():
        print(f"{cond}: n={s['n_cells']}  increase {s['increase_mean_pJ']:.4g} ± {s['increase_std_pJ']:.3g} pJ  relative {s['relative_increase_mean']:.3g} ± {s['relative_increase_std']:.3g}")
    _print_tests(res, written, args.out)
    return 0


# ---------------------------------------------------------------------------- actin


def run_actin(args) -> int:
    from ..analysis.actin import analyze_actin
    from ..imagefiles import check_mask, read_image, read_mask

    _check_out(args)
    img = read_image(args.image, field="IMAGE")
    mask = None
    if args.mask:
        mask = read_mask(args.mask, field="--mask")
        check_mask(mask, field="--mask", name=args.mask, shape=img.shape)
    res = analyze_actin(img, mask, sigma_px=args.sigma, weighting=args.weighting)
    out = res.to_dict()

    def files(tmp):
        from ..io.jsoncsv import write_json
        from ..plot.analysis import plot_actin_overlay
        from ..plot.common import save

        ax = plot_actin_overlay(img, res)
        return [write_json(tmp / "actin.json", out), save(ax, tmp / "actin_overlay.png")]

    written = _write(args, "analyze actin", files)
    _report(args, out, ["order_parameter", "mean_angle_deg", "mean_coherence", "n_pixels", "sigma_px", "weighting"], written)
    return 0


# ------------------------------------------------------------------------- adhesion


def run_adhesion(args) -> int:
    from ..analysis.adhesion import analyze_adhesion, parse_threshold
    from ..imagefiles import check_mask, read_image, read_mask

    _check_out(args)
    threshold = parse_threshold(args.threshold)
    img = read_image(args.image, field="IMAGE")
    mask = read_mask(args.mask, field="--mask")
    check_mask(mask, field="--mask", name=args.mask, shape=img.shape)
    px = args.pixel_size
    if px is None:
        px = 1.0
        log.warning("--pixel-size not given: assuming 1 µm per pixel (area_um2 is then in pixels)")
    res = analyze_adhesion(img, mask, px, threshold, background=args.background)
    out = res.to_dict()

    def files(tmp):
        from ..io.jsoncsv import write_json
        from ..plot.analysis import plot_adhesion
        from ..plot.common import save

        ax = plot_adhesion(img, mask, res)
        return [write_json(tmp / "adhesion.json", out), save(ax, tmp / "adhesion.png")]

    written = _write(args, "analyze adhesion", files)
    _report(args, out, ["integrated_signal", "area_um2", "area_fraction", "threshold", "threshold_method", "n_adhesions", "pixel_size_um"], written)
    return 0


# --------------------------------------------------------------------------- images


def run_images(args) -> int:
    from ..analysis.images import analyze_images, read_manifest

    _check_out(args)
    rows = read_manifest(args.manifest)
    px = args.pixel_size
    if px is None:
        px = 1.0
        if args.kind == "adhesion":
            log.warning("--pixel-size not given: assuming 1 µm per pixel (area_um2 is then in pixels)")
    res = analyze_images(rows, args.kind, args.metric, pixel_size_um=px, sigma_px=args.sigma, weighting=args.weighting, threshold=args.threshold, background=args.background)
    out = res.to_dict()

    def files(tmp):
        from ..io.jsoncsv import write_csv, write_json
        from ..plot.analysis import plot_image_set
        from ..plot.common import save

        ax = plot_image_set(res)
        return [write_csv(tmp / f"{args.kind}_cells.csv", res.columns()),
                write_json(tmp / f"{args.kind}_stats.json", out), save(ax, tmp / f"{args.kind}_{res.metric}.png")]

    written = _write(args, "analyze images", files)
    if args.json:
        print_json(out)
        return 0
    for cond, g in res.groups().items():
        print(f"{cond}: n={len(g)}  {res.metric} {g.mean():.4g} ± {(g.std(ddof=1) if len(g) > 1 else float('nan')):.3g}")
    _print_tests(res, written, args.out)
    return 0


# -------------------------------------------------------------------------- samples


def run_samples(args) -> int:
    from ..analysis.samples import write_samples

    _check_out(args)
    from ..io.outdir import staged_dir

    with staged_dir(args.out, "analyze samples") as tmp:
        truth = write_samples(tmp)
    if args.json:
        print_json(truth)
    else:
        print(f"wrote sample inputs to {args.out} (see README.txt and truth.json there)")
    return 0
