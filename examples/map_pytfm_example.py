"""A synthetic pyTFM output with a known traction, read and measured by optocell (issue 18).

The traction is a contractile Gaussian ring (radius R = 15 µm, width w = 3 µm, peak t0 = 500 Pa,
pointing to the centre) on a 2-µm grid; the displacement is its exact forward on a 300-µm-thick
gel (E = 49 kPa, ν = 0.49, optocell.tfm's finite-thickness kernel), written as pyTFM writes its
results (``01tx.npy``, ``01ty.npy`` in Pa, ``01u.npy``, ``01v.npy`` in bead-image pixels of
0.5 µm, image axes) with a cell mask drawn at the bead-image resolution (``mask.png``).

Checks: the reader returns the traction, the measured Σ|T|dA and contractility equal the ring's
closed form 2π t0 w √(2π) R (R ≫ w) to 1 %, and the strain energy equals ½Σ T·u dA of the
arrays. ``stack.npz`` is a 31-frame stack (traction only, 4-µm grid, one frame per 20 s from
-100 s) whose strain energy follows a photoactivation-like rise and relaxation (PA at 0 s), for
the maps → energy curve → ``optocell fit`` pipeline. The shipped copy is ``examples/data/pytfm_example`` (made with
``python examples/map_pytfm_example.py --out examples/data/pytfm_example``), used by
docs/maps.md::

    optocell map energy examples/data/pytfm_example/01 --map-pixel-size 2 --bead-pixel-size 0.5 \\
        --mask examples/data/pytfm_example/mask.png --json
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from optocell import tfm
from optocell.imagefiles import write_image
from optocell.io.maps import read_maps, write_maps
from optocell.maps.masks import apply_mask
from optocell.maps.measure import measure_maps
from optocell.tractionmaps import TractionMaps

MAP_UM, BEAD_UM, N = 2.0, 0.5, 48  # grid spacing, bead-image pixel, grid size (96 µm field)
R, W, T0 = 15.0, 3.0, 0.5  # ring radius, width [µm], peak traction [kPa]
E, NU, H = 49.0, 0.49, 300.0  # substrate [kPa, -, µm]


def ring_maps() -> TractionMaps:
    """The ring traction (optocell axes: y up, grid centred on 0) and its forward displacement."""
    c = (np.arange(N) - (N - 1) / 2) * MAP_UM
    X, Y = np.meshgrid(c, c[::-1])  # row 0 on top: y decreases with the row
    r = np.hypot(X, Y)
    mag = -T0 * np.exp(-((r - R) ** 2) / (2 * W * W))
    tx, ty = mag * X / r, mag * Y / r
    ux, uy = tfm.forward_displacement(tx, ty, MAP_UM, E, NU, H, y_up=True)
    return TractionMaps(tx_kPa=tx, ty_kPa=ty, ux_um=ux, uy_um=uy, pixel_um=MAP_UM)


def stack_maps() -> TractionMaps:
    """31 frames of a coarser ring whose amplitude follows a PA-like energy curve (traction only)."""
    n, p = 12, 4.0
    c = (np.arange(n) - (n - 1) / 2) * p
    X, Y = np.meshgrid(c, c[::-1])
    r = np.hypot(X, Y)
    mag = -T0 * np.exp(-((r - 12.0) ** 2) / (2 * 4.0**2))
    t = np.arange(-100.0, 501.0, 20.0)
    rise = 1 / (1 + np.exp(-(t - 60.0) / 15.0)) - 1 / (1 + np.exp(-(t - 300.0) / 40.0))
    amp = np.sqrt(1.0 + 0.6 * np.clip(rise, 0, None))[:, None, None]  # energy ∝ amplitude²
    return TractionMaps(tx_kPa=amp * (mag * X / r), ty_kPa=amp * (mag * Y / r), pixel_um=p, times_s=t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, required=True, help="output folder")
    out = ap.parse_args().out
    out.mkdir(parents=True, exist_ok=True)
    truth = ring_maps()
    write_maps(truth, out / "01", "pytfm", bead_pixel_um=BEAD_UM)
    n_bead = int(N * MAP_UM / BEAD_UM)  # the mask on the bead image: 192 x 192 pixels, a 25-µm disc
    cb = (np.arange(n_bead) - (n_bead - 1) / 2) * BEAD_UM
    write_image(out / "mask.png", np.hypot(*np.meshgrid(cb, cb)) <= 25.0)
    stack = stack_maps()
    write_maps(stack, out / "stack.npz", "npz")

    maps = apply_mask(read_maps(out / "01", map_pixel_um=MAP_UM, bead_pixel_um=BEAD_UM), out / "mask.png")
    assert np.allclose(maps.tx_kPa, truth.tx_kPa) and np.allclose(maps.uy_um, truth.uy_um)
    (m,), info = measure_maps(maps)
    closed = 2 * math.pi * T0 * W * math.sqrt(2 * math.pi) * R  # nN: ∫|T| dA of the ring
    assert abs(m.total_abs_force_nN / closed - 1) < 0.01, (m.total_abs_force_nN, closed)
    assert abs(m.contractility_nN / closed - 1) < 0.01, (m.contractility_nN, closed)
    inside = maps.mask
    energy = 0.5 * np.sum((truth.tx_kPa * truth.ux_um + truth.ty_kPa * truth.uy_um)[0][inside]) * MAP_UM**2 * 1e-3
    assert abs(m.strain_energy_pJ - energy) < 1e-12 * energy and m.strain_energy_pJ > 0
    assert m.net_force_ratio < 1e-6
    rows, info = measure_maps(read_maps(out / "stack.npz"), E_kPa=E, nu=NU, h_um=H)
    energy = np.array([r.strain_energy_pJ for r in rows])
    assert abs(energy[-1] / energy[0] - 1) < 0.01 and abs(energy.max() / energy[0] - 1.6) < 0.02  # +60 % at PA
    print(f"ring: sum |T| dA = {m.total_abs_force_nN:.2f} nN (closed form {closed:.2f}), contractility "
          f"{m.contractility_nN:.2f} nN, U_s = {m.strain_energy_pJ:.4g} pJ, mask area {m.area_um2:.0f} µm²")


if __name__ == "__main__":
    main()
