"""Synthetic cell populations simulated with optocell (for examples, tests and benchmarks)."""

from __future__ import annotations

from typing import Optional

from .celldata import CELL, CONDITION, ENERGY, TIME

__all__ = ["synthetic_cells", "write_synthetic_cells"]


def synthetic_cells(n_cells: int = 4, conditions=("control",), seed: int = 0, pattern: str = "disc",
                    area_um2: float = 500.0, lp_um: Optional[float] = None, motor="y", law: str = "kelvin-voigt",
                    mesh_size_um: Optional[float] = 2.0, sigma_back_kPa: float = 2.23, profile=None,
                    spread: float = 0.1, noise: float = 0.02, every_s: float = 10.0, t_first_s: float = -100.0,
                    t_last_s: float = 900.0, dt_s: float = 1.0) -> dict:
    """Synthetic per-cell strain-energy curves as a long table ``{column: list}``.

    Each cell is simulated with optocell (:func:`optocell.timecourse.simulate`; preset-like
    parameters: Table 2/3 Disc 500 µm² by default, so ``lp_um`` None is that preset's l_p, 2.65 µm,
    not the option table's 4 µm), with σ_back and the double-sigmoid PA
    parameters varied by ``spread`` (relative, log-normal), sampled every ``every_s`` s with
    ``noise`` relative Gaussian noise. Columns: ``cell_id, condition, time_s,
    strain_energy_pJ``; ``truth`` (not a column) maps cell ids to their true parameters.
    """
    import numpy as np

    from ..activation import DoubleSigmoid
    from ..motor import motor_field
    from ..params import Model
    from ..patterns import make_pattern
    from ..system import build_system
    from ..timecourse import Protocol, simulate

    from .. import presets

    lp_um = presets.get("disc500")["lp_um"] if lp_um is None else lp_um
    base = profile or DoubleSigmoid(1.2, 46.0, 291.0, 13.0, 42.0)  # Table 3, Disc 500 µm²
    pat = make_pattern(pattern, area_um2)
    system = build_system(pat, Model(lp=lp_um), motor_field(motor, pat), mesh_size_um=mesh_size_um)
    rng = np.random.default_rng(seed)
    ts = np.arange(t_first_s, t_last_s + 1e-9, every_s)
    cols = {CELL: [], CONDITION: [], TIME: [], ENERGY: []}
    truth = {}
    k = 0
    for cond in conditions:
        for _ in range(n_cells):
            f = np.exp(spread * rng.standard_normal(6))
            p = base.params()
            ta = p["t_act_s"] * f[2]
            prof = DoubleSigmoid(p["sigma0_kPa"] * f[1], ta, ta + (p["t_rel_s"] - p["t_act_s"]) * f[3],
                                 p["tau_act_s"] * f[4], p["tau_rel_s"] * f[5])
            sb = sigma_back_kPa * f[0]
            tc = simulate(system, Protocol(sb, prof, law, t_first_s, t_last_s, dt_s), with_force=False)
            U = np.interp(ts, tc.time_s, tc.strain_energy_pJ)
            Un = U * (1.0 + noise * rng.standard_normal(ts.size))
            cid = f"cell{k:03d}"
            k += 1
            truth[cid] = {"condition": cond, "sigma_back_kPa": sb, "sigma_max_kPa": prof.sigma_max_kPa, **prof.params()}
            cols[CELL] += [cid] * ts.size
            cols[CONDITION] += [cond] * ts.size
            cols[TIME] += ts.tolist()
            cols[ENERGY] += Un.tolist()
    cols["truth"] = truth
    return cols


def write_synthetic_cells(path, **kw) -> dict:
    """:func:`synthetic_cells` written to ``path`` (long CSV table, atomically); returns the truth."""
    from ..io.jsoncsv import write_csv

    cols = synthetic_cells(**kw)
    truth = cols.pop("truth")
    write_csv(path, cols)
    return truth
