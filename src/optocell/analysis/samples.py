"""Synthetic sample inputs for every Fig. S1 analysis (``optocell analyze samples``).

All generators are deterministic (seeded) and return the data together with the values
used to make them, so tests and users can check the analyses recover them.
:func:`write_samples` writes a small folder:

================== ===================================================================
file               content
================== ===================================================================
displacement.csv   |u| = u0 exp(-d/λ) inside a 1000 µm² disc, exp(d/λ_out) outside
cells.csv          strain energy of 3 conditions × 8 cells, PA at t = 0 s
actin.tif          16-bit fibre image, fibres at 30° (ccw from +x, y up), nominal order
actin_mask.png     cell mask for the actin image (disc)
vinculin.tif       16-bit focal-adhesion image (Gaussian blobs + background)
cell_mask.png      cell mask for the vinculin image (disc)
disc_mask.png      1000 µm² disc at 0.5 µm/px, for ``maskgeometry.mask_to_polygons``
cells/, *_manifest.csv  3 conditions × 4 cells of actin/vinculin images for ``analyze images``
truth.json         the parameters used (decay length, angle, order, blob area, ...)
README.txt         commands to try
================== ===================================================================
"""

from __future__ import annotations

import logging
import math
import os
from pathlib import Path

import numpy as np

from ..params import DEFAULT_AREA_UM2

__all__ = ["displacement_field", "energy_records", "fibre_image", "nominal_order", "stripes_image", "disc_mask",
           "vinculin_image", "CELL_SET", "write_cell_set", "write_samples"]

log = logging.getLogger(__name__)


def displacement_field(
    area_um2: float = DEFAULT_AREA_UM2,
    decay_length_um: float = 8.7,
    outside_decay_um: float = 5.0,
    u0_um: float = 0.5,
    spacing_um: float = 1.0,
    half_width_um: float = 40.0,
    center_um=(0.0, 0.0),
    noise_um: float = 0.0,
    profile: str = "exponential",
    seed: int = 0,
):
    """Radial inward displacement around a disc; returns ``(x, y, ux, uy)`` flat arrays.

    ``profile="exponential"``: |u| = u0 exp(-d/λ) inside (d = distance from the edge);
    ``profile="disc_model"``: |u| = u0 I1(r/λ)/I1(r0/λ) inside (Eq. 10 with l_p = λ).
    Outside, |u| = u0 exp(d/λ_out) (d < 0). Optional Gaussian noise on each component.
    """
    cx, cy = center_um
    xs = np.arange(-half_width_um, half_width_um + 0.5 * spacing_um, spacing_um) + cx
    ys = np.arange(-half_width_um, half_width_um + 0.5 * spacing_um, spacing_um) + cy
    X, Y = np.meshgrid(xs, ys)
    r0 = math.sqrt(area_um2 / math.pi)
    r = np.hypot(X - cx, Y - cy)
    d = r0 - r
    if profile == "exponential":
        inside = np.exp(-np.clip(d, 0, None) / decay_length_um)
    elif profile == "disc_model":
        from ..analytic import decay_shape

        inside = decay_shape(d, r0, decay_length_um)
    else:
        raise ValueError(f"profile: {profile!r}")
    mag = u0_um * np.where(d >= 0, inside, np.exp(np.clip(d, None, 0) / outside_decay_um))
    with np.errstate(invalid="ignore", divide="ignore"):
        ex = np.where(r > 0, (X - cx) / r, 1.0)  # the centre point: |u| kept, along x
        ey = np.where(r > 0, (Y - cy) / r, 0.0)
    ux, uy = -mag * ex, -mag * ey
    if noise_um > 0:
        rng = np.random.default_rng(seed)
        ux = ux + rng.normal(0, noise_um, ux.shape)
        uy = uy + rng.normal(0, noise_um, uy.shape)
    return X.ravel(), Y.ravel(), ux.ravel(), uy.ravel()


