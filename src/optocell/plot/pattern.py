"""Figures of a micropattern: adhesive region and cell outline, and the mesh that will be solved."""

from __future__ import annotations

import numpy as np

from .common import axes_or_new, new_figure

__all__ = ["ADHESIVE_COLOR", "OUTLINE_COLOR", "pattern_axes", "mesh_axes", "pattern_figure"]

ADHESIVE_COLOR = "#3b7dd8"
OUTLINE_COLOR = "k"


def _rings(geom):
    import shapely

    for g in shapely.get_parts(geom):
        yield np.asarray(g.exterior.coords), [np.asarray(r.coords) for r in g.interiors]


def _frame(ax, title):
    ax.set_aspect("equal")
    ax.set_xlabel("x [µm]")
    ax.set_ylabel("y [µm]")
    ax.set_title(title)


def pattern_axes(pattern, ax=None, title=None):
    """The adhesive region (filled, holes white) inside the cell outline (line)."""
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path as MplPath

    from ..geometry import pattern_geometry

    ax = axes_or_new(ax, figsize=(4.5, 4.5))
    adh, out = pattern_geometry(pattern)
    for ext, holes in _rings(adh):
        verts = np.concatenate([ext] + holes)
        codes = []
        for ring in [ext] + holes:
            codes += [MplPath.MOVETO] + [MplPath.LINETO] * (len(ring) - 2) + [MplPath.CLOSEPOLY]
        ax.add_patch(PathPatch(MplPath(verts, codes), facecolor=ADHESIVE_COLOR, edgecolor=ADHESIVE_COLOR, alpha=0.8, lw=0.5))
    for ext, holes in _rings(out):
        ax.plot(ext[:, 0], ext[:, 1], "-", color=OUTLINE_COLOR, lw=1.2)
        for h in holes:
            ax.plot(h[:, 0], h[:, 1], "-", color=OUTLINE_COLOR, lw=1.2)
    ax.plot([], [], "s", color=ADHESIVE_COLOR, label=f"adhesive {adh.area:.4g} µm²")
    ax.plot([], [], "-", color=OUTLINE_COLOR, label=f"outline {out.area:.4g} µm²")
    ax.legend(frameon=False, fontsize=8, loc="upper right", bbox_to_anchor=(1.0, -0.12), ncol=2)
    ax.autoscale_view()
    _frame(ax, title or f"pattern {pattern.name}")
    return ax


def mesh_axes(mesh, pattern=None, ax=None, title=None):
    """The triangle mesh, adhesive triangles shaded (what the solver sees)."""
    import matplotlib.tri as mtri

    ax = axes_or_new(ax, figsize=(4.5, 4.5))
    tri = mtri.Triangulation(mesh.points[:, 0], mesh.points[:, 1], mesh.triangles)
    ax.tripcolor(tri, facecolors=mesh.adhesive.astype(float), cmap="Blues", vmin=-0.3, vmax=1.4, edgecolors="none")
    ax.triplot(tri, color="0.35", lw=0.2)
    name = pattern.name if pattern is not None else "pattern"
    _frame(ax, title or f"mesh of {name}: {mesh.n_triangles} triangles, h = {mesh.mesh_size_um:g} µm")
    ax.text(0.0, -0.14, f"adhesive {mesh.adhesive_area_um2:.4g} µm², cell {mesh.cell_area_um2:.4g} µm²",
            transform=ax.transAxes, fontsize=8, va="top")
    return ax


def pattern_figure(pattern, mesh=None, path=None):
    """Pattern (and, when given, its mesh) side by side; saved when ``path`` is given."""
    n = 1 if mesh is None else 2
    fig, axs = new_figure(1, n, figsize=(5.0 * n, 5.2), squeeze=False)
    pattern_axes(pattern, axs[0, 0])
    if mesh is not None:
        mesh_axes(mesh, pattern, axs[0, 1])
    fig.tight_layout()
    if path is not None:
        from .common import save

        save(fig, path, bbox_inches="tight")
    return axs[0]
