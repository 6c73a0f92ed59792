"""Section 11: the FEniCS listing's protocol, and optocell beside the stored legacy FEniCS result.

Two protocols:

* **the benchmark's listing protocol** (benchmarks/README.md, section 1): the listing's
  set-up (isotropic disc 1000 µm², Kelvin-Voigt, backward Euler) with Table 3's Disc 1000 µm²
  parameters (l_p 3.75 µm, σ_back 3.91 kPa, double sigmoid), t = -300..1000 s, dt = 1 s, on the
  uniform 0.8 µm mesh that legacy FEniCS ran on. The stored FEniCS result (peak U_s, printed with
  6 digits in ``benchmarks/results/*.txt``) is the reference when the file is present (a source
  checkout); otherwise the row says so.
* **the listing as printed** (lines 76-162): σ_back 4 kPa, exponential PA with σ0 = 5 kPa,
  τ_act 30 s for 300 s, τ_rel 40 s, onset at 300 s + lag time 3 η_c/E_c = 330 s, dt = 15 s to
  T + lag = 1035 s, l_p = 4 µm. No FEniCS numbers of it are stored: ``computed`` rows. optocell
  starts from the static equilibrium under σ_back (the listing from u = 0, which it reaches within
  its 30 s lag time, τ_c = 10 s), so the baseline is Eq. 11's U_s.
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path

from .. import analytic
from ..activation import DoubleSigmoid, Exponential
from ..params import Model
from ..patterns import disc
from ..system import build_system
from ..timecourse import Protocol, simulate
from .base import DEFAULT_MESH, FENICS_MESH, Figure, SectionResult
from .rows import Expect, judge

__all__ = ["section11", "stored_fenics", "RESULTS_DIR"]

#: benchmarks/results of a source checkout (absent in an installed wheel)
RESULTS_DIR = Path(__file__).resolve().parents[3] / "benchmarks" / "results"
_PEAK = re.compile(r"peak U_s: optocell \(0\.8 µm mesh\) ([0-9.]+) pJ, FEniCS ([0-9.]+) pJ")


#: the stored run the README cites (tried first, so a new results file does not change the report)
STORED_FILE = "2026-12-15-whole-final.txt"


def stored_fenics(results_dir: Path = RESULTS_DIR):
    """``{"peak_pJ_text", "file", "sha256"}`` of the stored FEniCS comparison (:data:`STORED_FILE`,
    else the newest file that has one), or None."""
    if not results_dir.is_dir():
        return None
    files = sorted(results_dir.glob("*.txt"), key=lambda f: (f.name != STORED_FILE, [-ord(c) for c in f.name]))
    for f in files:
        data = f.read_bytes()
        m = _PEAK.search(data.decode("utf-8", "replace"))
        if m:
            return {"peak_pJ_text": m.group(2), "file": f"benchmarks/results/{f.name}",
                    "sha256": hashlib.sha256(data).hexdigest()}
    return None


def _benchmark_rows(stored):
    m = Model(lp=3.75)
    system = build_system(disc(1000.0), m, "isotropic", 0.8, mesh_grading=1.0)
    tc = simulate(system, Protocol(3.91, DoubleSigmoid(1.8, 79.0, 416.0, 33.0, 60.0), "kelvin-voigt", -300.0, 1000.0, 1.0))
    s = tc.summary()
    mesh = f"{FENICS_MESH}; optocell {system.n_dofs} DOFs; reduced model"
    ua = analytic.strain_energy_pJ(analytic.radius_from_area(1000.0), 3.75, 3.91)
    if stored is None:
        peak = judge("11", "peak U_s, listing protocol, vs legacy FEniCS [pJ]", None, s["peak_strain_energy_pJ"],
                     note="no stored FEniCS result in this installation (benchmarks/results/ is in the source checkout)",
                     mesh=mesh, figure="listing_timecourse.png")
    else:
        peak = judge("11", "peak U_s, listing protocol, vs legacy FEniCS [pJ]", stored["peak_pJ_text"],
                     s["peak_strain_energy_pJ"], mesh=mesh, figure="listing_timecourse.png",
                     note=f"'paper' column: legacy FEniCS (dolfin 2019) on the same mesh, {stored['file']}")
    rows = [
        judge("11", "baseline U_s, listing protocol [pJ]", None, s["baseline_strain_energy_pJ"],
              Expect(reference=ua, reference_name="Eq. 11", ref_tol=1e-3), mesh=mesh),
        peak,
        judge("11", "time of peak U_s, listing protocol [s]", None, s["peak_time_s"], mesh=mesh),
    ]
    return rows, tc


def _printed_listing_rows():
    m = Model(lp=4.0)
    lag = 3 * m.cell.tau_c
    prof = Exponential(5.0, 300.0, 30.0, 40.0, t0_s=300.0 + lag)
    system = build_system(disc(1000.0), m, "isotropic", None)
    tc = simulate(system, Protocol(4.0, prof, "kelvin-voigt", 0.0, 1005.0 + lag, 15.0))
    s = tc.summary()
    mesh = f"{DEFAULT_MESH}, {system.n_dofs} DOFs; reduced model, dt 15 s"
    ua = analytic.strain_energy_pJ(analytic.radius_from_area(1000.0), 4.0, 4.0)
    Ya_listing = 2.5e-3 / (50e-6 * 1e-6)  # listing line 44: k_a / (L lc0) [N/m³]
    return [
        judge("11", "baseline U_s, listing as printed [pJ]", None, s["baseline_strain_energy_pJ"],
              Expect(reference=ua, reference_name="Eq. 11", ref_tol=1e-3), mesh=mesh),
        judge("11", "peak U_s, listing as printed [pJ]", None, s["peak_strain_energy_pJ"], mesh=mesh,
              figure="listing_timecourse.png", note=f"+{100 * s['relative_increase']:.0f} % over the baseline"),
        judge("11", "time of peak U_s, listing as printed [s]", None, s["peak_time_s"], mesh=mesh,
              note="PA onset at 330 s"),
        judge("11", "Y_a in the listing, k_a/(L·l_c0) (line 44) [N/m³]", None, Ya_listing,
              note=f"Section 8 estimates Y_a = k_a/d² ≈ 2·10⁹ N/m³; the listing's is {Ya_listing / 2.5e9:.2g}× that "
                   "(unused there: l_p is given, line 92)"),
    ], tc


def _figure(tc_bench, tc_printed, stored) -> Figure:
    def draw():
        from ..plot.common import new_figure
        from ..plot.reproduce import plot_time_courses

        axes = new_figure(1, 2, figsize=(12.0, 4.3), layout="constrained")[1]
        ref = {} if stored is None else {"legacy FEniCS peak (stored)": float(stored["peak_pJ_text"])}
        plot_time_courses({"optocell, dt 1 s": (tc_bench.time_s, tc_bench.strain_energy_pJ)},
                          "Section 11: listing protocol (Table 3 Disc 1000 µm²)", ax=axes[0], hlines=ref)
        plot_time_courses({"optocell, dt 15 s": (tc_printed.time_s, tc_printed.strain_energy_pJ)},
                          "Section 11: the listing as printed (exponential PA)", ax=axes[1], onset_s=None)
        return axes

    return Figure("listing_timecourse.png", "Section 11 time courses", draw)


def section11() -> SectionResult:
    stored = stored_fenics()
    bench, tc_b = _benchmark_rows(stored)
    printed, tc_p = _printed_listing_rows()
    inputs = {"stored_fenics": stored}
    return SectionResult("11", "Section 11: the FEniCS listing's protocol", tuple(bench + printed),
                         (_figure(tc_b, tc_p, stored),), inputs=inputs,
                         notes=("The stored FEniCS result holds the peak only; its full time course agreed to "
                                "1.1e-12 (benchmarks/results/2026-12-15-full.txt, row a).",))