def energy_records(conditions=("disc", "donut", "hazard"), n_cells: int = 8, rel_increase=(0.4, 0.4, 0.2), baseline_pJ: float = 0.15, t_start_s: float = -120.0, t_end_s: float = 600.0, dt_s: float = 10.0, noise: float = 0.01, seed: int = 1) -> list:
    """Long-table records of strain energy traces; PA at t = 0 s.

    Each cell: baseline ~ baseline_pJ·(1 ± 30 %), response U = b (1 + a g(t)) with a
    rise-and-decay g(t) peaking at 1 (rise time 20 s, decay time 150 s) and a per-cell
    relative amplitude a ~ rel_increase[condition]·(1 ± 25 %), plus 1 % noise.
    """
    rng = np.random.default_rng(seed)
    t = np.arange(t_start_s, t_end_s + 0.5 * dt_s, dt_s)
    tau_r, tau_d = 20.0, 150.0
    g = np.where(t >= 0, (1 - np.exp(-np.clip(t, 0, None) / tau_r)) * np.exp(-np.clip(t, 0, None) / tau_d), 0.0)
    g = g / g.max()
    recs = []
    for ci, cond in enumerate(conditions):
        for k in range(n_cells):
            b = baseline_pJ * (1 + 0.3 * rng.uniform(-1, 1))
            a = rel_increase[ci] * (1 + 0.25 * rng.uniform(-1, 1))
            e = b * (1 + a * g) * (1 + noise * rng.normal(size=t.shape))
            for tt, ee in zip(t, e):
                recs.append({"cell_id": f"{cond}-{k + 1}", "condition": cond, "time_s": float(tt), "strain_energy_pJ": float(ee)})
    return recs


def fibre_image(shape=(256, 256), angle_deg: float = 30.0, kappa: float | None = None, n_fibres: int = 600, length_px: float = 40.0, width_px: float = 1.5, noise: float = 0.05, seed: int = 2) -> np.ndarray:
    """Image of straight fibre segments (float, ~[0, 1]).

    Fibre angles (ccw from +x, y up) are ``angle_deg`` + axial von-Mises spread: 2(θ-θ0)
    ~ VonMises(0, kappa) (stratified quantiles, so the sample is symmetric), nominal order
    I1(κ)/I0(κ); ``kappa=None`` gives perfectly aligned fibres (order 1), ``kappa=0``
    uniformly spread (isotropic) fibres. Positions are random (seeded).
    """
    rng = np.random.default_rng(seed)
    H, W = shape
    yy, xx = np.mgrid[0:H, 0:W].astype(float)
    X = xx
    Y = (H - 1) - yy  # y up
    img = np.zeros(shape)
    t0 = math.radians(angle_deg)
    # stratified angles (quantiles of the distribution, shuffled): the sample of fibre
    # angles is exactly symmetric about angle_deg with the nominal spread
    q = (np.arange(n_fibres) + 0.5) / n_fibres
    if kappa is None:
        thetas = np.full(n_fibres, t0)
    elif kappa == 0:
        thetas = t0 + math.pi * (q - 0.5)
    else:
        from scipy.stats import vonmises

        thetas = t0 + 0.5 * vonmises.ppf(q, kappa)
    thetas = rng.permutation(thetas)
    for th in thetas:
        cx, cy = rng.uniform(0, W), rng.uniform(0, H)
        ex, ey = math.cos(th), math.sin(th)
        # distance to the segment
        px, py = X - cx, Y - cy
        s = np.clip(px * ex + py * ey, -length_px / 2, length_px / 2)
        dist = np.hypot(px - s * ex, py - s * ey)
        img += np.exp(-0.5 * (dist / width_px) ** 2)
    img = img / max(img.max(), 1e-12)
    img += noise * rng.normal(size=shape)
    return img


def nominal_order(kappa: float | None) -> float:
    """Order I1(κ)/I0(κ) of the axial von-Mises distribution used by :func:`fibre_image`."""
    from scipy.special import ive

    if kappa is None:
        return 1.0
    return float(ive(1, kappa) / ive(0, kappa)) if kappa > 0 else 0.0


