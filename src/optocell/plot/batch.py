"""Figures of batch fits and parameter sweeps.

Every function takes ``ax=None`` (``axes=None`` for multi-panel figures), creates a bare
:class:`matplotlib.figure.Figure` (Agg; pyplot is never imported) when none is given, and
returns the axes. Inputs are plain row dicts (``cells.csv`` / ``sweep.csv`` rows).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["plot_parameter", "plot_parameter_distributions", "plot_sweep_vs", "plot_sweep_fig1",
           "plot_sweep_overview", "plot_contact_sheet", "contact_sheet_pages", "key_label",
           "CELLS_PER_PAGE"]


#: batch parameters and their axis labels
PARAM_LABELS = {
    "sigma_back_kPa": r"$\sigma_{back}$ [kPa]",
    "sigma0_kPa": r"$\sigma_0$ [kPa]",
    "sigma_max_kPa": r"$\sigma_{max}$ [kPa]",
    "t_act_s": r"$t_{act}$ [s]",
    "t_rel_s": r"$t_{rel}$ [s]",
    "tau_act_s": r"$\tau_{act}$ [s]",
    "tau_rel_s": r"$\tau_{rel}$ [s]",
}
_SHORT = {"baseline_strain_energy_pJ": "baseline", "peak_strain_energy_pJ": "peak",
          "baseline_total_force_nN": "baseline", "peak_total_force_nN": "peak"}
_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:gray",
           "tab:olive", "tab:cyan")


#: axis labels of sweep inputs (keys of sweep.csv); other keys: see :func:`key_label`
KEY_LABELS = {"area_um2": "cell area [µm²]", "lp_um": "$l_p$ [µm]", "sigma_back_kPa": r"$\sigma_{back}$ [kPa]",
              "sigma0_kPa": r"$\sigma_0$ [kPa]", "E_c_kPa": "$E_c$ [kPa]", "E_s_kPa": "$E_s$ [kPa]",
              "eta_c_kPa_s": r"$\eta_c$ [kPa·s]", "h_c_um": "$h_c$ [µm]", "h_s_um": "$h_s$ [µm]",
              "size_um": "pattern size [µm]", "arm_width_um": "arm width [µm]", "mesh_size_um": "mesh size [µm]",
              "t_act_s": "$t_{act}$ [s]", "tau_act_s": r"$\tau_{act}$ [s]", "k_a_nN_per_um": "$k_a$ [nN/µm]",
              "d_um": "bond spacing d [µm]", "L_c_um": "$L_c$ [µm]", "nu_c": r"$\nu_c$", "nu_s": r"$\nu_s$",
              "run": "run", "r0_over_lp": "$r_0/l_p$"}
_KEY_UNITS = (("_kPa_s", "kPa·s"), ("_nN_per_um", "nN/µm"), ("_um2", "µm²"), ("_kPa", "kPa"), ("_um", "µm"),
              ("_pJ", "pJ"), ("_nN", "nN"), ("_s", "s"))


def key_label(key: str) -> str:
    """A readable axis label with its unit for a table key (``sigma_back_kPa`` → σ_back [kPa])."""
    if key in KEY_LABELS:
        return KEY_LABELS[key]
    for suffix, unit in _KEY_UNITS:
        if key.endswith(suffix):
            return f"{key[:-len(suffix)].replace('_', ' ')} [{unit}]"
    return key.replace("_", " ")


def _new_axes(ax, nrows=1, ncols=1, figsize=(5.0, 3.8)):
    if ax is not None:
        return ax
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, constrained_layout=True)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    return axes[0, 0] if nrows == ncols == 1 else axes


def _float(v) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return float("nan")
    return f


# --------------------------------------------------------------------------- batch
def plot_parameter(rows, name: str, ax=None, conditions=None):
    """One fitted parameter per condition: every successful cell (jittered points) and mean ± std."""
    ax = _new_axes(ax)
    conds = list(conditions) if conditions is not None else list(dict.fromkeys(r["condition"] for r in rows))
    rng = np.random.default_rng(0)
    for i, c in enumerate(conds):
        v = np.array([_float(r.get(name)) for r in rows if r["condition"] == c and r.get("status") == "ok"])
        v = v[np.isfinite(v)]
        color = _COLORS[i % len(_COLORS)]
        if v.size:
            ax.plot(i + 0.12 * rng.uniform(-1, 1, v.size), v, "o", ms=4, alpha=0.6, color=color, mec="none")
            sd = v.std(ddof=1) if v.size > 1 else 0.0
            ax.errorbar(i + 0.3, v.mean(), yerr=sd, fmt="s", color="k", ms=4, capsize=3, lw=1)
    ax.set_xticks(range(len(conds)))
    ax.set_xticklabels(conds, rotation=30 if len(conds) > 3 else 0, ha="right" if len(conds) > 3 else "center")
    ax.set_xlim(-0.6, len(conds) - 0.4)
    ax.set_ylabel(PARAM_LABELS.get(name, name))
    return ax


def plot_parameter_distributions(rows, params=tuple(PARAM_LABELS), axes=None):
    """All fitted parameters per condition (one panel each) plus the ok/failed counts."""
    n = len(params) + 1
    ncols = 4
    nrows = int(math.ceil(n / ncols))
    if axes is None:
        axes = _new_axes(None, nrows, ncols, figsize=(3.2 * ncols, 2.8 * nrows))
    flat = np.asarray(axes).ravel()
    conds = list(dict.fromkeys(r["condition"] for r in rows))
    for ax, p in zip(flat, params):
        plot_parameter(rows, p, ax=ax, conditions=conds)
    ax = flat[len(params)]
    ok = [sum(1 for r in rows if r["condition"] == c and r.get("status") == "ok") for c in conds]
    bad = [sum(1 for r in rows if r["condition"] == c and r.get("status") != "ok") for c in conds]
    x = np.arange(len(conds))
    ax.bar(x, ok, color="tab:green", label="ok")
    ax.bar(x, bad, bottom=ok, color="tab:red", label="failed")
    ax.set_xticks(x)
    ax.set_xticklabels(conds, rotation=30 if len(conds) > 3 else 0, ha="right" if len(conds) > 3 else "center")
    ax.set_ylabel("cells")
    ax.legend(fontsize=8)
    for extra in flat[len(params) + 1:]:
        extra.set_visible(False)
    return axes


# --------------------------------------------------------------------------- sweep
def _col(rows, key):
    return np.array([_float(r.get(key)) for r in rows])


def plot_sweep_vs(rows, x: str, ys=("baseline_strain_energy_pJ", "peak_strain_energy_pJ"), ax=None,
                  group: str | None = None, ylabel: str | None = None, logx: bool = False):
    """Summary quantities ``ys`` against the input ``x``; one line per value of ``group``."""
    ax = _new_axes(ax)
    groups = [None] if group is None else list(dict.fromkeys(r.get(group) for r in rows))
    styles = ("-o", "--s", ":^", "-.v")
    for gi, g in enumerate(groups):
        sel = [r for r in rows if group is None or r.get(group) == g]
        xs = _col(sel, x)
        order = np.argsort(xs, kind="stable")
        first = None
        for yi, y in enumerate(ys):
            v = _col(sel, y)
            if not np.any(np.isfinite(v)):
                continue
            if first is not None and np.array_equal(v, first, equal_nan=True):
                continue  # e.g. peak == baseline in a static sweep
            first = v if first is None else first
            lab = _SHORT.get(y, y.replace("_", " "))
            if group is not None:
                gl = key_label(group)
                lab = f"{lab}, {gl} = {g:g}" if isinstance(g, (int, float)) else f"{lab}, {gl} = {g}"
            ax.plot(xs[order], v[order], styles[yi % len(styles)], color=_COLORS[gi % len(_COLORS)], ms=4,
                    label=lab, alpha=1.0 if yi == 0 else 0.75)
    ax.set_xlabel(key_label(x))
    ax.set_ylabel(ylabel or (key_label(ys[0]) if len(ys) == 1 else "value"))
    if logx:
        ax.set_xscale("log")
    ax.legend(fontsize=7)
    return ax


def plot_sweep_fig1(rows, axes=None, nu_c: float | None = None):
    """Fig. 1: FE baseline energy and force, normalised, on the analytic disc curves.

    ζ_FE = 2 Y_s U_s / (π (σ h_c)²) and β_FE = F_tot / (2π σ h_c l_p) against x = r0/l_p, with
    ζ(x) (Eq. 12) and β(x) (Eq. 14). The closed forms are for the isotropic motor; points of
    other motors are drawn hollow.
    """
    from ..analytic import beta, zeta

    if axes is None:
        axes = _new_axes(None, 1, 2, figsize=(9.0, 3.8))[0]
    discs = [r for r in rows if r.get("pattern") == "disc" and np.isfinite(_float(r.get("zeta_fe")))]
    x = _col(discs, "r0_over_lp")
    nu = nu_c if nu_c is not None else (float(np.nanmedian(_col(discs, "nu_c"))) if discs else 0.5)
    if not np.isfinite(nu):
        nu = 0.5
    lo = np.nanmin(x) if x.size else 0.1
    hi = np.nanmax(x) if x.size else 100.0
    xs = np.logspace(math.log10(max(lo / 3.0, 1e-3)), math.log10(max(hi * 3.0, lo * 10.0)), 200)
    iso = np.array([str(r.get("motor")) == "isotropic" for r in discs], dtype=bool)
    for ax, key, fn, lab in ((axes[0], "zeta_fe", zeta, r"$\zeta$"), (axes[1], "beta_fe", beta, r"$\beta$")):
        ax.plot(xs, fn(xs, nu), "-", color="k", lw=1.2, label=f"analytic (Eqs. {'12' if key == 'zeta_fe' else '14'}, ν={nu:g})")
        v = _col(discs, key)
        if np.any(iso):
            ax.plot(x[iso], v[iso], "o", color="tab:red", ms=5, label="FE, isotropic motor")
        if np.any(~iso):
            ax.plot(x[~iso], v[~iso], "o", mfc="none", color="tab:blue", ms=5, label="FE, other motor")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(r"$r_0 / l_p$ [–]")
        ax.set_ylabel(lab + " [–] (FE: normalised baseline)")
        ax.legend(fontsize=7)
    ax = np.atleast_1d(axes)[0]
    if ax.figure is not None and not ax.figure.texts:
        ax.figure.suptitle("discs: normalised FE baseline energy ζ and force β on the closed forms (Fig. 1)",
                           fontsize=9)
    return axes


def plot_sweep_overview(rows, swept=(), axes=None):
    """Baseline and peak energy (and force) against each swept numeric input."""
    swept = [k for k in swept if np.any(np.isfinite(_col(rows, k)))] or ["run"]
    n = len(swept)
    if axes is None:
        axes = _new_axes(None, 2, n, figsize=(4.2 * n, 6.4))
    axes = np.asarray(axes).reshape(2, n)
    for j, k in enumerate(swept):
        others = [o for o in swept if o != k and len(set(_col(rows, o))) > 1]
        group = others[0] if others else None
        plot_sweep_vs(rows, k, ("baseline_strain_energy_pJ", "peak_strain_energy_pJ"), ax=axes[0, j], group=group,
                      ylabel="strain energy $U_s$ [pJ]")
        plot_sweep_vs(rows, k, ("baseline_total_force_nN", "peak_total_force_nN"), ax=axes[1, j], group=group,
                      ylabel="total force $F_{tot}$ [nN]")
    return axes


# --------------------------------------------------------------------------- contact sheet
#: cells on one contact-sheet page (4 × 6 panels: readable at print size)
CELLS_PER_PAGE = 24
#: font size [pt] of the contact sheet's labels
SHEET_FONT_PT = 8.0


def contact_sheet_pages(rows, per_page: int = CELLS_PER_PAGE) -> list:
    """The cells (sorted by condition and cell id) in pages of ``per_page``."""
    rows = sorted(list(rows), key=lambda r: (str(r.get("condition")), str(r.get("cell_id"))))
    return [rows[i:i + per_page] for i in range(0, len(rows), per_page)] or [[]]


def plot_contact_sheet(rows, axes=None, ncols: int = 4, max_cells: int = CELLS_PER_PAGE, time_axis: str = "s",
                       page: str = ""):
    """One data-vs-fit panel per cell (a page of batch ``contact_sheet.png``), grouped by
    condition, labels of :data:`SHEET_FONT_PT` pt (readable printed), the model in the title.

    ``rows``: per-cell result dicts with ``cell_id``, ``condition``, ``status`` and ``curve``
    {time_s, strain_energy_pJ, model_strain_energy_pJ}; failed cells get an empty panel with
    the reason, cells with a systematic misfit a red title. At most ``max_cells`` panels (one
    page, :func:`contact_sheet_pages`); ``page``: e.g. "page 2 of 3" for the title.
    """
    from .common import time_axis as _time_axis
    from .fit import plot_cell_panel

    rows = sorted(list(rows)[:max_cells], key=lambda r: (str(r.get("condition")), str(r.get("cell_id"))))
    n = max(len(rows), 1)
    ncols = max(1, min(ncols, n))
    nrows = int(math.ceil(n / ncols))
    fs = SHEET_FONT_PT
    _, tlabel = _time_axis(time_axis)
    if axes is None:
        from .common import new_figure

        # fixed margins in inches, not constrained layout: the panels are all alike
        W, H = 2.9 * ncols + 0.3, 2.3 * nrows + 0.8
        fig, axes = new_figure(nrows, ncols, figsize=(W, H), squeeze=False)
        fig.subplots_adjust(left=0.7 / W, right=1 - 0.15 / W, bottom=0.55 / H, top=1 - 0.85 / H, wspace=0.45,
                            hspace=0.85)
        models = sorted({f"{r.get('model')} + {r.get('profile')}" for r in rows if r.get("model")})
        title = (f"batch fits ({', '.join(models) or 'no fitted cell'}): data (points) and model (line), "
                 f"strain energy [pJ] vs {tlabel}" + (f" · {page}" if page else ""))
        fig.suptitle(title, fontsize=fs + 1, x=0.01, ha="left", y=1 - 0.1 / H, va="top", wrap=True)
    flat = np.asarray(axes, dtype=object).ravel()
    for ax, r in zip(flat, rows):
        curve = r.get("curve") or {}
        title = f"{r.get('condition')}: {r.get('cell_id')}"
        if r.get("status") != "ok" or not curve:
            ax.text(0.5, 0.5, "failed\n" + str(r.get("reason", ""))[:60], ha="center", va="center", fontsize=fs,
                    transform=ax.transAxes, wrap=True)
            ax.set_title(title, fontsize=fs, color="tab:red", y=1.0)
            ax.set_xticks([])
            ax.set_yticks([])
            continue
        bad = any("systematic misfit" in str(w) for w in r.get("warnings") or [])
        chi = r.get("reduced_chi2")
        plot_cell_panel(curve["time_s"], curve["strain_energy_pJ"], curve.get("model_strain_energy_pJ"), ax=ax,
                        title=title + (f" χ²={chi:.2g}" if isinstance(chi, (int, float)) else ""), bad=bad,
                        pa_time_s=r.get("pa_time_s"), time_axis=time_axis, fontsize=fs)
    for ax in flat[len(rows):]:
        ax.set_visible(False)
    return axes
