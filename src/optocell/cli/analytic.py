"""``optocell analytic``: closed forms of the isotropic contractile disc (Section 4)."""

from __future__ import annotations

import numpy as np

from . import options
from .common import print_json, print_table

__all__ = ["register", "run", "write_outputs"]


def register(sub):
    options.add_command(sub, "analytic", run, "analytic isotropic disc: U_s, F_tot, u_r(r) and asymptotes (Section 4)")


def run(args) -> int:
    from .. import analytic, scaling
    from ..params import Cell, Model, Substrate

    spec = options.run_spec(args, "analytic")
    v = spec.values()
    cell = Cell(E_c=v["E_c"], nu_c=v["nu_c"], h_c=v["h_c"])
    sub = Substrate(E_s=v["E_s"])
    model = Model(cell, sub, lp=None if v["lp"] == "series" else v["lp"])
    lp = model.penetration_length  # the l_p of the model (Eq. 8 for 'series')
    area = v["area"] if v["radius"] is None else np.pi * v["radius"] ** 2
    d = analytic.disc_summary(area, lp, v["sigma_back"], cell, sub)
    d["section9"] = scaling.section9(model, area, sigma_kPa=v["sigma_back"])
    if spec.output.out:
        from ..io.outdir import staged_dir

        with staged_dir(spec.output.out, "analytic") as out:
            write_outputs(out, d, lp, v["sigma_back"], cell)
    if spec.output.json:
        print_json(d)
    else:
        print_table({k: val for k, val in d.items() if not isinstance(val, dict)})
    return 0


def write_outputs(out, d: dict, lp: float, sigma_kPa: float, cell) -> None:
    """profile.csv (u_r(r)), analytic.json and fig1.png into the folder ``out``."""
    from .. import analytic
    from ..io.jsoncsv import write_csv, write_json
    from ..plot.common import new_figure, save
    from ..plot.static import analytic_curves

    r = np.linspace(0, d["radius_um"], 201)
    write_csv(out / "profile.csv", {"r_um": r, "u_r_um": analytic.displacement(r, d["radius_um"], lp, sigma_kPa, cell)})
    write_json(out / "analytic.json", d)
    fig, axes = new_figure(1, 2, figsize=(10, 4))
    analytic_curves(cell.nu_c, x_mark=d["r0_over_lp"], axes=axes)
    fig.tight_layout()
    save(fig, out / "fig1.png")
