"""Figures of map fits (issue 18): measured | model | residual traction and |T| against the
distance to the cell edge. Plot functions take ``ax=None`` and return the axes; no pyplot."""

from __future__ import annotations

import numpy as np

from .common import axes_or_new, new_figure

__all__ = ["map_panel", "edge_profile", "map_fit_figure", "map_fit_pngs", "edge_distance_um"]


def _extent(origin_um, pixel_um, shape):
    ny, nx = shape
    x0, y0 = origin_um
    h = 0.5 * pixel_um
    return (x0 - h, x0 + (nx - 1) * pixel_um + h, y0 - (ny - 1) * pixel_um - h, y0 + h)


def map_panel(tx, ty, pixel_um: float, origin_um=(0.0, 0.0), *, ax=None, title: str = "", vmax=None,
              outline=None, unit: str = "kPa", arrows: int = 14, scale_bar_um=None, cmap: str = "viridis"):
    """|T| as an image with arrows of T, the cell outline (a bool mask) and a scale bar."""
    ax = axes_or_new(ax, figsize=(4.5, 4.0))
    mag = np.hypot(tx, ty)
    ext = _extent(origin_um, pixel_um, mag.shape)
    im = ax.imshow(np.ma.masked_invalid(mag), origin="upper", extent=ext, cmap=cmap, vmin=0,
                   vmax=vmax if vmax is not None else np.nanmax(mag))
    ax.figure.colorbar(im, ax=ax, fraction=0.046, pad=0.04, label=f"|T| [{unit}]")
    ny, nx = mag.shape
    step = max(1, int(max(ny, nx) / arrows))
    X = origin_um[0] + pixel_um * np.arange(nx)
    Y = origin_um[1] - pixel_um * np.arange(ny)
    XX, YY = np.meshgrid(X[::step], Y[::step])
    top = vmax if vmax is not None else float(np.nanmax(mag))
    ax.quiver(XX, YY, np.nan_to_num(tx[::step, ::step]), np.nan_to_num(ty[::step, ::step]), color="white",
              angles="xy", scale_units="xy", scale=max(top, 1e-30) / (step * pixel_um), pivot="middle", width=0.004)
    if outline is not None and np.any(outline):
        ax.contour(X, Y, np.asarray(outline, float), levels=[0.5], colors="red", linewidths=1.0)
    bar = scale_bar_um or _nice(0.25 * (ext[1] - ext[0]))
    xb, yb = ext[0] + 0.06 * (ext[1] - ext[0]), ext[2] + 0.06 * (ext[3] - ext[2])
    ax.plot([xb, xb + bar], [yb, yb], color="white", lw=3)
    ax.text(xb + bar / 2, yb + 0.03 * (ext[3] - ext[2]), f"{bar:g} µm", color="white", ha="center", fontsize=8)
    ax.set_xlabel("x [µm]")
    ax.set_ylabel("y [µm]")
    ax.set_title(title)
    return ax


def _nice(x: float) -> float:
    e = 10 ** np.floor(np.log10(max(x, 1e-9)))
    return float(max(m for m in (1, 2, 5, 10) if m * e <= x) * e) if x >= e else float(e)


def edge_distance_um(mask: np.ndarray, pixel_um: float) -> np.ndarray:
    """Signed distance to the cell edge [µm]: positive inside the mask, negative outside."""
    from scipy import ndimage

    m = np.asarray(mask, bool)
    inside = ndimage.distance_transform_edt(m) * pixel_um
    outside = ndimage.distance_transform_edt(~m) * pixel_um
    return np.where(m, inside - 0.5 * pixel_um, -(outside - 0.5 * pixel_um))


