"""Tables 2-4: baseline U_s and the PA time course of every column, σ_max from Eq. 34.

Every column is the paper preset of the same name (:mod:`optocell.presets`: Kelvin-Voigt,
double sigmoid, motor σ_yy on discs and Eq. 31 on the hazard, t = -300..1000 s, dt = 1 s), i.e.
exactly what ``optocell simulate --preset NAME`` computes, on the default mesh with the reduced
model. The paper prints no U_s for these columns (the curves are in the main text), so baseline,
peak and time of peak are ``computed`` rows; σ_max is printed and recomputed from the printed
double-sigmoid parameters (:attr:`optocell.activation.DoubleSigmoid.sigma_max_kPa`).

Documented σ_max deviations (expected values from ``optocell/activation.py``): Table 4 Disc
150/200 ms and Hazard 10/20/50 ms. For each, the row's note says whether the one-decimal rounding
of the printed σ0 can explain it (σ_max scales with σ0: σ0 ± 0.05 kPa gives an interval).
"""

from __future__ import annotations

from .. import presets
from ..params import Model
from ..patterns import disc, hazard
from ..system import build_system
from ..timecourse import Protocol, simulate
from .base import DEFAULT_MESH, Figure, SectionResult
from .rows import Expect, half_unit, judge

__all__ = ["table2", "table3", "table4", "SIGMA_MAX_DEVIATIONS", "time_course"]

#: preset → optocell's σ_max [kPa] as documented in optocell.activation (its printed digits)
SIGMA_MAX_DEVIATIONS = {"disc-pulse-150ms": "1.84", "disc-pulse-200ms": "1.75", "hazard-pulse-10ms": "0.50",
                        "hazard-pulse-20ms": "0.61", "hazard-pulse-50ms": "0.79"}
_T3 = ("disc500", "disc1000", "disc1500", "hazard")
_T4 = tuple(f"{p}-pulse-{ms}ms" for p in ("disc", "hazard") for ms in (10, 20, 50, 100, 150, 200))
_TC_CACHE: dict = {}


def _label(p: dict) -> str:
    return p["source"].split(", ", 1)[-1]


def time_course(name: str):
    """``(preset dict, TimeCourse)`` of a preset, as ``optocell simulate --preset NAME`` runs it."""
    if name not in _TC_CACHE:
        p = presets.get(name)
        pattern = disc(p["area_um2"]) if p["pattern"] == "disc" else hazard(p["area_um2"])
        system = build_system(pattern, Model(lp=p["lp_um"]), p["motor"], None)
        prot = Protocol(p["sigma_back_kPa"], presets.profile(name), p["model"], -300.0, 1000.0, 1.0)
        _TC_CACHE[name] = (p, simulate(system, prot), system.n_dofs)
    return _TC_CACHE[name]


def _sigma_max_row(section: str, name: str, p: dict, smax: float):
    printed = f"{p['sigma_max_kPa_printed']:.1f}"
    ratio = smax / p["sigma0_kPa"]
    lo, hi = ratio * (p["sigma0_kPa"] - 0.05), ratio * (p["sigma0_kPa"] + 0.05)
    h = half_unit(printed)
    explained = lo <= p["sigma_max_kPa_printed"] + h and hi >= p["sigma_max_kPa_printed"] - h
    why = (f"σ0 printed {p['sigma0_kPa']:.1f} ± 0.05 kPa gives σ_max {lo:.3f}-{hi:.3f} kPa, which "
           + ("reaches" if explained else "does not reach") + f" the printed {printed} ± {h:g}: "
           + ("explained by the rounding of σ0" if explained else "not explained by rounding"))
    exp = Expect(deviation=f"Eq. 34 from the printed parameters gives {smax:.3f} kPa; {why}",
                 expected=SIGMA_MAX_DEVIATIONS.get(name))
    return judge(section, f"σ_max, Eq. 34, {_label(p)} [kPa]", printed, smax, exp,
                 note=f"σ0 {p['sigma0_kPa']:g}, t_act {p['t_act_s']:g}, t_rel {p['t_rel_s']:g}, "
                      f"τ_act {p['tau_act_s']:g}, τ_rel {p['tau_rel_s']:g} (as printed)")


