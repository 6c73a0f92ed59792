"""Time-course figure (like Fig. 4): U_s(t) on top, σ_act(t) below."""

from __future__ import annotations

from .common import new_figure


def energy_figure(tc, path=None, axes=None):
    own = axes is None
    if own:  # fixed margins (inches) instead of tight_layout: one draw less (~40 ms of ~150)
        W, H = 7.0, 5.5
        fig, axes = new_figure(2, 1, figsize=(W, H), sharex=True,
                               gridspec_kw={"height_ratios": [2, 1], "left": 0.85 / W, "right": 1 - 0.2 / W,
                                            "bottom": 0.6 / H, "top": 1 - 0.4 / H, "hspace": 0.08})
    else:
        fig = axes[0].figure
    axes[0].plot(tc.time_s, tc.strain_energy_pJ, "k-", lw=1.5, label=f"{tc.protocol.law}")
    axes[0].set_ylabel("strain energy U_s [pJ]")
    axes[0].set_title(f"strain energy and active stress after PA ({tc.protocol.law})")
    axes[0].axvline(0.0, color="0.7", lw=0.8)
    axes[0].legend(frameon=False)
    axes[1].plot(tc.time_s, tc.sigma_act_kPa, "C3-", lw=1.2)
    axes[1].set_ylabel("σ_act [kPa]")
    axes[1].set_xlabel("time after PA onset [s]")
    if path is not None and not own:
        fig.tight_layout()
    if path is not None:
        from .common import save

        save(fig, path)
    return axes
