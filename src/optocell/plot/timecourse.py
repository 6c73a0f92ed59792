"""Time-course figure (like Fig. 4): U_s(t) on top, σ_act(t) below."""

from __future__ import annotations

from .common import new_figure

__all__ = ["energy_figure"]


def energy_figure(tc, path=None, axes=None, time_axis: str = "pa", context: str = "", pa_time_s: float = 0.0):
    """energy.png: U_s(t) on top, σ_act(t) below. ``time_axis``: ``pa`` (seconds after the PA
    onset ``pa_time_s``, the default), ``s`` or ``min`` (the run's own times); ``context``: the
    pattern and l_p line of the title."""
    from .common import time_axis as _time_axis

    own = axes is None
    if own:  # fixed margins (inches) instead of tight_layout: one draw less (~40 ms of ~150)
        W, H = 7.0, 5.5
        top = 0.6 if context else 0.4
        fig, axes = new_figure(2, 1, figsize=(W, H), sharex=True,
                               gridspec_kw={"height_ratios": [2, 1], "left": 0.85 / W, "right": 1 - 0.2 / W,
                                            "bottom": 0.6 / H, "top": 1 - top / H, "hspace": 0.08})
    else:
        fig = axes[0].figure
    tx, tlabel = _time_axis(time_axis, pa_time_s)
    if time_axis == "pa":
        tlabel = "time after PA onset [s]"
    t = tx(tc.time_s)
    axes[0].plot(t, tc.strain_energy_pJ, "k-", lw=1.5, label=f"{tc.protocol.law}")
    axes[0].set_ylabel("strain energy $U_s$ [pJ]")
    title = f"strain energy and active stress after PA ({tc.protocol.law})"
    axes[0].set_title((context + "\n" if context else "") + title, fontsize=10)
    axes[0].axvline(float(tx(pa_time_s)), color="0.7", lw=0.8)
    axes[0].legend(frameon=False)
    axes[1].plot(t, tc.sigma_act_kPa, "C3-", lw=1.2)
    axes[1].set_ylabel(r"$\sigma_{act}$ [kPa]")
    axes[1].set_xlabel(tlabel)
    if path is not None and not own:
        fig.tight_layout()
    if path is not None:
        from .common import save

        save(fig, path)
    return axes