def _pa_rows(section: str, name: str, fig: str) -> list:
    p, tc, ndofs = time_course(name)
    s = tc.summary()
    mesh = f"{DEFAULT_MESH}, {ndofs} DOFs; reduced model, dt 1 s"
    lab = _label(p)
    return [
        _sigma_max_row(section, name, p, s["sigma_max_kPa"]),
        judge(section, f"peak U_s, {lab} [pJ]", None, s["peak_strain_energy_pJ"], figure=fig, mesh=mesh,
              note=f"baseline {s['baseline_strain_energy_pJ']:.4g} pJ, +{100 * s['relative_increase']:.0f} %"),
        judge(section, f"time of peak U_s after PA, {lab} [s]", None, s["peak_time_s"], mesh=mesh),
    ]


def _curves_figure(name: str, title: str, groups: dict) -> Figure:
    def draw():
        from ..plot.common import new_figure
        from ..plot.reproduce import plot_time_courses

        axes = new_figure(1, len(groups), figsize=(6.5 * len(groups), 4.3), squeeze=False, layout="constrained")[1][0]
        for ax, (panel, names) in zip(axes, groups.items()):
            curves = {}
            for n in names:
                p, tc, _ = time_course(n)
                curves[_label(p).replace("Table 4, ", "")] = (tc.time_s, tc.strain_energy_pJ)
            plot_time_courses(curves, f"{title}{': ' + panel if panel else ''}", ax=ax)
        return axes

    return Figure(name, title, draw)


def table2() -> SectionResult:
    rows, values = [], {}
    for name in _T3:
        p, tc, ndofs = time_course(name)
        U = tc.summary()["baseline_strain_energy_pJ"]
        values[_label(p)] = U
        rows.append(judge("T2", f"baseline U_s, {_label(p)} [pJ]", None, U, figure="table2_baseline.png",
                          mesh=f"{DEFAULT_MESH}, {ndofs} DOFs",
                          note=f"l_p {p['lp_um']:g} µm, σ_back {p['sigma_back_kPa']:g} kPa, motor {p['motor']}"))

    def draw():
        from ..plot.reproduce import plot_bars

        return plot_bars(values, "baseline strain energy U_s [pJ]", "Table 2: baseline U_s of every column (σ_back)")

    return SectionResult("T2", "Table 2: baseline fits (l_p, σ_back) and their U_s", tuple(rows),
                         (Figure("table2_baseline.png", "Table 2 baseline U_s", draw),),
                         inputs={n: presets.get(n) for n in _T3})


def table3() -> SectionResult:
    rows = [r for n in _T3 for r in _pa_rows("T3", n, "table3_timecourses.png")]
    fig = _curves_figure("table3_timecourses.png", "Table 3 (100 ms PA)", {"": _T3})
    return SectionResult("T3", "Table 3: PA fits, 100 ms pulse", tuple(rows), (fig,),
                         inputs={n: presets.get(n) for n in _T3})


def table4() -> SectionResult:
    rows = [r for n in _T4 for r in _pa_rows("T4", n, "table4_timecourses.png")]
    fig = _curves_figure("table4_timecourses.png", "Table 4 (long opto protocol)",
                         {"disc": _T4[:6], "hazard": _T4[6:]})
    notes = ("Table 4 gives no baseline: l_p and σ_back are those of Table 2's Disc 1000 µm² / Hazard columns and "
             "the disc is 1000 µm² (assumptions of the presets).",)
    return SectionResult("T4", "Table 4: PA fits, long opto protocol (10-200 ms pulses)", tuple(rows), (fig,),
                         notes=notes, inputs={n: presets.get(n) for n in _T4})
