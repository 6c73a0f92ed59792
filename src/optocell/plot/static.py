"""Figures of the static model: Fig. 1 (analytic curves), Fig. 2 (FE maps and u_r(r))."""

from __future__ import annotations

import numpy as np

from .common import axes_or_new, new_figure

__all__ = ["displacement_map", "stress_map", "traction_map", "is_disc_like", "ray_samples", "radial_profile",
           "static_figure", "analytic_curves"]


def _tri(mesh):
    import matplotlib.tri as mtri

    return mtri.Triangulation(mesh.points[:, 0], mesh.points[:, 1], mesh.triangles)


def _outline(ax, mesh):
    # draw adhesive-region edges lightly
    ax.set_aspect("equal")
    ax.set_xlabel("x [µm]")
    ax.set_ylabel("y [µm]")


def displacement_map(result, ax=None):
    """|u| with arrows (Fig. 2b)."""
    ax = axes_or_new(ax)
    mesh = result.system.mesh
    U = result.displacement_vertices()
    tpc = ax.tripcolor(_tri(mesh), np.linalg.norm(U, axis=1), shading="gouraud", cmap="viridis")
    ax.figure.colorbar(tpc, ax=ax, label="|u| [µm]")
    step = max(1, len(U) // 250)
    ax.quiver(mesh.points[::step, 0], mesh.points[::step, 1], U[::step, 0], U[::step, 1], color="w", scale_units="xy", angles="xy", width=0.003)
    ax.set_title("displacement")
    _outline(ax, mesh)
    return ax


def stress_map(result, ax=None):
    """Mean total 2D stress (σxx + σyy)/2 per element [kPa·µm = nN/µm] (Fig. 2c)."""
    S = result.stress_elements_nN_per_um()
    return _field_map(result, ax, "total stress", "(σxx+σyy)/2 [nN/µm]", "magma",
                      facecolors=0.5 * (S[:, 0, 0] + S[:, 1, 1]))


def traction_map(result, ax=None):
    """|T| = Y|u| on the adhesive region [kPa] (Fig. 2d)."""
    T = result.traction_vertices_kPa()
    return _field_map(result, ax, "traction", "|T| [kPa]", "inferno", np.linalg.norm(T, axis=1),
                      shading="gouraud")


def _field_map(result, ax, title: str, label: str, cmap: str, *values, **tripcolor_kw):
    """A field on the mesh of ``result`` (vertex ``values`` or ``facecolors``), colour bar, outline."""
    ax = axes_or_new(ax)
    mesh = result.system.mesh
    tpc = ax.tripcolor(_tri(mesh), *values, cmap=cmap, **tripcolor_kw)
    ax.figure.colorbar(tpc, ax=ax, label=label)
    ax.set_title(title)
    _outline(ax, mesh)
    return ax


def is_disc_like(pattern) -> bool:
    """Patterns with a circular cell outline centred at the origin (disc, donut, hazard):
    there u_r(r) along radii is the natural profile (Fig. 2a)."""
    from ..shapes import Circle

    o = pattern.outline
    return isinstance(o, Circle) and o.cx == 0.0 and o.cy == 0.0


def _polygon_inner_radius(mesh) -> float:
    """Smallest distance from the origin to a boundary edge midpoint of ``mesh`` [µm]."""
    t = np.asarray(mesh.triangles)
    e = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    u, k = np.unique(e, axis=0, return_counts=True)
    b = u[k == 1]
    mid = 0.5 * (mesh.points[b[:, 0]] + mesh.points[b[:, 1]])
    return float(np.min(np.hypot(mid[:, 0], mid[:, 1]))) if len(mid) else float("inf")


def ray_samples(result, angle_deg: float = 0.0, n: int = 200):
    """Displacement along a ray from the cell centre to the cell edge → ``(r_um, u (2, n), origin)``.

    The centre is the origin for disc-like patterns and the outline's centroid otherwise (a
    point inside the cell if the centroid is not). The ray stops just short (0.1 %) of its
    first exit from the cell, so every sample lies inside the mesh.
    """
    import shapely

    sysm = result.system
    pat = sysm.pattern
    t = np.radians(angle_deg)
    d = np.array([np.cos(t), np.sin(t)])
    if is_disc_like(pat):
        c = np.zeros(2)
        # the mesh's polygon lies inside the circle: stop at its closest edge (R cos(π/n) for n edges)
        L = min(pat.outline.r, _polygon_inner_radius(sysm.mesh))
    else:
        from ..geometry import pattern_geometry

        _, out = pattern_geometry(pat)
        cen = out.centroid
        if not out.contains(cen):
            cen = out.representative_point()
        c = np.array([cen.x, cen.y])
        far = float(np.sqrt(out.area) * 4 + np.hypot(*np.ptp(shapely.get_coordinates(out), axis=0)))
        ray = shapely.LineString([c, c + far * d])
        hit = ray.intersection(out.exterior)
        pts = shapely.get_coordinates(hit)
        L = float(np.min(np.linalg.norm(pts - c, axis=1))) if len(pts) else 0.0
    r = np.linspace(0.0, 0.999 * L, n)
    xy = c[:, None] + d[:, None] * r[None, :]
    inside = sysm.pattern.in_cell(xy)
    if not np.all(inside):  # a concave outline: keep the samples before the first exit
        r, xy = r[: int(np.argmin(inside))], xy[:, : int(np.argmin(inside))]
    u = result.displacement_at(xy) if len(r) else np.zeros((2, 0))
    return r, u, c


def radial_profile(result, ax=None, n: int = 200):
    """u_r(r) from FE along the +x and +y radii vs the analytic disc (Fig. 2a).

    For patterns that are not discs the same plot shows u·e along the +x and +y rays from
    the cell's centroid to its edge (no analytic curve).
    """
    from .. import analytic

    ax = axes_or_new(ax)
    sysm = result.system
    disc_like = is_disc_like(sysm.pattern)
    for ang, style in ((0.0, "o"), (90.0, "s")):
        r, u, _ = ray_samples(result, ang, n)
        ur = u[0] * np.cos(np.radians(ang)) + u[1] * np.sin(np.radians(ang))
        lab = f"FE, φ = {ang:g}°" if disc_like else f"FE, ray at {ang:g}° from centroid"
        ax.plot(r[::8], ur[::8], style, ms=3, mfc="none", label=lab)
    if sysm.pattern.kind == "disc" and sysm.ops.motor.label == "isotropic":
        R = sysm.pattern.param("R_um")
        r = np.linspace(0.0, R * 0.999, n)
        lp = sysm.model.penetration_length
        ax.plot(r, analytic.displacement(r, R, lp, result.sigma_kPa, sysm.model.cell), "k-", lw=1, label="analytic (Eq. 10, isotropic)")
    ax.set_xlabel("r [µm]" if disc_like else "distance from centroid [µm]")
    ax.set_ylabel("u_r [µm]" if disc_like else "u along the ray [µm]")
    ax.set_title("radial displacement" if disc_like else "displacement along rays")
    ax.legend(frameon=False)
    return ax


def static_figure(result, path=None):
    """Fig. 2-like panel: u_r(r), displacement, stress, traction; saved when ``path`` given."""
    fig, axs = new_figure(1, 4, figsize=(19, 4.3))
    radial_profile(result, axs[0])
    displacement_map(result, axs[1])
    stress_map(result, axs[2])
    traction_map(result, axs[3])
    fig.tight_layout()
    if path is not None:
        from .common import save

        save(fig, path)
    return axs


def analytic_curves(nu: float = 0.5, x_mark=None, axes=None):
    """Fig. 1: ζ(x) (∝ U_s) and β(x) (∝ F_tot) vs x = r0/l_p with both asymptotes."""
    from .. import analytic

    if axes is None:
        _, axes = new_figure(1, 2, figsize=(10, 4))
    x = np.logspace(-2, 2, 300)
    for ax, f, small, large, lab in (
        (axes[0], analytic.zeta, analytic.zeta_small, analytic.zeta_large, "ζ = 2 Y_s U_s / (π (σ h_c)²)"),
        (axes[1], analytic.beta, analytic.beta_small, analytic.beta_large, "β = F_tot / (2π σ h_c l_p)"),
    ):
        ax.loglog(x, f(x, nu), "k-", label="exact (Eqs. 12, 14)")
        ax.loglog(x, small(x, nu), "b--", label="r0 ≪ l_p (Eqs. 16-19)")
        ax.loglog(x, large(x, nu), "r--", label="r0 ≫ l_p (Eqs. 23-26)")
        if x_mark is not None:
            ax.axvline(x_mark, color="0.6", lw=0.8)
        ax.set_ylim(1e-8, 2e2)
        ax.set_xlabel("r0 / l_p")
        ax.set_ylabel(lab)
        ax.legend(frameon=False, fontsize=8)
    return axes
