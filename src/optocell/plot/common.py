"""Shared plotting helpers (matplotlib is imported lazily, with the Agg backend)."""

from __future__ import annotations


def plt():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps", "cairo"):
        try:
            matplotlib.use("Agg")
        except Exception:  # pragma: no cover
            pass
    import matplotlib.pyplot as pyplot

    return pyplot


def axes_or_new(ax, **fig_kw):
    if ax is not None:
        return ax
    return plt().subplots(**fig_kw)[1]


def save(fig, path) -> None:
    """Save a figure atomically and close it."""
    from ..io.atomic import atomic_path

    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=130, bbox_inches="tight")
    plt().close(fig)
