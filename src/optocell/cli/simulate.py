"""``optocell simulate``: U_s(t) before, during and after photoactivation (Sections 2, 7)."""

from __future__ import annotations

import logging
from pathlib import Path
from types import SimpleNamespace

from . import options
from .common import print_json, print_table
from .figures import FigureProcess, figure_process

__all__ = ["register", "run", "energy_png_job", "write_outputs"]

log = logging.getLogger(__name__)


def register(sub):
    options.add_command(sub, "simulate", run,
                        "time course U_s(t) under photoactivation (4 laws, 3 profiles, pulses, local PA)",
                        ("config", {"nargs": "?", "help": "optional TOML config ([simulate] table, see `optocell init`)"}))


def run(args) -> int:
    spec = options.run_spec(args, "simulate")
    with figure_process(bool(spec.output.out) and not spec.output.no_plot) as figures:
        return _run(spec, figures)


def _run(spec, figures) -> int:
    from ..specs.assemble import build_run
    from ..timecourse import simulate

    v = spec.values()
    system, protocol = build_run(v)
    progress = None
    bar = None
    quiet = spec.output.no_progress or spec.output.json
    from .common import is_terminal

    if v["backend"] == "full" and not quiet and is_terminal():  # a bar on a terminal only
        from tqdm import tqdm

        bar = tqdm(total=protocol.n_steps + 1, unit="step", desc="simulate", leave=False)
        progress = lambda n, N: bar.update(1)  # noqa: E731
    try:
        tc = simulate(system, protocol, backend=v["backend"], with_force=True,
                      snapshot_every=v["fields_every"] if v["fields"] or v.get("map_grid") else 0, progress=progress)
    finally:
        if bar is not None:
            bar.close()
    plots = bool(spec.output.out) and not spec.output.no_plot
    fig_kw = {"time_axis": spec.output.time_axis or "pa", "pa_time_s": float(v.get("t0") or 0.0),
              "context": _context(system, v)}
    job = energy_png_job(figures, tc, **fig_kw) if plots else None  # drawn while the rest is assembled
    summary = tc.summary()
    from ..io.provenance import geometry_record, run_record

    summary.update(run_record())  # the command line that wrote it (optocell rerun)
    summary["inputs"] = spec.inputs()
    summary["geometry"] = geometry_record(system, v)  # what was simulated (not the option defaults)
    summary["model"] = system.model.describe()
    summary["system"] = system.describe()
    summary["protocol"] = protocol.describe()
    summary["numerics"] = {k: val for k, val in tc.info.items()}
    from ..io.provenance import software_versions

    summary["software"] = software_versions()
    if spec.output.out:
        from ..io.outdir import staged_dir

        with staged_dir(spec.output.out, "simulate") as tmp:
            write_outputs(tmp, system, tc, summary, v, plots=plots, job=job, progress=_fields_progress(quiet))
            if v.get("map_grid"):  # --map-grid (issue 18): the snapshots (every --fields-every step) as maps
                from ..maps.modelmaps import write_model_maps

                write_model_maps(tmp, system, [snap[1] for snap in tc.snapshots], v["map_grid"],
                                 substrate=system.model.substrate, times_s=[snap[0] for snap in tc.snapshots],
                                 record=summary["inputs"])
    if spec.output.json:
        print_json(summary)
    else:
        keys = ("baseline_strain_energy_pJ", "peak_strain_energy_pJ", "peak_time_s", "relative_increase",
                "half_return_time_s", "sigma_max_kPa", "backend")
        print_table({k: summary[k] for k in keys})
    return 0


def _context(system, v: dict) -> str:
    """The title line of energy.png: pattern (and area), l_p and the motor."""
    p = system.pattern
    return (f"pattern {p.name} ({p.cell_area_um2:.4g} µm²) · l_p {system.model.penetration_length:.4g} µm · "
            f"motor {system.describe()['motor']}")


def energy_png_job(figures, tc, **fig_kw):
    """Start drawing energy.png of ``tc`` in ``figures`` (a :class:`~.figures.FigureProcess`;
    in-process without one); ``.result()`` gives ``{"energy.png": bytes}``; ``fig_kw`` go to
    :func:`optocell.plot.timecourse.energy_figure` (time axis, title context)."""
    # what the figure shows, nothing more: plain arrays unpickle without importing the core
    # (optocell.timecourse imports scipy.sparse) in the figure process
    light = SimpleNamespace(time_s=tc.time_s, strain_energy_pJ=tc.strain_energy_pJ,
                            sigma_act_kPa=tc.sigma_act_kPa, protocol=SimpleNamespace(law=tc.protocol.law))
    return (figures or FigureProcess(inline=True)).submit("optocell.plot.timecourse:energy_figure", light,
                                                          name="energy.png", **fig_kw)


def _fields_progress(quiet: bool):
    """The --fields writer's bar (tqdm on stderr; off with --no-progress/--json or off a terminal)."""
    import sys

    from .common import Progress

    return Progress("frame", enabled=not quiet and sys.stderr.isatty())


def write_outputs(out: Path, system, tc, summary, v, plots: bool = True, figures=None, job=None,
                  progress=None) -> None:
    """energy.csv, summary.json, (fields.xdmf + fields.h5) and, unless ``plots`` is False, energy.png.

    ``job``: energy.png already being drawn (:func:`energy_png_job`); else it is drawn here,
    in ``figures`` (a :class:`~optocell.cli.figures.FigureProcess`) or in-process;
    ``progress``: a :class:`~.common.Progress` for the field frames (closed here).
    """
    from ..atomicfile import atomic_path
    from ..io.jsoncsv import write_csv, write_json

    if plots and job is None:
        job = energy_png_job(figures, tc)
    write_csv(out / "energy.csv", {
        "time_s": tc.time_s,
        "sigma_act_kPa": tc.sigma_act_kPa,
        "strain_energy_pJ": tc.strain_energy_pJ,
        "total_force_nN": tc.total_force_nN,
    })
    write_json(out / "summary.json", summary)
    if v["fields"]:
        from ..io.fields import write_time_series

        try:
            write_time_series(out / "fields.xdmf", system, tc.snapshots, progress=progress)
        finally:
            if progress is not None:
                progress.close()
    if job is not None:
        for name, data in job.result().items():
            with atomic_path(out / name) as tmp:
                tmp.write_bytes(data)
