"""Map-fit speed (issue 18, item 5): ``optocell map fit`` as a whole command, warm.

    python benchmarks/map_speed.py [--repeat 3] [--frames 60] [--keep DIR]

Data: a 1500 µm² disc (l_p 5 µm, σ_back 3 kPa) simulated on a 0.7 µm mesh, its traction on a
0.5 µm grid → finite-thickness forward (E_s 10 kPa, ν_s 0.49, h_s 50 µm) → 6 µm PIV window →
2 % noise → FTTC on a 1 µm grid of 190 × 190 pixels; the cell mask at 0.5 µm. The stack has
``--frames`` frames with σ_back from 2 to 4 kPa (the same map scaled, fresh noise each).

Timed (wall clock, each a fresh ``optocell`` process, after one cold run that fills the disk
cache): ``map fit MAP --mask M --E-s 10 --nu-s 0.49 --h-s 50 --json --out DIR`` (l_p free, the
resolution fitted, the figure drawn) and the same without the figure (``--no-plots``), and the
stack with l_p shared. Targets: one map ≤ 2 s, the stack ≤ 10 s.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def make_data(folder: Path, n_frames: int) -> tuple:
    from optocell import Model, build_system, disc, solve_static
    from optocell.io.maps import write_maps
    from optocell.maps.modelmaps import model_maps, tfm_like
    from optocell import gridmaps as gm
    from optocell.tractionmaps import TractionMaps

    E, nu, h = 10.0, 0.49, 50.0
    s = build_system(disc(1500.0), Model(lp=5.0), "isotropic", mesh_size_um=0.7)
    u = solve_static(s, 1.0).u
    n_fine = 380
    grid = gm.Grid(-94.75, 0.5, n_fine, 94.75, -0.5, n_fine)  # 190 µm: 190 map pixels of 1 µm
    m = model_maps(s, u, 0.5, grid=grid, E_s_kPa=E, nu_s=nu, h_s_um=h)
    rng = np.random.default_rng(7)
    frames = []
    for sigma in np.linspace(2.0, 4.0, n_frames):
        scaled = type(m)(sigma * m.tx_kPa, sigma * m.ty_kPa, sigma * m.ux_um, sigma * m.uy_um, m.pixel_um,
                         m.origin_um, m.mask, m.adhesive)
        frames.append(tfm_like(scaled, 2, 6.0, 0.02, rng, E_s_kPa=E, nu_s=nu, h_s_um=h))
    st = lambda k, fr: np.stack([f[k] for f in fr])  # noqa: E731
    paths = []
    for name, fr in (("one", frames[len(frames) // 2:len(frames) // 2 + 1]), ("stack", frames)):
        tm = TractionMaps(st("tx", fr), st("ty", fr), fr[0]["pixel_um"], ux_um=st("ux", fr), uy_um=st("uy", fr),
                          origin_um=fr[0]["origin_um"], times_s=10.0 * np.arange(len(fr)))
        write_maps(tm, folder / f"{name}.npz", "npz")
        paths.append(folder / f"{name}.npz")
    np.save(folder / "mask.npy", m.mask.astype(np.uint8))
    assert frames[0]["tx"].shape == (190, 190)
    return paths[0], paths[1], folder / "mask.npy"


def timed(cmd: list, env: dict) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--keep", metavar="DIR")
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(a.keep) if a.keep else Path(tmp)
        d.mkdir(parents=True, exist_ok=True)
        t0 = time.perf_counter()
        one, stack, mask = make_data(d, a.frames)
        print(f"data: {time.perf_counter() - t0:.1f} s (190 x 190 map, {a.frames}-frame stack)")
        env = dict(os.environ, OPTOCELL_CACHE_DIR=os.environ.get("OPTOCELL_CACHE_DIR", str(d / "cache")))
        exe = [sys.executable, "-m", "optocell", "map", "fit"]
        base = ["--mask", str(mask), "--E-s", "10", "--nu-s", "0.49", "--h-s", "50", "--json", "--overwrite"]
        runs = {"one map, figure": [str(one), *base, "--out", str(d / "fit1")],
                "one map, --no-plots": [str(one), *base, "--no-plots", "--out", str(d / "fit2")],
                f"{a.frames}-frame stack, --no-plots": [str(stack), *base, "--no-plots", "--out", str(d / "fit3")]}
        targets = {"one map, figure": 2.0, "one map, --no-plots": 2.0, f"{a.frames}-frame stack, --no-plots": 10.0}
        cold = timed(exe + runs["one map, figure"], env)
        print(f"cold (mesh, operators, Y basis built and cached): {cold:.2f} s")
        ok = True
        for name, args in runs.items():
            times = [timed(exe + args, env) for _ in range(a.repeat)]
            med = statistics.median(times)
            ok &= med <= targets[name]
            print(f"{name:32s} warm median {med:6.2f} s (min {min(times):.2f}) target {targets[name]:.0f} s "
                  f"{'PASS' if med <= targets[name] else 'FAIL'}")
        print("load average:", " ".join(f"{v:.2f}" for v in os.getloadavg()))
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
