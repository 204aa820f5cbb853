"""Figures of the book: block diagrams, link stroboscopes, time histories."""

from __future__ import annotations

import numpy as np

__all__ = ["controller_diagram", "link_stroboscope", "time_histories", "arm_snapshots", "animate_arm",
           "robot_snapshots"]


def _box(ax, xy, w, h, text, color="#e8eef7"):
    from matplotlib.patches import FancyBboxPatch

    x, y = xy
    ax.add_patch(FancyBboxPatch((x, y), w, h, boxstyle="round,pad=0.02", fc=color, ec="0.2", lw=1.2))
    ax.text(x + w / 2, y + h / 2, text, ha="center", va="center", fontsize=9)


def _arrow(ax, start, end, text=None, offset=(0.0, 0.08), **kw):
    ax.annotate("", xy=end, xytext=start, arrowprops=dict(arrowstyle="-|>", lw=1.2, color="0.15", **kw))
    if text:
        mx, my = (start[0] + end[0]) / 2 + offset[0], (start[1] + end[1]) / 2 + offset[1]
        ax.text(mx, my, text, ha="center", va="bottom", fontsize=9)


def controller_diagram(ax=None):
    """Block diagram of the linearizing dynamic controller (the paper's Fig. 3).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=(9.5, 3.6))
    else:
        fig = ax.figure
    ax.set_xlim(0, 10.6)
    ax.set_ylim(0, 4)
    ax.axis("off")
    _box(ax, (1.0, 1.7), 2.0, 1.0, "inversion (21)\n$\\sigma = A^{-1}(R^T v - b)$")
    _box(ax, (3.9, 2.6), 1.7, 0.8, "compensator\n(17)-(18): $\\ddot\\xi = \\sigma_1$", "#f3ecd9")
    _box(ax, (6.2, 1.7), 2.2, 1.0, "feedback (15)\n$a = R(\\theta)\\,(\\xi + K\\dot\\theta^2, \\sigma_2)$")
    _box(ax, (8.95, 1.6), 1.55, 1.2, "robot + PFL\n(10), (8)\n$\\to$ model (12)", "#e3f1e3")
    _arrow(ax, (0.1, 2.2), (1.0, 2.2), "$v$")
    _arrow(ax, (3.05, 2.5), (3.9, 3.0), "$\\sigma_1$", offset=(-0.15, 0.05))
    _arrow(ax, (3.05, 2.0), (6.2, 2.0), "$\\sigma_2$", offset=(0.0, -0.32))
    _arrow(ax, (5.6, 3.0), (6.6, 2.72), "$\\xi$", offset=(0.05, 0.05))
    _arrow(ax, (8.45, 2.2), (8.95, 2.2), "$a_x, a_y$", offset=(0.0, 0.1))
    # feedback of the robot state and of the compensator state to the inversion
    ax.plot([9.7, 9.7, 2.0, 2.0], [1.6, 0.5, 0.5, 1.62], color="0.15", lw=1.2)
    ax.annotate("", xy=(2.0, 1.7), xytext=(2.0, 1.2), arrowprops=dict(arrowstyle="-|>", lw=1.2, color="0.15"))
    ax.text(5.8, 0.58, "$(x, y, \\theta, \\dot x, \\dot y, \\dot\\theta)$ measured", ha="center", va="bottom", fontsize=9)
    ax.plot([4.75, 4.75], [2.6, 0.5], color="0.15", lw=1.0, ls="--")
    ax.text(4.85, 1.2, "$(\\xi, \\eta)$", fontsize=9)
    ax.plot([7.2, 7.2], [1.7, 0.5], color="0.15", lw=1.0, ls="--")
    ax.set_title("Linearizing dynamic controller: $v \\mapsto y^{[4]} = v$ (22)", fontsize=10)
    return fig


def link_stroboscope(sample, K, *, n=25, ax=None, cp=True, label=None, color="C0"):
    """Snapshots of the last link (base to tip at K * 3/2 for a rod) and the CP path.

    Parameters
    ----------
    sample : PlanSample (or anything with ``x, y, theta`` arrays)
    K : float
        Distance of the centre of percussion; the link is drawn to ``1.5 K``
        (a uniform rod has ``K = 2 l / 3``).
    n : int
        Number of snapshots.
    """
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(figsize=(5, 5))
    idx = np.linspace(0, len(sample.x) - 1, n).round().astype(int)
    length = 1.5 * K
    for j, i in enumerate(idx):
        x0, y0, th = sample.x[i], sample.y[i], sample.theta[i]
        ax.plot([x0, x0 + length * np.cos(th)], [y0, y0 + length * np.sin(th)],
                color=color, lw=1.0, alpha=0.35 + 0.65 * (j in (0, len(idx) - 1)))
        ax.plot(x0, y0, "o", color=color, ms=2.5)
    if cp:
        ax.plot(sample.x + K * np.cos(sample.theta), sample.y + K * np.sin(sample.theta),
                "--", color="C3", lw=1.2, label=label or "centre of percussion")
        ax.legend(loc="best", fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return ax.figure


def time_histories(t, series, *, ylabels, xlabel="t [s]", figsize=None):
    """Stacked time plots: ``series`` is a list of (list of (values, label, style)) per axis."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(series), 1, sharex=True, figsize=figsize or (7, 1.9 * len(series)))
    axes = np.atleast_1d(axes)
    for ax, curves, yl in zip(axes, series, ylabels):
        for values, label, style in curves:
            ax.plot(t, values, style, label=label)
        ax.set_ylabel(yl)
        ax.grid(alpha=0.3)
        if any(c[1] for c in curves):
            ax.legend(fontsize=8, loc="best")
    axes[-1].set_xlabel(xlabel)
    fig.tight_layout()
    return fig



