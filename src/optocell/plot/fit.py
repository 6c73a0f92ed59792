"""Figures of the fits: one fit on its data, and the two panels of Fig. 4 (model selection).

Every function takes ``ax=None`` (or ``axes=None`` for multi-panel figures), creates a figure
when none is given (a bare ``matplotlib.figure.Figure``, rendered with Agg; pyplot is never
imported, so no GUI backend is touched), and returns the axes. matplotlib is imported lazily.
"""

from __future__ import annotations

import numpy as np

from ..activation import PROFILE_NAMES
from ..laws import LAWS

__all__ = ["plot_data", "plot_fit", "plot_residuals", "plot_stress", "plot_fit_summary", "plot_cell_panel",
           "plot_selection_stress", "plot_selection_energy", "plot_selection"]

#: one colour per law, in name order (elastic blue, kelvin-voigt red, maxwell green, ...)
_LAW_COLORS = dict(zip(sorted(LAWS), ("tab:blue", "tab:red", "tab:green", "tab:purple", "tab:brown")))
_PROFILE_ORDER = PROFILE_NAMES


def _new_axes(ax, nrows=1, ncols=1, figsize=(6.0, 4.0)):
    if ax is not None:
        return ax
    from .common import new_figure

    _, axes = new_figure(nrows, ncols, figsize=figsize, squeeze=False, layout="constrained")
    return axes[0, 0] if nrows == ncols == 1 else axes


def _tx(time_axis, pa_time_s):
    from .common import time_axis as _t

    return _t(time_axis, pa_time_s)


def plot_data(curve, ax=None, label=None, color="0.3", time_axis: str = "s"):
    """The measured curve with its std (or sem) band (``time_axis``: s, min or pa)."""
    ax = _new_axes(ax)
    tx, tlabel = _tx(time_axis, curve.pa_time_s)
    t, U = tx(curve.time_s), curve.strain_energy_pJ
    band = curve.std_pJ if curve.std_pJ is not None else curve.sem_pJ
    if label is None:
        label = "data" + (" (mean ± std)" if curve.std_pJ is not None else " (± sem)" if curve.sem_pJ is not None else "")
    if band is not None:
        ax.fill_between(t, U - band, U + band, color=color, alpha=0.2, lw=0)
    ax.plot(t, U, "o", ms=3, color=color, label=label)
    ax.axvline(tx(curve.pa_time_s), color="0.6", ls=":", lw=1)
    ax.set_xlabel(tlabel)
    ax.set_ylabel("strain energy $U_s$ [pJ]")
    return ax


def _quality(fit) -> str:
    """χ²_red with error bars; RSS/dof [pJ²] (unweighted) without."""
    st = fit.statistics
    if st.get("weighted") is False:
        return f"RSS/dof {st['chi2_red']:.2g} pJ² (unweighted)"
    return f"χ²_red {st['chi2_red']:.2g}"


def plot_fit(fit, curve=None, ax=None, residuals=True, time_axis: str = "s"):
    """A fit on top of its data; with ``residuals`` the legend gives σ_max and reduced χ². The
    baseline model (no PA; with the fitted drift when there is one) is drawn dashed."""
    ax = _new_axes(ax)
    tx, tlabel = _tx(time_axis, fit.pa_time_s)
    if curve is not None:
        plot_data(curve, ax=ax, time_axis=time_axis)
    else:
        ax.plot(tx(fit.time_s), fit.data_pJ, "o", ms=3, color="0.3", label="data")
    color = _LAW_COLORS.get(fit.law, "tab:red")
    lab = f"{fit.law} + {fit.profile_name}"
    if fit.pulse_onsets_s:
        lab += f" × {len(fit.pulse_onsets_s)} pulses"
    if residuals:
        lab += f" (σ_max {fit.sigma_max_kPa:.2f} kPa, {_quality(fit)})"
    ax.plot(tx(fit.t_grid_s), fit.model_grid_pJ, "-", color=color, lw=1.8, label=lab)
    if fit.baseline_grid_pJ is not None:
        blab = "baseline model"
        if fit.drift is not None:
            d = fit.drift
            blab += f" + drift {60 * d.slope_pJ_per_s:+.3g} ± {60 * d.stderr_pJ_per_s:.2g} pJ/min"
        ax.plot(tx(fit.t_grid_s), fit.baseline_grid_pJ, "--", color=color, lw=1.0, alpha=0.8, label=blab)
    for t0 in (fit.pulse_onsets_s or ())[1:]:
        ax.axvline(tx(t0), color="0.75", ls=":", lw=0.8)
    ax.legend(fontsize=8, loc="best")
    ax.set_xlabel(tlabel)
    ax.set_ylabel("strain energy $U_s$ [pJ]")
    return ax


