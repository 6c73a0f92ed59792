"""In-process speed of the numerics (issue 13 items 1, 3, 4): warm ``oc.simulate`` with F_tot,
``energy_trace`` over a long recording, one fit of a 60-frame 1-h recording, the 9-combination
model selection on it. Medians of ``--repeat`` runs, BLAS on one thread as in the library.

    python benchmarks/numerics_speed.py [--repeat 7] [--json out.json]

Targets (issue 13): simulate with F_tot on a warm system ≤ 5 ms for the listing protocol
(disc 1000 µm², default mesh, t = -300 … 1000 s, dt = 1 s); one fit of a 60-frame, 1-h
recording ≤ 0.1 s; the 9-combination selection ≤ 1 s. Uses the public API only, so the same
script times older versions (``PYTHONPATH=<old>/src``).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from test_fit_helpers import synthetic_curve  # noqa: E402

import optocell as oc  # noqa: E402
from optocell.fit.forward import build_trace  # noqa: E402
from optocell.fit.photoactivation import fit_curve  # noqa: E402
from optocell.fit.selection import select_models  # noqa: E402
from optocell.timecourse import energy_trace  # noqa: E402

DS = dict(sigma0_kPa=1.8, t_act_s=79.0, t_rel_s=416.0, tau_act_s=33.0, tau_rel_s=60.0)  # Table 3, disc 1000


def _median(fn, repeat: int) -> float:
    fn()  # warm
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--json", default=None, help="write the rows to this JSON file")
    a = ap.parse_args(argv)
    logging.basicConfig(level=logging.ERROR)
    rows = {}
    t = time.perf_counter()
    system = oc.build_system(oc.disc(1000), oc.Model(lp=3.75), motor="y")
    rows["build_system cold [s]"] = time.perf_counter() - t
    t = time.perf_counter()
    again = oc.build_system(oc.disc(1000), oc.Model(lp=3.75), motor="y")
    rows["build_system again [s]"] = time.perf_counter() - t
    rows["build_system again is the same System"] = again is system
    pa = oc.DoubleSigmoid(**DS)
    for law in ("kelvin-voigt", "elastic", "maxwell", "viscous"):
        proto = oc.Protocol(3.91, pa, law, t_start_s=-300, t_end_s=1000, dt_s=1)
        for wf in (True, False):
            key = f"simulate {law} listing protocol{' + F_tot' if wf else ''} [ms]"
            rows[key] = 1e3 * _median(lambda: oc.simulate(system, proto, with_force=wf), a.repeat)
            if wf:
                rows[f"  {law}: F_tot evaluation"] = str(oc.simulate(system, proto).info.get("force_evaluation"))
    # the issue-13 target protocol as specified: isotropic disc (build as in whole_process.py)
    iso = oc.build_system(oc.disc(1000), oc.Model(lp=3.75), motor="isotropic")
    proto = oc.Protocol(3.91, pa, "kelvin-voigt", t_start_s=-300, t_end_s=1000, dt_s=1)
    rows["simulate kelvin-voigt listing protocol, isotropic + F_tot [ms]"] = 1e3 * _median(
        lambda: oc.simulate(iso, proto), max(21, a.repeat))
    tc = oc.simulate(iso, proto)
    rows["  F_tot evaluation (certified bound, relative to max)"] = (
        f"{tc.info.get('force_evaluation')} ({tc.info.get('force_bound_relative', 0.0):.1e})")
    tg = np.arange(-600.0, 3000.0 + 1e-9, 1.0)
    sa = pa(tg)
    for law in ("kelvin-voigt", "maxwell"):
        rows[f"energy_trace {law} 1 h at 1 s [ms]"] = 1e3 * _median(lambda: energy_trace(system, law, tg, 3.91, sa),
                                                                    a.repeat)
    trace = build_trace("disc", 1000.0, 3.75, "y")
    curve, _ = synthetic_curve(trace, "kelvin-voigt", pa, 3.91, t_first=-600.0, t_last=2940.0, every=60.0, dt=1.0)
    rows["recording frames"] = len(curve.time_s)
    rows["fit kelvin-voigt + double-sigmoid, 60 frames / 1 h [s]"] = _median(
        lambda: fit_curve(curve, trace, "kelvin-voigt", "double-sigmoid", lp_um=3.75), a.repeat)
    rows["selection, 9 combinations, 60 frames / 1 h [s]"] = _median(
        lambda: select_models(curve, trace, lp_um=3.75), max(1, a.repeat // 3))
    for k, v in rows.items():
        print(f"{k:62s} {v:10.4g}" if isinstance(v, float) else f"{k:62s} {v}")
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