def stripes_image(shape=(128, 128), angle_deg: float = 90.0, period_px: float = 12.0) -> np.ndarray:
    """Perfectly aligned sinusoidal stripes running along ``angle_deg`` (ccw from +x, y up)."""
    H, W = shape
    yy, xx = np.mgrid[0:H, 0:W].astype(float)
    X, Y = xx, (H - 1) - yy
    t = math.radians(angle_deg)
    return 0.5 + 0.5 * np.cos(2 * math.pi * (-math.sin(t) * X + math.cos(t) * Y) / period_px)


def disc_mask(shape=(128, 128), radius_px: float = 50.0, center_px=None) -> np.ndarray:
    H, W = shape
    cy, cx = ((H - 1) / 2, (W - 1) / 2) if center_px is None else center_px
    yy, xx = np.mgrid[0:H, 0:W]
    return (yy - cy) ** 2 + (xx - cx) ** 2 <= radius_px**2


def vinculin_image(shape=(200, 200), cell_radius_px: float = 80.0, n_blobs: int = 30, blob_radius_px: float = 3.0, blob_level: float = 2000.0, background: float = 200.0, noise: float = 20.0, seed: int = 3):
    """Square-ish focal adhesions (flat discs of radius ``blob_radius_px``) near the cell rim.

    Returns ``(image uint16, cell mask, blob mask)``; the true adhesion area in pixels is
    ``blob_mask.sum()``.
    """
    rng = np.random.default_rng(seed)
    H, W = shape
    cy, cx = (H - 1) / 2, (W - 1) / 2
    yy, xx = np.mgrid[0:H, 0:W]
    cell = disc_mask(shape, cell_radius_px)
    blobs = np.zeros(shape, bool)
    for k in range(n_blobs):
        phi = 2 * math.pi * k / n_blobs + rng.uniform(-0.05, 0.05)
        rr = cell_radius_px - 2 * blob_radius_px - rng.uniform(0, 10)
        by, bx = cy + rr * math.sin(phi), cx + rr * math.cos(phi)
        blobs |= (yy - by) ** 2 + (xx - bx) ** 2 <= blob_radius_px**2
    img = background + blob_level * blobs + noise * rng.normal(size=shape)
    img = np.where(cell, img, 0.3 * background + noise * rng.normal(size=shape))
    return np.clip(img, 0, 65535).astype(np.uint16), cell, blobs


def _to_uint16(img: np.ndarray) -> np.ndarray:
    lo, hi = float(img.min()), float(img.max())
    return np.rint((img - lo) / (hi - lo if hi > lo else 1.0) * 60000).astype(np.uint16)


CELL_SET = {"disc": 6.0, "donut": 6.0, "hazard": 1.5}  #: condition -> von-Mises κ of the actin fibres


def write_cell_set(out: Path, n_cells: int = 4, shape=(128, 128)) -> dict:
    """Per-cell actin + vinculin images and masks under ``out/cells`` and two manifests."""
    from ..imagefiles import write_image
    from ..io.jsoncsv import write_csv

    a_rows, v_rows = [], []
    seed = 100
    for cond, kappa in CELL_SET.items():
        for k in range(1, n_cells + 1):
            seed += 1
            cid = f"{cond}-{k}"
            mask = disc_mask(shape, 0.45 * shape[0])
            actin = fibre_image(shape, 90.0, kappa=kappa, n_fibres=150, length_px=30.0, seed=seed)
            vin, cell, _ = vinculin_image(shape, 0.45 * shape[0], n_blobs=12 + 2 * k, blob_radius_px=2.5, seed=seed)
            write_image(out / "cells" / f"actin_{cid}.tif", _to_uint16(actin))
            write_image(out / "cells" / f"vinculin_{cid}.tif", vin)
            write_image(out / "cells" / f"mask_{cid}.png", mask)
            a_rows.append((cid, cond, f"cells/actin_{cid}.tif", f"cells/mask_{cid}.png"))
            v_rows.append((cid, cond, f"cells/vinculin_{cid}.tif", f"cells/mask_{cid}.png"))
    for name, rows in (("actin_manifest.csv", a_rows), ("vinculin_manifest.csv", v_rows)):
        write_csv(out / name, {"cell_id": [r[0] for r in rows], "condition": [r[1] for r in rows], "image": [r[2] for r in rows], "mask": [r[3] for r in rows]})
    return {"actin_manifest": "actin_manifest.csv", "vinculin_manifest": "vinculin_manifest.csv", "cells_per_condition": n_cells, "actin_kappa": dict(CELL_SET), "actin_angle_deg": 90.0, "nominal_order": {c: nominal_order(k) for c, k in CELL_SET.items()}}


