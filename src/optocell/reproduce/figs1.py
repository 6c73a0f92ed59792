"""Fig. S1-style analyses on the shipped synthetic samples (``optocell analyze samples``).

The samples are made by the generators of :mod:`optocell.analysis.samples` with the arguments
``write_samples`` uses (same seeds), in memory. The displacement sample of the 1000 µm² disc is
built with the decay length the supplement prints for it in Fig. S1a (8.7 µm); the 500 and
1500 µm² fields are made the same way with the printed 5.6 and 12.0 µm. Those rows therefore
check that the Fig. S1a analysis recovers the printed λ from a field that has it (stated
tolerance 2 %: the 1 µm grid and the binning); they are not a measurement of cells. The other
analyses have no printed number: their rows check recovery of the samples' own truth.
"""

from __future__ import annotations

import math

from ..analysis import actin, adhesion, decay, energy
from ..analysis import samples as S
from .base import Figure, SectionResult
from .rows import Expect, judge

__all__ = ["section_s1", "PRINTED_DECAY_UM"]

#: Fig. S1a: exponential-fit decay lengths printed per disc area [µm² → µm]
PRINTED_DECAY_UM = {500.0: "5.6", 1000.0: "8.7", 1500.0: "12.0"}


def _decay_rows():
    rows, shown = [], None
    for area, text in PRINTED_DECAY_UM.items():
        lam = float(text)
        x, y, ux, uy = S.displacement_field(area_um2=area, decay_length_um=lam, noise_um=0.002)
        res = decay.analyze_decay(decay.grid_from_points(x, y, ux, uy), decay.disc_outline(area))
        shown = res if area == 1000.0 else shown
        rows.append(judge("S1", f"Fig. S1a decay length λ (exp fit), {area:g} µm² disc [µm]", text, res.decay_length_um,
                          Expect(rel_tol=0.02), figure="s1_decay.png" if area == 1000.0 else None,
                          note="synthetic field made with the printed λ (shipped sample for 1000 µm²); 2 % recovery tolerance"))
        rows.append(judge("S1", f"Fig. S1b half-max distance, {area:g} µm² disc [µm]", None, res.half_max_um,
                          Expect(reference=lam * math.log(2), reference_name="λ ln 2 of the sample", ref_tol=0.02)))
    return rows, shown


def _energy_rows():
    res = energy.analyze_energy(energy.table_from_records(S.energy_records()), 0.0)
    tukey = {(t["a"], t["b"]): t["p"] for t in res.tukey}
    inc = {c: v["relative_increase_mean"] for c, v in res.summary.items()}
    return [
        judge("S1", "Fig. S1g ANOVA p of the energy increase (disc, donut, hazard)", None, res.anova["p"],
              Expect(upper=0.05, bound_name="the sample's hazard responds half as much (truth 0.4/0.4/0.2)")),
        judge("S1", "Fig. S1g Tukey p, disc vs donut", None, tukey[("disc", "donut")],
              Expect(lower=0.05, bound_name="S1g: only the hazard differs; disc and donut do not")),
        judge("S1", "Fig. S1f relative increase, hazard / disc (means)", None, inc["hazard"] / inc["disc"],
              Expect(upper=1.0, bound_name="the hazard is less efficient (S1g)")),
    ]


def _image_rows():
    img = S._to_uint16(S.fibre_image((256, 256), 30.0, kappa=4.0))
    a = actin.analyze_actin(img, S.disc_mask((256, 256), 110.0))
    vin, cell, blobs = S.vinculin_image()
    ad = adhesion.analyze_adhesion(vin, cell, 0.2)
    return [
        judge("S1", "Fig. S1e actin order parameter of the sample", None, a.order_parameter,
              Expect(reference=S.nominal_order(4.0), reference_name="nominal order I1(κ)/I0(κ), κ = 4", ref_tol=0.05)),
        judge("S1", "Fig. S1e mean fibre angle of the sample [deg]", None, a.mean_angle_deg,
              Expect(reference=30.0, reference_name="the sample's 30°", ref_tol=0.01)),
        judge("S1", "Fig. S1d adhesion area of the sample [µm²]", None, ad.area_um2,
              Expect(reference=float(blobs.sum()) * 0.04, reference_name="the sample's blob area", ref_tol=0.01)),
    ]


def section_s1() -> SectionResult:
    d_rows, shown = _decay_rows()
    rows = d_rows + _energy_rows() + _image_rows()

    def draw():
        from ..plot.analysis import plot_decay

        ax = plot_decay(shown)
        ax.set_title("Fig. S1a: decay around the 1000 µm² disc (synthetic sample, λ 8.7 µm)")
        return ax

    return SectionResult("S1", "Fig. S1 analyses on the shipped synthetic samples", tuple(rows),
                         (Figure("s1_decay.png", "Fig. S1a decay profile", draw),),
                         inputs={"samples": "optocell.analysis.samples generators, write_samples' arguments"})
