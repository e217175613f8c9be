"""Plots of the method's results (matplotlib), each a function from results to a figure.

Every ``plot_*`` function draws into a given :class:`matplotlib.axes.Axes` (or a
new figure) and returns what it drew into, so the window, the notebook and the
command line compose them freely. Figures are made with
:class:`matplotlib.figure.Figure` directly: no pyplot state, no GUI backend.
A ``frame`` argument adds a marker or line at the current frame.
"""

from __future__ import annotations

import io
import weakref
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from explorer.align.motions import MotionAlignment
from explorer.errors import ExplorerError
from explorer.formats.atomic import atomic_write
from explorer.motion.local import to_local
from explorer.motion.motion import Motion

__all__ = [
    "plot_cost_matrix",
    "plot_scale_offset",
    "plot_cost_history",
    "plot_alignment",
    "plot_trajectories",
    "plot_singular_values",
    "set_frame",
    "frame_artists",
    "default_joint",
    "save_figure",
    "STEP_COLORS",
]

STEP_COLORS = {"repeat": "#d62728", "step": "#ffffff", "delete": "#1f77b4"}
"""Path markers: repetitions (step 0) red, deletions (step 2) blue."""
FRAME_COLOR = "orange"
"""Color of the current-frame marker or line."""
TRAJECTORY_COLORS = {"adult": "#2ca02c", "warped": "#2ca02c", "child": "#d62728", "translated": "#1f5fd6"}
"""Adult green (warped adult dashed), child red, translated blue, as in the 3D scene."""

_FRAME_MOVERS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _on_frame(ax: Axes, mover: Callable[[int], None], artist) -> None:
    """Register ``mover(frame)``, which moves ``artist``, this axes' frame marker (see :func:`set_frame`)."""
    _FRAME_MOVERS.setdefault(ax, []).append((mover, artist))


def frame_artists(figure: Figure) -> list:
    """The current-frame markers and lines of every plot in ``figure``."""
    return [artist for ax in figure.axes for _, artist in _FRAME_MOVERS.get(ax, ())]


def set_frame(figure: Figure, frame: int) -> list:
    """Move the current-frame markers of every plot in ``figure`` without redrawing the rest.

    Plots drawn with a ``frame`` argument register their marker; this moves them
    all and returns them (to blit them, or call ``figure.canvas.draw_idle()``).
    """
    moved = []
    for ax in figure.axes:
        for mover, artist in _FRAME_MOVERS.get(ax, ()):
            mover(int(frame))
            moved.append(artist)
    return moved


def default_joint(alignment: MotionAlignment) -> str:
    """The warped joint whose adult local channels move most (the most telling plot)."""
    names = alignment.joint_names
    spread = [alignment.adult.joints[:, alignment.adult.skeleton.index(n)].std(axis=0).sum() for n in names]
    return names[int(np.argmax(spread))]


def _axes(ax: Axes | None, size=(5, 4)) -> Axes:
    if ax is not None:
        return ax
    return Figure(figsize=size, layout="constrained").add_subplot()


def plot_cost_matrix(
    alignment: MotionAlignment, joint: str | None = None, frame: int | None = None, ax: Axes | None = None
) -> Axes:
    """The frame-distance matrix of a joint's final warp with its DTW path.

    Repetitions of an adult frame are red dots, deletions blue; ``frame`` (a child
    frame) is marked on the path.
    """
    ax = _axes(ax)
    cost = alignment.cost_matrix(joint)
    path = alignment.path(joint)
    ax.imshow(np.log1p(cost), origin="lower", aspect="auto", cmap="viridis", interpolation="nearest")
    child = np.arange(len(path))
    ax.plot(path, child, color="white", lw=1.2, label="path")
    steps = np.diff(path)
    rep = np.flatnonzero(steps == 0) + 1
    dele = np.flatnonzero(steps == 2) + 1
    ax.scatter(path[rep], rep, s=8, color=STEP_COLORS["repeat"], label=f"repeat ({rep.size})", zorder=3)
    ax.scatter(path[dele], dele, s=8, color=STEP_COLORS["delete"], label=f"delete ({dele.size})", zorder=3)
    if frame is not None:
        f = int(np.clip(frame, 0, len(path) - 1))
        marker = ax.scatter([path[f]], [f], s=60, facecolor="none", edgecolor=FRAME_COLOR, lw=2, zorder=4)

        def move(t: int) -> None:
            k = int(np.clip(t, 0, len(path) - 1))
            marker.set_offsets([[path[k], k]])

        _on_frame(ax, move, marker)
    ax.set_xlabel("adult frame")
    ax.set_ylabel("child frame")
    label = "all joints" if alignment.warp == "shared" else (joint or "")
    ax.set_title(f"cost and time warp: {label}")
    ax.legend(loc="upper left", fontsize=7, framealpha=0.6)
    return ax


