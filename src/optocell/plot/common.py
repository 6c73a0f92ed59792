"""Shared plotting helpers: figures through matplotlib's object-oriented API, never pyplot.

A figure is a bare :class:`matplotlib.figure.Figure` with an Agg canvas attached: importing
``matplotlib.pyplot`` costs most of a second (and, without ``MPLBACKEND``, probes GUI
toolkits), touches global state (the backend, the figure manager) and keeps figures alive
until they are closed. The OO API does none of that; figures are freed with their last
reference. matplotlib itself is imported only when a figure is made.
"""

from __future__ import annotations

import io

__all__ = ["new_figure", "axes_or_new", "figure_of", "TIME_AXES", "time_axis", "MIN_FONT_PT", "texts_outside",
           "keep_text_inside", "DPI", "png_bytes", "save"]


def new_figure(nrows: int = 1, ncols: int = 1, figsize=(6.0, 4.0), squeeze: bool = True, **subplot_kw):
    """``(fig, axes)`` like ``pyplot.subplots`` on a bare Agg-backed Figure.

    Extra keywords go to :meth:`Figure.subplots` (``sharex``, ``gridspec_kw``, ...); a
    ``layout`` keyword ("constrained", "tight") goes to the Figure.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    layout = subplot_kw.pop("layout", None)
    fig = Figure(figsize=figsize, layout=layout)
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=squeeze, **subplot_kw)
    return fig, axes


def axes_or_new(ax, **fig_kw):
    """``ax`` itself, or the axes of a new one-panel figure."""
    if ax is not None:
        return ax
    return new_figure(**fig_kw)[1]


def figure_of(ax_or_axes):
    """The Figure holding an Axes, an array/list of Axes, or a Figure."""
    import numpy as np

    obj = ax_or_axes
    if isinstance(obj, (list, tuple)) or type(obj).__name__ == "ndarray":
        obj = np.asarray(obj, dtype=object).ravel()[0]
    return obj if hasattr(obj, "savefig") else obj.figure


def _ensure_canvas(fig) -> None:
    from matplotlib.backend_bases import FigureCanvasBase

    if getattr(fig, "canvas", None) is None or type(fig.canvas) is FigureCanvasBase:
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        FigureCanvasAgg(fig)


#: time axes of the fit/simulate/batch figures (--time-axis)
TIME_AXES = ("s", "min", "pa")


def time_axis(kind: str = "s", pa_time_s: float = 0.0):
    """``(t_s -> x, axis label)`` for a time axis in seconds (``s``), minutes (``min``) or
    seconds relative to the PA onset (``pa``)."""
    import numpy as np

    kind = (kind or "s").strip().lower()
    pa = float(pa_time_s or 0.0)
    if kind == "min":
        return (lambda t: np.asarray(t, float) / 60.0), "time [min]"
    if kind == "pa":
        return (lambda t: np.asarray(t, float) - pa), "time since PA onset [s]"
    if kind != "s":
        raise ValueError(f"time_axis: must be one of {', '.join(TIME_AXES)}, got {kind!r}")
    return (lambda t: np.asarray(t, float)), "time [s]"


#: smallest font size [pt] a label is shrunk to before the figure is enlarged instead
MIN_FONT_PT = 7.0


def texts_outside(fig, tol_px: float = 0.5, drawn_already: bool = False) -> list:
    """The visible, non-empty text artists of ``fig`` whose drawn extent leaves the canvas
    (``[(text, extent)]``; the figure is laid out first unless ``drawn_already``: its canvas
    was just drawn, at the size and DPI it is checked at)."""
    from matplotlib.text import Text

    _ensure_canvas(fig)
    if not drawn_already:
        fig.draw_without_rendering()  # layout and text extents, no pixels (a fraction of a full draw)
    r = fig.canvas.get_renderer()
    W, H = fig.canvas.get_width_height()
    ticks, drawn = set(), set()  # tick labels: only those of the ticks an axis draws
    for ax in fig.axes:
        for axis in ax._axis_map.values():
            for tk in axis.get_major_ticks() + axis.get_minor_ticks():
                ticks.update((id(tk.label1), id(tk.label2)))
            for tk in axis._update_ticks():
                drawn.update(id(lab) for lab in (tk.label1, tk.label2) if lab.get_visible())
    out = []
    for t in fig.findobj(Text):
        if not t.get_visible() or not t.get_text().strip() or t.figure is None:
            continue
        if id(t) in ticks and id(t) not in drawn:
            continue
        if t.axes is not None and not t.axes.get_visible():
            continue
        bb = t.get_window_extent(renderer=r)
        if bb.x0 < -tol_px or bb.y0 < -tol_px or bb.x1 > W + tol_px or bb.y1 > H + tol_px:
            out.append((t, bb))
    return out


def keep_text_inside(fig) -> None:
    """Make every label of ``fig`` readable on its canvas: a text that leaves it is wrapped at
    the figure's width, then shrunk (down to :data:`MIN_FONT_PT`), and if it still does not fit
    the figure is enlarged around its content (the axes keep their size in inches)."""
    bad = texts_outside(fig)
    if not bad:
        return
    for t, _ in bad:
        t.set_wrap(True)
    for _ in range(4):
        bad = texts_outside(fig)
        if not bad:
            return
        for t, _ in bad:
            if t.get_fontsize() > MIN_FONT_PT:
                t.set_fontsize(max(MIN_FONT_PT, t.get_fontsize() * 0.85))
    for _ in range(3):
        if not texts_outside(fig):
            return
        _grow_around_content(fig)


def _grow_around_content(fig, pad_in: float = 0.08) -> None:
    """Enlarge ``fig`` so that its tight bounding box fits, shifting fixed-layout axes so that
    they keep their place relative to the content."""
    r = fig.canvas.get_renderer()
    bb = fig.get_tightbbox(renderer=r)  # inches
    W, H = fig.get_size_inches()
    left, bottom = max(0.0, -bb.x0) + pad_in, max(0.0, -bb.y0) + pad_in
    right, top = max(0.0, bb.x1 - W) + pad_in, max(0.0, bb.y1 - H) + pad_in
    W2, H2 = W + left + right, H + bottom + top
    if fig.get_layout_engine() is None:
        for ax in fig.axes:
            p = ax.get_position()
            ax.set_position([(p.x0 * W + left) / W2, (p.y0 * H + bottom) / H2, p.width * W / W2, p.height * H / H2])
        for t in fig.texts:  # suptitle and figure texts in figure fractions
            x, y = t.get_position()
            t.set_position(((x * W + left) / W2, (y * H + bottom) / H2))
    fig.set_size_inches(W2, H2)


#: the resolution of every optocell figure [dots per inch] (PNG files and the bytes of the figure process)
DPI = 130


def _render(fig_or_axes, target, **savefig_kw) -> None:
    """The one way a figure is rendered: Agg canvas, every label kept on the canvas
    (:func:`keep_text_inside`), :data:`DPI`; ``target`` is a file name or a binary buffer."""
    fig = figure_of(fig_or_axes)
    _ensure_canvas(fig)
    if _png_drawn_once(fig, target, savefig_kw):
        return
    keep_text_inside(fig)
    fig.savefig(target, dpi=DPI, **savefig_kw)


def _png_drawn_once(fig, target, savefig_kw) -> bool:
    """A plain PNG drawn once: the Agg canvas drawn at :data:`DPI`, its texts checked on that
    draw, and the same pixels written as ``savefig`` would write them (``matplotlib.image.imsave``
    with its metadata: the same bytes), instead of a layout pass for the check and a second
    draw for the file (about a third of a figure's time). False (nothing written) when a text
    leaves the canvas (then :func:`keep_text_inside` and ``savefig``) or the target is not a
    plain PNG."""
    from pathlib import PurePath

    import matplotlib.image as mimage
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fmt = savefig_kw.get("format") or (PurePath(target).suffix.lstrip(".").lower()
                                       if isinstance(target, (str, PurePath)) else None)
    if fmt != "png" or set(savefig_kw) - {"format"} or not isinstance(fig.canvas, FigureCanvasAgg):
        return False
    dpi0 = fig.dpi
    fig.set_dpi(DPI)
    try:
        fig.canvas.draw()
        if texts_outside(fig, drawn_already=True):
            return False
        mimage.imsave(target, fig.canvas.buffer_rgba(), format="png", origin="upper", dpi=DPI)
        return True
    finally:
        fig.set_dpi(dpi0)


def png_bytes(fig_or_axes, **savefig_kw) -> bytes:
    """A figure (or the figure of some axes) as PNG bytes, drawn as :func:`save` draws it (for
    writing later, atomically, e.g. from the figure process)."""
    buf = io.BytesIO()
    _render(fig_or_axes, buf, format="png", **savefig_kw)
    return buf.getvalue()


def save(fig_or_axes, path, **savefig_kw):
    """Save a figure (or the figure of some axes) atomically (temp file, then rename) at
    :data:`DPI`; the format follows the extension of ``path``. Returns ``path``."""
    from ..atomicfile import atomic_path

    with atomic_path(path) as tmp:
        _render(fig_or_axes, tmp, **savefig_kw)
    return path
