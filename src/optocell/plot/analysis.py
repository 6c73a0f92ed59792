"""Plots of the Fig. S1 analyses. Every function takes ``ax=None`` and returns the axes.

matplotlib is imported lazily; without an ``ax`` a new :class:`matplotlib.figure.Figure`
(Agg canvas, no pyplot, no global backend change) is created. Save with
:func:`optocell.plot.common.save`.
"""

from __future__ import annotations

import numpy as np

from .common import axes_or_new

__all__ = ["plot_decay", "plot_groups", "plot_image_set", "plot_energy_increase", "plot_normalized_curves",
           "plot_actin_overlay", "plot_adhesion"]


def _axes(ax, figsize=(5.0, 3.8)):
    return axes_or_new(ax, figsize=figsize, layout="tight")


def plot_decay(result, ax=None):
    """|u| against signed distance from the edge (> 0 inside) with the exponential fit
    (inside, from the maximum inwards), the model fit when present and the half-max mark."""
    ax = _axes(ax)
    prof = result.profile
    d, u, s = prof.distance_um, prof.displacement_um, prof.std_um
    ax.errorbar(d, u, yerr=s, fmt="o", ms=3, lw=0.8, color="k", label="|u| (binned)")
    din = d[d >= result.peak_distance_um]
    if np.isfinite(result.decay_length_um):
        ax.plot(din, result.fit_curve(din), ":", color="C0", lw=2, label=f"exp fit λ = {result.decay_length_um:.2f} µm")
    if result.model_lp_um is not None and getattr(result, "model_func", None) is not None:
        dd = np.linspace(0, d.max(), 200)
        ax.plot(dd, result.model_amplitude_um * result.model_func(dd, result.model_lp_um), "--", color="C1", label=f"model l_p = {result.model_lp_um:.2f} µm")
    if np.isfinite(result.half_max_um):
        ax.axvline(result.peak_distance_um + result.half_max_um, color="C2", lw=1, label=f"half max {result.half_max_um:.2f} µm")
    ax.axvline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("distance from cell edge [µm] (> 0 inside)")
    ax.set_ylabel("substrate displacement |u| [µm]")
    ax.legend(fontsize=8)
    return ax


def plot_groups(groups: dict, ylabel: str = "", anova: dict | None = None, ax=None):
    """Strip + box plot of ``{condition: values}``; the ANOVA (F, p) in the title if given."""
    ax = _axes(ax)
    names = list(groups)
    data = [np.asarray(groups[n], float) for n in names]
    ax.boxplot(data, positions=range(1, len(names) + 1), widths=0.5, showfliers=False)
    rng = np.random.default_rng(0)
    for k, v in enumerate(data, start=1):
        ax.plot(k + rng.uniform(-0.12, 0.12, len(v)), v, "o", ms=4, alpha=0.7)
    ax.set_xticks(range(1, len(names) + 1))
    ax.set_xticklabels(names)
    ax.set_ylabel(ylabel)
    if anova:
        ax.set_title(f"ANOVA F = {anova['F']:.3g}, p = {anova['p']:.2g}", fontsize=9)
    return ax


def plot_image_set(result, ax=None, metric: str | None = None):
    """Per-cell image metric (order parameter, adhesion area, ...) by condition (Fig. S1d-e)."""
    m = metric or result.metric
    label = {"order_parameter": "actin order parameter [-]", "area_um2": "adhesion area [µm²]", "integrated_signal": "integrated vinculin signal [a.u.]"}
    return plot_groups(result.groups(m), label.get(m, m), result.anova if m == result.metric else None, ax=ax)


def plot_energy_increase(result, ax=None, metric: str | None = None):
    """Strip + box plot of a per-cell energy metric (default the analysis metric) by condition (Fig. S1g)."""
    m = metric or result.metric
    label = {"increase_pJ": "strain energy increase [pJ]", "relative_increase": "relative increase [-]", "baseline_pJ": "baseline energy [pJ]", "peak_pJ": "peak energy [pJ]"}
    return plot_groups(result.groups(m), label.get(m, m), result.anova if m == result.metric else None, ax=ax)


def plot_normalized_curves(result, ax=None):
    """Mean ± std of U(t)/U_baseline per condition (Fig. S1f); PA time marked."""
    ax = _axes(ax)
    for k, (cond, cv) in enumerate(result.curves.items()):
        ax.plot(cv.time_s, cv.mean, color=f"C{k}", label=f"{cond} (n={int(np.max(cv.n))})")
        ok = np.isfinite(cv.std)
        ax.fill_between(cv.time_s[ok], (cv.mean - cv.std)[ok], (cv.mean + cv.std)[ok], color=f"C{k}", alpha=0.2, lw=0)
    ax.axvline(result.pa_time_s, color="0.5", lw=0.8, ls="--")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("normalized strain energy U/U_baseline")
    ax.legend(fontsize=8)
    return ax


def plot_actin_overlay(image, result, ax=None, step: int | None = None):
    """Actin image with the local fibre directions (segment length ∝ coherence)."""
    ax = _axes(ax, (5.0, 5.0))
    img = np.asarray(image, float)
    H, W = img.shape
    ax.imshow(img, cmap="gray", origin="upper")
    step = step or max(int(max(H, W) / 32), 1)
    rr, cc = np.mgrid[step // 2 : H : step, step // 2 : W : step]
    th = result.theta_rad[rr, cc]
    c = result.coherence[rr, cc]
    keep = np.ones(rr.shape, bool) if result.mask is None else result.mask[rr, cc]
    L = 0.45 * step * c
    dx = L * np.cos(th)
    dy = -L * np.sin(th)  # y up → row down
    segs = np.stack([np.stack([cc - dx, rr - dy], -1), np.stack([cc + dx, rr + dy], -1)], axis=-2)[keep]
    from matplotlib.collections import LineCollection

    ax.add_collection(LineCollection(segs, colors="C1", linewidths=1.0))
    if result.mask is not None:
        ax.contour(result.mask.astype(float), levels=[0.5], colors="C0", linewidths=0.8)
    ax.set_title(f"order {result.order_parameter:.3f}, mean angle {result.mean_angle_deg:.1f}°", fontsize=9)
    ax.set_axis_off()
    return ax


def plot_adhesion(image, mask, result, ax=None):
    """Vinculin image with the cell mask and the thresholded adhesion pixels outlined."""
    ax = _axes(ax, (5.0, 5.0))
    ax.imshow(np.asarray(image, float), cmap="gray", origin="upper")
    ax.contour(np.asarray(mask, float), levels=[0.5], colors="C0", linewidths=0.8)
    if result.adhesions.any():
        ax.contour(result.adhesions.astype(float), levels=[0.5], colors="C3", linewidths=0.6)
    ax.set_title(f"adhesion area {result.area_um2:.4g} µm² ({result.threshold_method})", fontsize=9)
    ax.set_axis_off()
    return ax
