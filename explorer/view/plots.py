"""Plots of the method's results (matplotlib), each a function from results to a figure.

Every ``plot_*`` function draws into a given :class:`matplotlib.axes.Axes` (or a
new figure) and returns what it drew into, so the window, the notebook and the
command line compose them freely. Figures are made with
:class:`matplotlib.figure.Figure` directly: no pyplot state, no GUI backend.
A ``frame`` argument adds a marker or line at the current frame.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from explorer.align.motions import MotionAlignment
from explorer.formats.atomic import atomic_write

__all__ = [
    "plot_cost_matrix",
    "plot_scale_offset",
    "plot_cost_history",
    "plot_alignment",
    "default_joint",
    "save_figure",
    "STEP_COLORS",
]

STEP_COLORS = {"repeat": "#d62728", "step": "#ffffff", "delete": "#1f77b4"}
"""Path markers: repetitions (step 0) red, deletions (step 2) blue."""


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
        ax.scatter([path[f]], [f], s=60, facecolor="none", edgecolor="orange", lw=2, zorder=4)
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
            ax.axvline(t, color="orange", lw=1)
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


def save_figure(fig: Figure, path: str | Path, dpi: int = 100) -> None:
    """Write a figure as PNG atomically."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    with atomic_write(path, "wb") as handle:
        handle.write(buffer.getvalue())