def animate_arm(arm, t, q, *, cp=None, frames=50, interval=None, size=(3.8, 3.8)):
    """A light HTML animation of the arm (matplotlib ``FuncAnimation`` to jshtml).

    Parameters
    ----------
    arm : Arm3R
    t : array_like, shape (N,)
    q : array_like, shape (N, 3)
    cp : array_like, shape (N, 2), optional
        Desired CP path, drawn as a dashed line.
    frames : int
        Number of frames (resampled from the N samples): keep pages light.
    interval : float, optional
        Milliseconds per frame; default plays in real time.

    Returns
    -------
    str
        HTML to display with ``IPython.display.HTML``.
    """
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation

    t = np.asarray(t, dtype=float)
    pts = arm.joint_points(q)
    idx = np.linspace(0, len(t) - 1, frames).round().astype(int)
    reach = sum(arm.lengths) * 1.05
    fig, ax = plt.subplots(figsize=size, dpi=72)
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    if cp is not None:
        cp = np.asarray(cp)
        ax.plot(cp[:, 0], cp[:, 1], "--", color="C3", lw=1.0)
    active, = ax.plot([], [], "-o", color="0.4", lw=2.0, ms=4)
    passive, = ax.plot([], [], "-", color="C0", lw=3.0)
    label = ax.text(0.02, 0.95, "", transform=ax.transAxes, fontsize=9)
    fig.tight_layout()

    def draw(k):
        i = idx[k]
        active.set_data(pts[i, :3, 0], pts[i, :3, 1])
        passive.set_data(pts[i, 2:, 0], pts[i, 2:, 1])
        label.set_text(f"t = {t[i]:.2f} s")
        return active, passive, label

    if interval is None:
        interval = 1000.0 * (t[-1] - t[0]) / max(frames - 1, 1)
    anim = FuncAnimation(fig, draw, frames=len(idx), interval=interval, blit=True)
    plt.close(fig)  # otherwise the last frame also shows as a static figure
    return anim.to_jshtml(default_mode="loop")


def robot_snapshots(arm, q, *, n=12, ax=None, cp=None, title=None):
    """Stroboscopic view of any arm with a passive last joint (active links grey, passive link blue).

    For an :class:`robots.Arm3R` or a :class:`robots.PlanarChain` (prismatic
    joints drawn as squares, the x rail of a base prismatic joint as a thin
    line); :data:`arm_snapshots` is the same function.

    Parameters
    ----------
    arm : PlanarChain or Arm3R
    q : array_like, shape (N, n)
    n : int
        Number of snapshots (first and last drawn darker).
    cp : array_like, shape (N, 2), optional
        Centre-of-percussion path to overlay.
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(5.5, 5))
    q = np.asarray(q, dtype=float)
    pts = arm.joint_points(q)
    types = getattr(arm, "types", "R" * q.shape[-1])
    k = len(types)                      # pts[:, k - 1] is the passive joint, pts[:, k] the tip
    idx = np.linspace(0, len(pts) - 1, n).round().astype(int)
    if types[0] == "P":
        ax.axhline(0.0, color="0.75", lw=1.0, zorder=0)
    for j, i in enumerate(idx):
        alpha = 1.0 if j in (0, len(idx) - 1) else 0.3
        ax.plot(pts[i, :k, 0], pts[i, :k, 1], "-", color="0.45", lw=1.6, alpha=alpha)
        for m, kind in enumerate(types[:-1]):
            ax.plot(pts[i, m + 1, 0], pts[i, m + 1, 1], "s" if kind == "P" else "o", color="0.45", ms=3.5,
                    alpha=alpha)
        ax.plot(pts[i, k - 1:, 0], pts[i, k - 1:, 1], "-", color="C0", lw=2.0, alpha=alpha)
    return _finish_snapshots(ax, cp, title)


def _finish_snapshots(ax, cp, title):
    """The CP path (dashed), the base, equal axes and labels of a snapshot plot; returns the figure."""
    if cp is not None:
        cp = np.asarray(cp)
        ax.plot(cp[:, 0], cp[:, 1], "--", color="C3", lw=1.1, label="centre of percussion")
        ax.legend(fontsize=8, loc="best")
    ax.plot(0, 0, "ks", ms=7)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if title:
        ax.set_title(title, fontsize=10)
    return ax.figure


#: The 3R arm's snapshots are those of any chain (:meth:`robots.Arm3R.joint_points`).
arm_snapshots = robot_snapshots
