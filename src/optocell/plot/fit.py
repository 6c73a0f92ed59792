"""Figures of the fits: one fit on its data, and the two panels of Fig. 4 (model selection).

Every function takes ``ax=None`` (or ``axes=None`` for multi-panel figures), creates a figure
when none is given (a bare ``matplotlib.figure.Figure``, rendered with Agg; pyplot is never
imported, so no GUI backend is touched), and returns the axes. matplotlib is imported lazily.
"""

from __future__ import annotations

import numpy as np

_LAW_COLORS = {"elastic": "tab:blue", "kelvin-voigt": "tab:red", "maxwell": "tab:green"}
_PROFILE_ORDER = ("rectangular", "exponential", "double-sigmoid")


def _new_axes(ax, nrows=1, ncols=1, figsize=(6.0, 4.0)):
    if ax is not None:
        return ax
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, constrained_layout=True)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return axes[0, 0] if nrows == ncols == 1 else axes


def plot_data(curve, ax=None, label=None, color="0.3"):
    """The measured curve with its std (or sem) band."""
    ax = _new_axes(ax)
    t, U = curve.time_s, curve.strain_energy_pJ
    band = curve.std_pJ if curve.std_pJ is not None else curve.sem_pJ
    if label is None:
        label = "data" + (" (mean ± std)" if curve.std_pJ is not None else " (± sem)" if curve.sem_pJ is not None else "")
    if band is not None:
        ax.fill_between(t, U - band, U + band, color=color, alpha=0.2, lw=0)
    ax.plot(t, U, "o", ms=3, color=color, label=label)
    ax.axvline(curve.pa_time_s, color="0.6", ls=":", lw=1)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("strain energy $U_s$ [pJ]")
    return ax


def plot_fit(fit, curve=None, ax=None, residuals=True):
    """A fit on top of its data; with ``residuals`` an inset-free second line in the legend
    gives σ_max and reduced χ²."""
    ax = _new_axes(ax)
    if curve is not None:
        plot_data(curve, ax=ax)
    else:
        ax.plot(fit.time_s, fit.data_pJ, "o", ms=3, color="0.3", label="data")
    color = _LAW_COLORS.get(fit.law, "tab:red")
    lab = f"{fit.law} + {fit.profile_name}"
    if residuals:
        lab += f" (σ_max {fit.sigma_max_kPa:.2f} kPa, χ²_red {fit.statistics['chi2_red']:.2g})"
    ax.plot(fit.t_grid_s, fit.model_grid_pJ, "-", color=color, lw=1.8, label=lab)
    ax.legend(fontsize=8, loc="best")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("strain energy $U_s$ [pJ]")
    return ax


def plot_stress(fit, ax=None, label=None, color=None):
    """The fitted PA stress σ_act(t) on the simulation grid."""
    ax = _new_axes(ax)
    ax.plot(fit.t_grid_s, fit.profile(fit.t_grid_s), "-", color=color or _LAW_COLORS.get(fit.law),
            label=label or fit.law)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(r"$\sigma_{act}$ [kPa]")
    return ax


def plot_fit_summary(fit, curve=None, axes=None):
    """Two panels: energy fit (left) and fitted stress profile (right)."""
    if axes is None:
        axes = _new_axes(None, 1, 2, figsize=(10.0, 4.0))[0]
    plot_fit(fit, curve, ax=axes[0])
    plot_stress(fit, ax=axes[1], label=f"{fit.profile_name}")
    axes[1].legend(fontsize=8)
    return axes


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


def figure_of(ax_or_axes):
    return np.asarray(ax_or_axes, dtype=object).ravel()[0].figure


def png_bytes(ax_or_axes, dpi: int = 120) -> bytes:
    """The figure holding ``ax_or_axes`` rendered to PNG (for writing later, atomically)."""
    import io

    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = figure_of(ax_or_axes)
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def save(ax_or_axes, path, dpi: int = 120):
    """Atomically save the figure holding ``ax_or_axes`` to ``path`` (PNG)."""
    from ..io.atomic import atomic_path

    data = png_bytes(ax_or_axes, dpi)
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return path
