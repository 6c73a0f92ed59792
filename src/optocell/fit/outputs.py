"""What a fit writes (``optocell fit --out``, the demo's fit folder): fit.json, fit.csv, fit.png
and, with a model selection, selection.csv and selection.png. Built in memory first, then
every file written atomically (see docs/formats.md for the keys and columns).

Headline: without a selection, the requested fit; with one, the AIC winner (lowest AIC of all
combinations), and the record says so (``headline.source``); the requested fit is kept under
``requested_fit`` when it is not the winner.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import numpy as np

__all__ = ["headline", "fit_columns", "fit_document", "fit_figures", "figure_context", "write_fit_outputs"]


def headline(fit, selection=None) -> tuple:
    """``(fit shown as the result, description)``: the AIC winner when there is a selection."""
    if selection is None:
        return fit, {"source": "requested", "model": fit.law, "profile": fit.profile_name,
                     "text": f"{fit.law} + {fit.profile_name} (requested)"}
    best = selection.best
    same = best.law == fit.law and best.profile_name == fit.profile_name
    text = (f"AIC winner of {len(selection.fits)} combinations (--select): {best.law} + {best.profile_name}"
            + ("" if same else f"; requested {fit.law} + {fit.profile_name} ranks "
               f"{_rank(selection, fit)} of {len(selection.fits)}"))
    return best, {"source": "aic-winner", "model": best.law, "profile": best.profile_name, "text": text,
                  "requested": {"model": fit.law, "profile": fit.profile_name}}


def _rank(selection, fit) -> int:
    for i, f in enumerate(selection.fits):
        if f.law == fit.law and f.profile_name == fit.profile_name:
            return i + 1
    return 0


def fit_columns(curve, fit) -> dict:
    """fit.csv: data, weights, model, residual, σ_act and the baseline model (with drift)."""
    cols = {"time_s": curve.time_s, "strain_energy_pJ": curve.strain_energy_pJ}
    if curve.sigma_pJ is not None:
        cols["weight_sigma_pJ"] = curve.sigma_pJ
    cols["model_strain_energy_pJ"] = fit.model_pJ
    cols["residual_pJ"] = fit.residual_pJ
    cols["sigma_act_kPa"] = np.asarray(fit.profile(curve.time_s), float)
    if fit.baseline_grid_pJ is not None:
        cols["baseline_model_pJ"] = np.interp(curve.time_s, fit.t_grid_s, fit.baseline_grid_pJ)
    return cols


def fit_document(fit, curve, settings: dict, selection=None, decay=None, versions: Optional[dict] = None) -> dict:
    """fit.json: the headline's contract keys, the settings, the full fit record and the data's
    provenance (file name, sha256, conversions)."""
    head, desc = headline(fit, selection)
    doc = {"command": "fit", **head.contract(), "model": head.law, "profile": head.profile_name,
           "headline": desc}
    doc.update(settings)
    doc["fit"] = head.to_dict()
    if head is not fit:
        doc["requested_fit"] = fit.to_dict()
    doc["data"] = curve.describe()
    doc["decay"] = None if decay is None else decay.to_dict()
    if selection is not None:
        doc["selection"] = selection.to_dict()
    doc["software"] = versions
    return doc


def figure_context(data_name: str, geometry: dict, lp_um, lp_source: str) -> str:
    """The line a fit figure names what it shows: file, pattern (and area), l_p and its source."""
    pat = geometry.get("pattern", "?")
    if geometry.get("pattern_file") or geometry.get("pattern_image"):
        pat += f" from {Path(geometry.get('pattern_file') or geometry.get('pattern_image')).name}"
    area = geometry.get("area_um2")
    lp = f"l_p {lp_um:.4g} µm ({lp_source})" if lp_um is not None else "l_p ?"
    return f"{data_name} · pattern {pat}" + (f" ({area:.4g} µm²)" if area else "") + f" · {lp}"


def fit_figures(fit, curve, selection=None, context: str = "", time_axis: str = "s") -> dict:
    """``{"fit.png": bytes, ["selection.png": bytes]}`` (the headline fit in fit.png);
    ``context``: the file, pattern and l_p line of the title (:func:`figure_context`);
    ``time_axis``: ``s``, ``min`` or ``pa`` (seconds relative to the PA onset)."""
    from ..plot.fit import plot_fit_summary, plot_selection
    from ..plot.common import png_bytes

    head, desc = headline(fit, selection)
    out = {"fit.png": png_bytes(plot_fit_summary(head, curve, headline=desc["text"], context=context,
                                                 time_axis=time_axis))}
    if selection is not None:
        out["selection.png"] = png_bytes(plot_selection(selection, curve))
    return out


def write_fit_outputs(out, doc: dict, cols: dict, pngs: dict, selection=None) -> list:
    """Write everything into ``out`` (each file atomically); returns the paths written."""
    from ..atomicfile import atomic_path
    from ..io.jsoncsv import write_csv, write_json

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = [write_json(out / "fit.json", doc), write_csv(out / "fit.csv", cols)]
    if selection is not None:
        written.append(write_csv(out / "selection.csv", selection.columns()))
    for name, data in pngs.items():
        with atomic_path(out / name) as tmp:
            tmp.write_bytes(data)
        written.append(out / name)
    return written
