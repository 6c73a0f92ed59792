"""``optocell static``: equilibrium of the contractile layer on a micropattern (Sections 2-6)."""

from __future__ import annotations

from pathlib import Path

from . import options
from .common import print_json, print_table

__all__ = ["register", "run", "write_outputs"]


def register(sub):
    options.add_command(sub, "static", run, "static FE solve on a micropattern: U_s, F_tot, fields (Eqs. 1, 9, 27)",
                        ("config", {"nargs": "?", "help": "optional TOML config ([static] table); flags override it"}))


def run(args) -> int:
    from ..specs import assemble

    spec = options.run_spec(args, "static")
    res, d = assemble.solve_static_run(spec.values())
    from ..io.provenance import geometry_record, run_record

    d.update(run_record())  # the command line that wrote it (optocell rerun)
    d["inputs"] = spec.inputs()  # every option with its unit, as simulate records them (incl. --note)
    d["geometry"] = geometry_record(res.system, spec.values())  # what was solved (not the option defaults)
    if spec.output.out:
        from ..io.outdir import staged_dir

        with staged_dir(spec.output.out, "static") as tmp:
            write_outputs(tmp, res, d, plots=not spec.output.no_plot)
            if spec.values().get("map_grid"):  # --map-grid (issue 18): the model as maps
                from ..maps.modelmaps import write_model_maps

                write_model_maps(tmp, res.system, [res.u], spec.values()["map_grid"],
                                 substrate=res.system.model.substrate, record=d["inputs"])
    if spec.output.json:
        print_json(d)
    else:
        print_table({k: d[k] for k in ("pattern", "motor", "strain_energy_pJ", "total_force_nN", "adhesive_area_um2", "n_dofs", "mesh_size_um") if k in d})
    return 0


def write_outputs(out: Path, res, d: dict, plots: bool = True) -> None:
    """summary.json, fields.xdmf, mesh.msh, radial.csv and (unless ``plots`` is False) static.png."""
    import numpy as np

    from ..io.jsoncsv import write_csv, write_json
    from ..io.fields import write_static

    write_json(out / "summary.json", d)
    write_static(out / "fields.xdmf", res)
    from ..mesh import write_msh

    m = res.system.mesh
    write_msh(res.system.pattern, out / "mesh.msh", mesh=m)
    if plots:
        from ..plot.static import static_figure

        static_figure(res, out / "static.png")
    from ..plot.static import ray_samples

    # u along the +x ray from the centre (the origin for discs, the centroid otherwise)
    r, u, c = ray_samples(res, 0.0, 200)
    pat = res.system.pattern  # a far-off pattern was meshed at the origin: x, y in its own coordinates
    c = (c[0] + float(pat.param("offset_x_um", 0.0)), c[1] + float(pat.param("offset_y_um", 0.0)))
    write_csv(out / "radial.csv", {"r_um": r, "x_um": c[0] + r, "y_um": np.full_like(r, c[1]), "ux_um": u[0], "uy_um": u[1]})