def plot_residuals(fit, ax=None, time_axis: str = "s"):
    """Residuals data - model [pJ] in time, with the ±2σ band of the per-point uncertainty (or,
    without std/sem, of the noise estimate √(RSS/dof)) and the runs-test / lag-1 summary (red
    when the misfit is systematic)."""
    ax = _new_axes(ax, figsize=(6.0, 2.0))
    tx, tlabel = _tx(time_axis, fit.pa_time_s)
    r = fit.residual_pJ
    t = tx(fit.time_s)
    noise = fit.statistics.get("noise_estimate_pJ")
    if fit.sigma_pJ is not None:
        s = np.asarray(fit.sigma_pJ, float)
        ax.fill_between(t, -2 * s, 2 * s, color="0.85", lw=0, label="±2σ (data uncertainty)")
    elif noise:
        ax.fill_between(t, -2 * noise, 2 * noise, color="0.85", lw=0, label="±2σ (noise estimate √(RSS/dof))")
        ax.legend(fontsize=7, loc="upper right")
    ax.axhline(0.0, color="0.4", lw=0.8)
    d = fit.diagnostics
    bad = d is not None and d.systematic
    ax.plot(t, r, "o-", ms=2.5, lw=0.6, color="tab:red" if bad else "0.2")
    ax.axvline(tx(fit.pa_time_s), color="0.6", ls=":", lw=1)
    if d is not None and getattr(d, "exact", False):
        ax.set_title("exact fit: residuals at round-off level", fontsize=8, color="0.3", loc="left")
    elif d is not None:
        txt = (f"runs {d.runs} (expected {d.expected_runs:.1f}, p = {d.runs_p:.2g}); lag-1 r = "
               f"{d.lag1_autocorrelation:+.2f}" + ("  SYSTEMATIC MISFIT" if bad else ""))
        ax.set_title(txt, fontsize=8, color="tab:red" if bad else "0.3", loc="left")
    ax.set_xlabel(tlabel)
    ax.set_ylabel("residual [pJ]")
    return ax


def plot_stress(fit, ax=None, label=None, color=None, time_axis: str = "s"):
    """The fitted PA stress σ_act(t) on the simulation grid."""
    ax = _new_axes(ax)
    tx, tlabel = _tx(time_axis, fit.pa_time_s)
    ax.plot(tx(fit.t_grid_s), fit.profile(fit.t_grid_s), "-", color=color or _LAW_COLORS.get(fit.law),
            label=label or fit.law)
    ax.set_xlabel(tlabel)
    ax.set_ylabel(r"$\sigma_{act}$ [kPa]")
    return ax


def plot_fit_summary(fit, curve=None, axes=None, headline: str = "", context: str = "", time_axis: str = "s"):
    """fit.png: energy data and model (top left), residuals (bottom left), fitted stress
    profile (right). ``axes``: three axes (energy, residuals, stress); ``context``: the data
    file, pattern and l_p (a title line); ``time_axis``: s, min or pa. Returns the axes."""
    own = axes is None
    if own:
        from .common import new_figure

        # fixed margins (inches) instead of constrained layout: the solver's extra draw pass was
        # ~20 % of drawing fit.png, which a warm `optocell fit --out` waits for
        W, H = 11.0, 5.2
        fig, _ = new_figure(1, 1, figsize=(W, H))
        fig.clear()
        gs = fig.add_gridspec(2, 2, height_ratios=(3, 1.3), width_ratios=(1.6, 1), left=0.75 / W,
                              right=1 - 0.15 / W, bottom=0.55 / H, top=1 - 0.75 / H, wspace=0.2,
                              hspace=0.5)
        a_e = fig.add_subplot(gs[0, 0])
        axes = [a_e, fig.add_subplot(gs[1, 0], sharex=a_e), fig.add_subplot(gs[:, 1])]
    plot_fit(fit, curve, ax=axes[0], time_axis=time_axis)
    plot_residuals(fit, ax=axes[1], time_axis=time_axis)
    where = " (inside the PA region)" if fit.local_pa else ""
    plot_stress(fit, ax=axes[2], label=f"{fit.profile_name}{where}", time_axis=time_axis)
    axes[2].legend(fontsize=8)
    axes[2].set_title("fitted PA stress", fontsize=9)
    title = f"{fit.law} + {fit.profile_name}: σ_back {fit.sigma_back_kPa:.3g} kPa, σ_max {fit.sigma_max_kPa:.3g} kPa"
    lines = [x for x in (context, headline) if x]
    if own and lines:
        axes[0].figure.suptitle("\n".join(lines), fontsize=9, x=0.01, ha="left", y=0.995, va="top", wrap=True)
    axes[0].set_title(title, fontsize=9)
    return axes


