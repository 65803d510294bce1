"""Snapshot: a rendered view of a sheared box, particles coloured by their peculiar speed |C|.

Left, the box in 3D (spheres of radius a as scatter points); right, a slab 4a thick around the
mid-plane in x3 seen in the flow-gradient plane (x1, x2), with the Lees-Edwards images above and
below, shifted by the offset +-delta along x1 (faded), and the imposed shear relative to the box
centre, u1 - gamma L/2, as arrows. Units: a = 1, time 1/gamma.
"""
from __future__ import annotations

import numpy as np

__all__ = ["draw_snapshot", "frame_arrays"]


def frame_arrays(frame) -> dict:
    """Positions in ``[0, L)^3``, ``C`` and ``(L, delta)`` from a ``gsd.hoomd.Frame`` written by
    :class:`sheardiff.trajectory.Trajectory` (the inverse of its centred convention). [a], [gamma a]"""
    L, _, _, xy, _, _ = frame.configuration.box
    r = np.asarray(frame.particles.position, dtype=float) + 0.5 * L
    r[:, 0] = np.mod(r[:, 0], L)  # the orthogonal Lees-Edwards cell
    C = np.asarray(frame.log["particles/sheardiff/peculiar_velocity"], dtype=float)
    return {"x": r, "C": C, "L": float(L), "delta": float(xy * L),
            "time": float(frame.log.get("sheardiff/time", [np.nan])[0])}


def draw_snapshot(x, C, L: float, delta: float, time: float | None = None, shear_rate: float = 1.0):
    """The figure (module docstring).

    x : positions in ``[0, L)^3``, (N, 3). [a]
    C : peculiar velocities, (N, 3). [gamma a]
    L : box side. [a]
    delta : Lees-Edwards offset of the image at +L in x2. [a]
    time : simulated time, for the title. [1/gamma]
    shear_rate : gamma, for the flow arrows. [1/time]
    """
    import matplotlib.pyplot as plt
    from matplotlib import cm, colors

    x = np.asarray(x, float)
    speed = np.linalg.norm(np.asarray(C, float), axis=1)
    norm = colors.Normalize(vmin=0.0, vmax=float(np.percentile(speed, 98)) or 1.0)
    cmap = cm.viridis
    fig = plt.figure(figsize=(10.0, 5.0), constrained_layout=True)
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax3.scatter(x[:, 0], x[:, 2], x[:, 1], c=speed, cmap=cmap, norm=norm, s=40, depthshade=True,
                edgecolors="k", linewidths=0.2)
    for a in (0, L):  # box edges
        for b in (0, L):
            ax3.plot([0, L], [a, a], [b, b], color="0.5", lw=0.6)
            ax3.plot([a, a], [0, L], [b, b], color="0.5", lw=0.6)
            ax3.plot([a, a], [b, b], [0, L], color="0.5", lw=0.6)
    ax3.set_xlabel(r"$x_1$ (flow)")
    ax3.set_ylabel(r"$x_3$ (vorticity)")
    ax3.set_zlabel(r"$x_2$ (gradient)")
    ax3.set_box_aspect((1, 1, 1))
    ax3.view_init(elev=18, azim=-60)

    ax = fig.add_subplot(1, 2, 2)
    slab = np.abs(x[:, 2] - 0.5 * L) < 2.0  # a slab 4a thick in x3: the spheres barely overlap
    size = (0.8 * 4.6 * 72.0 * 2.0 / (2.0 * L)) ** 2  # marker area of a diameter 2a on the axes [pt^2]
    for k, alpha in ((-1, 0.3), (1, 0.3), (0, 1.0)):  # images at -L, +L in x2, then the box
        xi = np.mod(x[slab, 0] + k * delta, L)
        for shift in (-L, 0.0, L):  # periodic in x1: every copy that falls into view
            xs, ys = xi + shift, x[slab, 1] + k * L
            ok = (xs > -0.3 * L) & (xs < 1.3 * L) & (ys > -0.55 * L) & (ys < 1.55 * L)
            ax.scatter(xs[ok], ys[ok], c=speed[slab][ok], cmap=cmap, norm=norm, s=size,
                       alpha=alpha if shift == 0.0 else 0.3,
                       edgecolors="k", linewidths=0.2)
    for k in (-1, 0, 1):
        off = k * delta - L * round(k * delta / L)  # the image cell nearest the box (periodic in x1)
        ax.add_patch(plt.Rectangle((off, k * L), L, L, fill=False, lw=0.8 if k else 1.4, ls="--" if k else "-",
                                   color="0.3"))
    ys = np.linspace(-0.5 * L, 1.5 * L, 9)
    ax.quiver(np.full_like(ys, -0.2 * L), ys, 0.25 * shear_rate * (ys - L / 2), np.zeros_like(ys), angles="xy",
              scale_units="xy", scale=1.0, color="#c0392b", width=0.006, zorder=4)
    ax.text(-0.28 * L, -0.53 * L, r"arrows: $u_1 - \gamma L/2$", color="#c0392b", fontsize=7, va="bottom",
            zorder=5)
    ax.set_xlim(-0.3 * L, 1.3 * L)
    ax.set_ylim(-0.55 * L, 1.55 * L)
    ax.set_aspect("equal")
    ax.set_xlabel(r"$x_1$ (flow) [a]")
    ax.set_ylabel(r"$x_2$ (gradient) [a]")
    ax.set_title(r"mid-plane slab and its Lees-Edwards images, $\delta$ = " + f"{delta:.2f} a", fontsize=9)
    fig.colorbar(cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, label=r"$|C|$ [$\gamma a$]", shrink=0.8)
    head = f"Sheared box, L = {L:g} a, N = {len(x)}"
    if time is not None and np.isfinite(time):
        head += rf", $t\gamma$ = {time:.1f}"
    fig.suptitle(head, fontsize=10)
    return fig