def edge_profile(measured, model, mask, pixel_um: float, *, ax=None, region=None, bin_um=None, unit: str = "kPa",
                 title: str = "|T| against the distance to the cell edge"):
    """Binned mean |T| of data and model against the signed distance to the edge (the l_p plot)."""
    ax = axes_or_new(ax, figsize=(4.5, 3.5))
    d = edge_distance_um(mask, pixel_um)
    keep = np.isfinite(measured) & (np.ones_like(d, bool) if region is None else region)
    b = bin_um or pixel_um
    edges = np.arange(np.floor(d[keep].min() / b) * b, d[keep].max() + b, b)
    idx = np.digitize(d[keep], edges)
    centres, data_mean, model_mean, sem = [], [], [], []
    for i in np.unique(idx):
        sel = idx == i
        if sel.sum() < 2:
            continue
        centres.append(d[keep][sel].mean())
        data_mean.append(measured[keep][sel].mean())
        sem.append(measured[keep][sel].std(ddof=1) / np.sqrt(sel.sum()))
        model_mean.append(model[keep][sel].mean())
    ax.errorbar(centres, data_mean, yerr=sem, fmt="o", ms=3, color="k", label="data (mean ± s.e.m.)")
    ax.plot(centres, model_mean, "-", color="C1", label="model")
    ax.axvline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("distance to the cell edge [µm] (inside > 0)")
    ax.set_ylabel(f"|T| [{unit}]")
    ax.set_title(title)
    ax.legend(fontsize=8)
    return ax


def _crop(measured, model, residual, mask, region, origin_um, pixel_um, margin: float = 0.25):
    """The maps cut to the cell and fit region plus a quarter of their size (the figure shows the
    cell, not the whole field of view)."""
    keep = np.zeros(measured.shape[1:], bool)
    for m in (mask, region):
        if m is not None:
            keep |= np.asarray(m, bool)
    if not keep.any():
        return measured, model, residual, mask, region, origin_um
    rr, cc = np.nonzero(keep)
    ny, nx = keep.shape
    pr, pc = int(margin * (np.ptp(rr) + 1)) + 2, int(margin * (np.ptp(cc) + 1)) + 2
    r0, r1 = max(rr.min() - pr, 0), min(rr.max() + pr + 1, ny)
    c0, c1 = max(cc.min() - pc, 0), min(cc.max() + pc + 1, nx)
    cut = lambda a: None if a is None else np.asarray(a)[..., r0:r1, c0:c1]  # noqa: E731
    origin = (origin_um[0] + c0 * pixel_um, origin_um[1] - r0 * pixel_um)
    return cut(measured), cut(model), cut(residual), cut(mask), cut(region), origin


def map_fit_figure(measured, model, residual, pixel_um: float, origin_um, mask, *, region=None, unit: str = "kPa",
                   title: str = "", info: str = ""):
    """The ``map_fit.png`` figure: measured | model | residual |T| (arrows, outline, colour bars,
    scale bar) and the edge profile. ``measured``, ``model``, ``residual``: (2, ny, nx)."""
    measured, model, residual, mask, region, origin_um = _crop(measured, model, residual, mask, region, origin_um,
                                                              pixel_um)
    fig, axes = new_figure(1, 4, figsize=(19.0, 4.4), layout="constrained")
    vmax = float(np.nanmax(np.hypot(*measured)))
    what = "traction" if unit == "kPa" else "displacement"
    map_panel(*measured, pixel_um, origin_um, ax=axes[0], title=f"measured {what}", vmax=vmax, outline=mask, unit=unit)
    map_panel(*model, pixel_um, origin_um, ax=axes[1], title=f"model {what}", vmax=vmax, outline=mask, unit=unit)
    map_panel(*np.nan_to_num(residual), pixel_um, origin_um, ax=axes[2], title="residual (data - model)", vmax=vmax,
              outline=mask, unit=unit, cmap="magma")
    if mask is not None:
        edge_profile(np.hypot(*measured), np.hypot(*model), mask, pixel_um, ax=axes[3], region=region, unit=unit,
                     title=f"|{what[0].upper()}| against the distance to the edge")
    fig.suptitle(title + (f"\n{info}" if info else ""), fontsize=10)
    return axes


def map_fit_pngs(*args, **kwargs) -> dict:
    """``{"map_fit.png": bytes}`` of :func:`map_fit_figure` (for the figure process)."""
    from .common import png_bytes

    return {"map_fit.png": png_bytes(map_fit_figure(*args, **kwargs))}