def plot_scale_offset(
    alignment: MotionAlignment,
    joint: str,
    frame: int | None = None,
    axes: tuple[Axes, Axes] | None = None,
) -> tuple[Axes, Axes]:
    """Scale a(t) and offset b(t) of a joint's channels over the adult frames.

    ``frame`` is a child frame; the line is drawn at the adult frame it maps to.
    """
    if axes is None:
        fig = Figure(figsize=(5, 4), layout="constrained")
        axes = tuple(fig.subplots(2, 1, sharex=True))
    ax_a, ax_b = axes
    cols = alignment.columns_of(joint)
    names = [n.split(".", 1)[1] for n in np.array(alignment.adult.channel_names)[cols]]
    scale, offset = alignment.scale()[:, cols], alignment.offset()[:, cols]
    for k, name in enumerate(names):
        ax_a.plot(scale[:, k], label=name)
        ax_b.plot(offset[:, k], label=name)
    if frame is not None:
        path = alignment.path(joint if alignment.warp == "per-joint" else None)
        t = int(path[int(np.clip(frame, 0, len(path) - 1))])
        for ax in (ax_a, ax_b):
            line = ax.axvline(t, color=FRAME_COLOR, lw=1)

            def move(f: int, line=line) -> None:
                x = int(path[int(np.clip(f, 0, len(path) - 1))])
                line.set_xdata([x, x])

            _on_frame(ax, move, line)
    ax_a.set_ylabel("scale a")
    ax_b.set_ylabel("offset b")
    ax_b.set_xlabel("adult frame")
    ax_a.set_title(f"space warp: {joint}")
    ax_a.legend(fontsize=7, ncol=len(names))
    return ax_a, ax_b


def plot_cost_history(alignment: MotionAlignment, joint: str | None = None, ax: Axes | None = None) -> Axes:
    """E per IMW round: the total over groups, and the joint's own when per joint."""
    ax = _axes(ax, (4, 3))
    total = alignment.cost_history
    ax.plot(np.arange(len(total)), total, marker="o", ms=3, label="all groups")
    if alignment.warp == "per-joint" and joint is not None:
        own = alignment.results[alignment.group_names.index(joint)].cost_history
        ax2 = ax.twinx()
        ax2.plot(np.arange(len(own)), own, marker="s", ms=3, color="#d62728", label=joint)
        ax2.set_ylabel(f"E ({joint})", color="#d62728")
    ax.set_xlabel("round (0: first time warp, a = 1, b = 0)")
    ax.set_ylabel("E (all groups)")
    status = "converged" if alignment.converged else "not converged"
    ax.set_title(f"cost per iteration ({alignment.iterations} rounds, {status})")
    return ax


def plot_alignment(alignment: MotionAlignment, joint: str | None = None, frame: int | None = None) -> Figure:
    """One figure: cost matrix with path, a and b curves, and cost per iteration."""
    joint = joint or default_joint(alignment)
    fig = Figure(figsize=(11, 7), layout="constrained")
    grid = fig.add_gridspec(2, 2)
    plot_cost_matrix(alignment, joint, frame, fig.add_subplot(grid[:, 0]))
    sub = grid[0, 1].subgridspec(2, 1)
    ax_a = fig.add_subplot(sub[0])
    ax_b = fig.add_subplot(sub[1], sharex=ax_a)
    plot_scale_offset(alignment, joint, frame, (ax_a, ax_b))
    plot_cost_history(alignment, joint, fig.add_subplot(grid[1, 1]))
    fig.suptitle(
        f"{Path(alignment.adult.name).name or 'adult'} -> {Path(alignment.child.name).name or 'child'}"
    )
    return fig


def _frame_line(ax: Axes, frame: int) -> None:
    line = ax.axvline(frame, color=FRAME_COLOR, lw=1)

    def move(f: int) -> None:
        line.set_xdata([f, f])

    _on_frame(ax, move, line)