def plot_cell_panel(time_s, data_pJ, model_pJ, ax=None, title: str = "", bad: bool = False, pa_time_s=None,
                    time_axis: str = "s", fontsize: float = 8.0):
    """One small data-vs-fit panel (the batch contact sheet)."""
    ax = _new_axes(ax, figsize=(2.9, 2.3))
    tx, tlabel = _tx(time_axis, pa_time_s)
    t = tx(time_s)
    ax.plot(t, data_pJ, "o", ms=2.0, color="0.35")
    if model_pJ is not None:
        ax.plot(t, model_pJ, "-", lw=1.2, color="tab:red")
    if pa_time_s is not None:
        ax.axvline(tx(pa_time_s), color="0.6", ls=":", lw=0.8)
    # y=1: the place matplotlib would find (no top ticks), without its per-axes layout search
    ax.set_title(title, fontsize=fontsize, color="tab:red" if bad else "black", y=1.0)
    ax.set_xlabel(tlabel, fontsize=fontsize, labelpad=1)
    ax.set_ylabel("U_s [pJ]", fontsize=fontsize, labelpad=1)
    ax.tick_params(labelsize=fontsize)
    ax.yaxis.get_offset_text().set_fontsize(fontsize)
    return ax


def plot_selection_stress(selection, axes=None, profiles=_PROFILE_ORDER):
    """Fig. 4A: the fitted stress profiles, one panel per profile shape, one curve per law."""
    profiles = [p for p in profiles if any(f.profile_name == p for f in selection.fits)]
    if axes is None:
        axes = _new_axes(None, 1, len(profiles), figsize=(4.0 * len(profiles), 3.2))[0]
    for ax, prof in zip(np.atleast_1d(axes), profiles):
        for f in selection.fits:
            if f.profile_name == prof:
                plot_stress(f, ax=ax, label=f"{f.law} (AIC {f.statistics['aic']:.1f})")
        ax.set_title(prof)
        ax.legend(fontsize=7)
    return axes


def plot_selection_energy(selection, curve, axes=None, profiles=_PROFILE_ORDER):
    """Fig. 4B: model energies of every law on top of the data mean with a shaded std."""
    profiles = [p for p in profiles if any(f.profile_name == p for f in selection.fits)]
    if axes is None:
        axes = _new_axes(None, 1, len(profiles), figsize=(4.0 * len(profiles), 3.2))[0]
    best = selection.best
    for ax, prof in zip(np.atleast_1d(axes), profiles):
        plot_data(curve, ax=ax, label="data")
        for f in selection.fits:
            if f.profile_name == prof:
                lw = 2.4 if f is best else 1.4
                ax.plot(f.t_grid_s, f.model_grid_pJ, "-", lw=lw, color=_LAW_COLORS.get(f.law),
                        label=f"{f.law}{' (best)' if f is best else ''}")
        ax.set_title(prof)
        ax.legend(fontsize=7)
    return axes


def plot_selection(selection, curve, axes=None):
    """Both Fig. 4 panels: row A stress profiles, row B energies on the data. Returns a 2×3 array."""
    n = len([p for p in _PROFILE_ORDER if any(f.profile_name == p for f in selection.fits)])
    if axes is None:
        axes = _new_axes(None, 2, n, figsize=(4.0 * n, 6.4))
    axes = np.asarray(axes).reshape(2, -1)
    plot_selection_stress(selection, axes=axes[0])
    plot_selection_energy(selection, curve, axes=axes[1])
    axes[0, 0].annotate("A", (0.0, 1.02), xycoords="axes fraction", fontweight="bold")
    axes[1, 0].annotate("B", (0.0, 1.02), xycoords="axes fraction", fontweight="bold")
    return axes
