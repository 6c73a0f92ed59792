"""Figures of ``optocell reproduce`` (issue 23): time courses per table, baselines, status overview.

Every function takes ``ax=None`` (a new one-panel figure) and returns the axes; units in the
labels, a title on every panel; no pyplot (:mod:`optocell.plot.common`).
"""

from __future__ import annotations

from .common import axes_or_new

__all__ = ["plot_time_courses", "plot_bars", "plot_status_counts"]


def plot_time_courses(curves: dict, title: str, ax=None, onset_s: float | None = 0.0, hlines: dict | None = None):
    """U_s(t) of several runs: ``curves`` = ``{label: (time_s, strain_energy_pJ)}``;
    ``hlines`` = ``{label: value_pJ}`` drawn dashed (e.g. a stored reference peak)."""
    ax = axes_or_new(ax, figsize=(6.5, 4.3))
    for label, (t, U) in curves.items():
        ax.plot(t, U, lw=1.2, marker="o" if len(t) < 100 else None, ms=3, label=label)
    for i, (label, v) in enumerate((hlines or {}).items()):
        ax.axhline(v, color=f"C{3 + i}", ls="--", lw=1, label=label)
    if onset_s is not None:
        ax.axvline(onset_s, color="0.6", lw=0.8)
    ax.set_xlabel("time [s]" if onset_s is None else "time after PA onset [s]")
    ax.set_ylabel("substrate strain energy U_s [pJ]")
    ax.set_title(title)
    ax.legend(frameon=False, fontsize=7)
    return ax


def plot_bars(values: dict, ylabel: str, title: str, ax=None):
    """One bar per ``{label: value}`` (e.g. the baseline U_s of Table 2's columns)."""
    ax = axes_or_new(ax, figsize=(6.5, 4.3))
    ax.bar(list(values), list(values.values()), color="0.55")
    for i, v in enumerate(values.values()):
        ax.annotate(f"{v:.3g}", (i, v), ha="center", va="bottom", fontsize=8)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.tick_params(axis="x", labelsize=8)
    return ax


def plot_status_counts(counts_by_section: dict, ax=None):
    """Stacked bars: rows per status (match, rounding, deviation, computed, failed) per section."""
    ax = axes_or_new(ax, figsize=(7.0, 4.0))
    colors = {"match": "C2", "rounding": "C0", "deviation": "C1", "computed": "0.6", "failed": "C3"}
    keys = list(counts_by_section)
    bottom = [0] * len(keys)
    for status, color in colors.items():
        vals = [counts_by_section[k].get(status, 0) for k in keys]
        ax.bar(keys, vals, bottom=bottom, color=color, label=status)
        bottom = [b + v for b, v in zip(bottom, vals)]
    ax.set_xlabel("section (--section)")
    ax.set_ylabel("rows [count]")
    ax.set_title("optocell reproduce: rows per status")
    ax.legend(frameon=False, fontsize=8)
    return ax