def plot_trajectories(
    alignment: MotionAlignment,
    joint: str,
    translated: Motion | None = None,
    frame: int | None = None,
    axes: Sequence[Axes] | None = None,
) -> tuple[Axes, ...]:
    """The selected joint's local channels: adult, warped adult, child and translated.

    All in the child's normalized units (the warp's space): the adult ``u`` on its
    own frames (green), the warped adult ``a[p] u[p] + b[p]`` on the child's frames
    (green, dashed), the child ``v`` (red) and, when given, the translated motion in
    local coordinates normalized with the child's statistics (blue). One axes per
    channel; ``frame`` draws a vertical line at that frame (each curve is indexed by
    its own frames, as the 3D scene shows them).

    Parameters
    ----------
    alignment
        An alignment holding the joint's warp.
    joint
        Joint name.
    translated
        The translated motion, on the training skeleton structure.
    frame
        Current frame.
    axes
        Three axes to draw into; a new figure when None.

    Returns
    -------
    tuple of Axes
        One per channel (x, y, z of the joint's local position).
    """
    cols = alignment.columns_of(joint)
    if axes is None:
        fig = Figure(figsize=(5, 5), layout="constrained")
        axes = tuple(fig.subplots(len(cols), 1, sharex=True))
    axes = tuple(axes)
    if len(axes) != len(cols):
        raise ExplorerError(f"plot_trajectories needs {len(cols)} axes for {joint!r}, got {len(axes)}")
    names = [n.split(".", 1)[1] for n in np.array(alignment.adult.channel_names)[cols]]
    u, v = alignment.u[:, cols], alignment.v[:, cols]
    warped = alignment.warped()[:, cols]
    trans = None
    if translated is not None:
        local = to_local(translated, up_axis=alignment.adult.up_axis)
        trans = alignment.child_stats.normalize(local.channels)[:, cols]
    c = TRAJECTORY_COLORS
    for k, ax in enumerate(axes):
        ax.plot(u[:, k], color=c["adult"], lw=1.2, label="adult")
        ax.plot(warped[:, k], color=c["warped"], lw=1.2, ls="--", label="warped adult")
        ax.plot(v[:, k], color=c["child"], lw=1.2, label="child")
        if trans is not None:
            ax.plot(trans[:, k], color=c["translated"], lw=1.2, label="translated")
        ax.set_ylabel(names[k])
        if frame is not None:
            _frame_line(ax, int(frame))
    axes[0].set_title(f"trajectories: {joint} (normalized local)")
    axes[0].legend(fontsize=7, ncol=4, loc="upper left", framealpha=0.6)
    axes[-1].set_xlabel("frame")
    return axes


def plot_singular_values(models: Sequence, joint: str, ax: Axes | None = None) -> Axes:
    """The identification's singular values for a joint's model, the chosen order marked.

    Parameters
    ----------
    models
        The translator's ``models_`` (:class:`~explorer.style.translator.ChannelModel`).
    joint
        Joint name; whole-body models are found as ``"body"``.
    ax
        Axes to draw into; a new figure when None.

    Returns
    -------
    Axes
        Singular values on a log scale; a solid line at the chosen order, a dotted one
        at the order the data support.
    """
    ax = _axes(ax, (4, 3))
    by_name = {m.name: m for m in models}
    model = by_name.get(joint, by_name.get("body"))
    if model is None or model.singular_values is None:
        ax.text(
            0.5, 0.5, f"no identified model for {joint}", ha="center", va="center", transform=ax.transAxes
        )
        ax.set_axis_off()
        return ax
    s = np.asarray(model.singular_values, dtype=float)
    n = np.arange(1, s.size + 1)
    ax.semilogy(n, np.maximum(s, np.finfo(float).tiny), marker="o", ms=3, color="#444444")
    ax.axvline(model.order, color=FRAME_COLOR, lw=1.5, label=f"order {model.order}")
    ax.axvline(
        model.supported_order, color="#1f5fd6", lw=1, ls=":", label=f"supported {model.supported_order}"
    )
    ax.set_xlabel("index")
    ax.set_ylabel("singular value")
    ax.set_title(f"identification: {model.name}")
    ax.legend(fontsize=7)
    return ax


def save_figure(fig: Figure, path: str | Path, dpi: int = 100) -> None:
    """Write a figure as PNG atomically."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    with atomic_write(path, "wb") as handle:
        handle.write(buffer.getvalue())
