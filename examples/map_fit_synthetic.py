"""The layer model fitted to a traction map (issue 18): the worked example of docs/maps.md.

    python examples/map_fit_synthetic.py --out DIR [--mesh-size UM] [--make-data FOLDER]

The shipped map ``examples/data/map_fit_synthetic/`` is what a TFM pipeline would measure of a
known cell: a 1200 µm² disc, isotropic motor, σ_back = 3 kPa, l_p = 6 µm (the model on a 0.7 µm
mesh), its traction on a 0.5 µm grid through the finite-thickness forward (E_s = 10 kPa,
ν_s = 0.49, h_s = 50 µm), a 10-µm PIV window (box average of the displacement), 2 % noise and
the FTTC inverse (λ = 0) on a 2-µm grid; the cell mask is drawn at 0.5 µm. ``--make-data``
writes those files again (they are deterministic: seed 2026).

The script runs ``optocell map fit`` on it (box resolution kernel, l_p and the window fitted)
and checks that σ_back and l_p come back within two standard errors, that l_p is resolved and
that the window is found; the fitted values are printed (and quoted in docs/maps.md).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parent / "data" / "map_fit_synthetic"
TRUTH = {"sigma_back_kPa": 3.0, "lp_um": 6.0, "window_um": 10.0}
SUBSTRATE = {"E_s": 10.0, "nu_s": 0.49, "h_s": 50.0}


def make_data(folder: Path) -> None:
    """The shipped files: maps.npz (traction + displacement, 2-µm grid) and mask.npy (0.5 µm)."""
    from optocell import Model, build_system, disc, solve_static
    from optocell.io.maps import write_maps
    from optocell.maps.modelmaps import model_maps, tfm_like
    from optocell.tractionmaps import TractionMaps

    s = build_system(disc(1200.0), Model(lp=TRUTH["lp_um"]), "isotropic", mesh_size_um=0.7)
    m = model_maps(s, solve_static(s, TRUTH["sigma_back_kPa"]).u, 0.5, margin_um=30.0, E_s_kPa=SUBSTRATE["E_s"],
                   nu_s=SUBSTRATE["nu_s"], h_s_um=SUBSTRATE["h_s"])
    meas = tfm_like(m, 4, TRUTH["window_um"], 0.02, np.random.default_rng(2026), E_s_kPa=SUBSTRATE["E_s"],
                    nu_s=SUBSTRATE["nu_s"], h_s_um=SUBSTRATE["h_s"])
    folder.mkdir(parents=True, exist_ok=True)
    tm = TractionMaps(meas["tx"], meas["ty"], meas["pixel_um"], ux_um=meas["ux"], uy_um=meas["uy"],
                      origin_um=meas["origin_um"])
    write_maps(tm, folder / "maps.npz", "npz")
    ny, nx = meas["tx"].shape  # the mask over the map's field of view, at 0.5 µm (4 x 4 per map pixel)
    p, q = meas["pixel_um"], 0.5
    x = meas["origin_um"][0] - 0.5 * p + q * (np.arange(4 * nx) + 0.5)
    y = meas["origin_um"][1] + 0.5 * p - q * (np.arange(4 * ny) + 0.5)
    X, Y = np.meshgrid(x, y)
    np.save(folder / "mask.npy", s.pattern.in_cell(np.vstack([X.ravel(), Y.ravel()])).reshape(X.shape).astype(np.uint8))


def main(argv=None) -> int:
    from optocell.cli import main as optocell

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--mesh-size", type=float, default=None, help="FE mesh size of the fit [µm] (default: optocell's)")
    ap.add_argument("--make-data", type=Path, metavar="FOLDER", help="write the synthetic map files into FOLDER")
    a = ap.parse_args(argv)
    if a.make_data:
        make_data(a.make_data)
    data = a.make_data or DATA
    cmd = ["map", "fit", str(data / "maps.npz"), "--mask", str(data / "mask.npy"), "--E-s", "10", "--nu-s", "0.49",
           "--h-s", "50", "--map-kernel", "box", "--out", str(a.out / "fit"), "--json"]
    if a.mesh_size:
        cmd += ["--mesh-size", str(a.mesh_size)]
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert optocell(cmd) == 0
    r = json.loads(buf.getvalue())
    print(f"optocell {' '.join(cmd)}")
    for key, true in (("sigma_back_kPa", TRUTH["sigma_back_kPa"]), ("lp_um", TRUTH["lp_um"]),
                      ("resolution_um", TRUTH["window_um"])):
        print(f"  {key:16s} true {true:7.3f}   fitted {r[key]:7.3f} ± {r[key + '_err']:.3f}")
    print(f"  r_squared {r['r_squared']:.3f}, lp_unresolved {r['lp_unresolved']}, "
          f"mean normal tension {r['mean_normal_tension_mN_per_m']:.3f} mN/m, model U_s {r['strain_energy_pJ']:.4g} pJ "
          f"(measured {r['measured']['strain_energy_pJ']:.4g} pJ)")
    assert abs(r["sigma_back_kPa"] - TRUTH["sigma_back_kPa"]) <= 2 * r["sigma_back_kPa_err"] + 0.02
    assert abs(r["lp_um"] - TRUTH["lp_um"]) <= 2 * r["lp_um_err"] + 0.1 and not r["lp_unresolved"]
    assert abs(r["resolution_um"] - TRUTH["window_um"]) < 1.5
    assert (a.out / "fit" / "map_fit.json").is_file() and (a.out / "fit" / "map_fit.png").is_file()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