def write_samples(out_dir: str | os.PathLike) -> dict:
    """Write every sample input into ``out_dir`` (atomically, file by file); returns the truth."""
    from ..imagefiles import write_image
    from ..io.atomic import write_text
    from ..io.jsoncsv import write_csv, write_json

    out = Path(out_dir)
    truth = {}
    # 1. displacement grid
    lam, area = 8.7, 1000.0
    x, y, ux, uy = displacement_field(area_um2=area, decay_length_um=lam, noise_um=0.002)
    write_csv(out / "displacement.csv", {"x_um": x, "y_um": y, "ux_um": ux, "uy_um": uy})
    truth["displacement"] = {"file": "displacement.csv", "pattern": "disc", "area_um2": area, "center_um": [0.0, 0.0], "decay_length_um": lam, "half_max_um": lam * math.log(2), "outside_decay_um": 5.0}
    # 2. energy table
    recs = energy_records()
    write_csv(out / "cells.csv", {k: [r[k] for r in recs] for k in ("cell_id", "condition", "time_s", "strain_energy_pJ")})
    truth["energy"] = {"file": "cells.csv", "pa_time_s": 0.0, "conditions": ["disc", "donut", "hazard"], "cells_per_condition": 8, "nominal_relative_increase": [0.4, 0.4, 0.2]}
    # 3. actin
    kappa = 4.0
    actin = fibre_image((256, 256), 30.0, kappa=kappa)
    write_image(out / "actin.tif", _to_uint16(actin))
    write_image(out / "actin_mask.png", disc_mask((256, 256), 110.0))
    truth["actin"] = {"file": "actin.tif", "mask": "actin_mask.png", "angle_deg": 30.0, "kappa": kappa, "nominal_order": nominal_order(kappa)}
    # 4. vinculin
    vin, cell, blobs = vinculin_image()
    write_image(out / "vinculin.tif", vin)
    write_image(out / "cell_mask.png", cell)
    p = 0.2
    truth["adhesion"] = {"file": "vinculin.tif", "mask": "cell_mask.png", "pixel_size_um": p, "area_um2": float(blobs.sum()) * p * p}
    # 5. disc mask for the model converters
    pd = 0.5
    from ..pixelgrid import PixelGrid

    g = PixelGrid((161, 161), pd)
    X, Y = g.pixel_centres()
    write_image(out / "disc_mask.png", X**2 + Y**2 <= area / math.pi)
    truth["disc_mask"] = {"file": "disc_mask.png", "pixel_size_um": pd, "area_um2": area, "origin": "center"}
    # 6. many cells for the batch image analyses (Fig. S1d-e)
    truth["images"] = write_cell_set(out)
    write_json(out / "truth.json", truth)
    write_text(
        out / "README.txt",
        "optocell analyze sample inputs (synthetic; see truth.json for the values used)\n\n"
        "  optocell analyze decay displacement.csv --pattern disc --area 1000 --json\n"
        "  optocell analyze energy cells.csv --pa-time 0 --json\n"
        "  optocell analyze actin actin.tif --mask actin_mask.png --json\n"
        "  optocell analyze adhesion vinculin.tif --mask cell_mask.png --pixel-size 0.2 --json\n"
        "  optocell analyze decay displacement.csv --mask disc_mask.png --pixel-size 0.5 --json\n"
        "  optocell analyze images actin_manifest.csv --kind actin --json\n"
        "  optocell analyze images vinculin_manifest.csv --kind adhesion --pixel-size 0.2 --json\n\n"
        "Add --out DIR to any of them to write the tables and plots.\n"
        "In Python: optocell.maskgeometry.mask_to_polygons(optocell.imagefiles.read_mask('disc_mask.png'), 0.5)\n",
    )
    log.info("wrote sample inputs to %s", out)
    return truth
