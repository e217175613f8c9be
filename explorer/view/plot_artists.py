"""The plots' bookkeeping: the artists each ``plot_*`` made, the frame markers, the axis limits.

:mod:`explorer.view.plots` draws; this module remembers, per axes, the artists a
plot made (so that its ``update_*`` sets their data instead of drawing new ones),
the current-frame markers and how to move them (:func:`set_frame`, :func:`frame_tracks`),
and how an update rescales an axes (:func:`_rescale`).
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from explorer.errors import ExplorerError

__all__ = [
    "frame_artists",
    "frame_tracks",
    "set_frame",
    "STEP_COLORS",
    "FRAME_COLOR",
    "TRAJECTORY_COLORS",
]

STEP_COLORS = {"repeat": "#d62728", "step": "#ffffff", "delete": "#1f77b4"}
"""Path markers: repetitions (step 0) red, deletions (step 2) blue."""
FRAME_COLOR = "orange"
"""Color of the current-frame marker or line."""
TRAJECTORY_COLORS = {"adult": "#2ca02c", "warped": "#2ca02c", "child": "#d62728", "translated": "#1f5fd6"}
"""Adult green (warped adult dashed), child red, translated blue, as in the 3D scene."""

_FRAME_MOVERS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_LAST_FRAME: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_HANDLES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""Axes -> the artists its ``plot_*`` made (one of the ``_*Artists`` classes below)."""


def _on_frame(ax: Axes, artist: Line2D, frame: int, positions: Callable[[np.ndarray], np.ndarray]) -> None:
    """Register ``artist`` as a frame marker of ``ax`` and show it at ``frame`` (see :func:`set_frame`).

    ``positions(frames)`` gives the marker's data (its ``xydata``, in the artist's own
    transform) at each of ``frames``, shape (len(frames), K, 2): vectorized, so that
    :func:`frame_tracks` places it at every frame of a clip of any length at once. A
    marker already registered for ``artist`` is replaced (an update brings a new path).
    """
    markers = [(m, a) for m, a in _FRAME_MOVERS.get(ax, ()) if a is not artist]
    _FRAME_MOVERS[ax] = [*markers, (positions, artist)]
    _move(ax, positions, artist, int(frame))


def _vertical(x: np.ndarray) -> np.ndarray:
    """The data of vertical lines (an ``axvline``'s: y in axes fractions) at each of ``x``: (N, 2, 2)."""
    x = np.asarray(x, dtype=float)
    return np.stack([np.stack([x, np.zeros_like(x)], -1), np.stack([x, np.ones_like(x)], -1)], axis=1)


def _move(ax: Axes, positions: Callable[[np.ndarray], np.ndarray], artist: Line2D, frame: int) -> None:
    xy = positions(np.array([frame]))[0]
    artist.set_data(xy[:, 0], xy[:, 1])
    _LAST_FRAME[ax] = frame


def _handles(ax: Axes, kind: type, plot: str):
    handles = _HANDLES.get(ax)
    if not isinstance(handles, kind):
        raise ExplorerError(f"{plot} needs axes drawn by {plot.replace('update_', 'plot_')}; replot instead")
    return handles


@dataclass(frozen=True)
class _CostMatrixArtists:
    image: Artist
    path: Artist
    repeats: Artist
    deletes: Artist
    counts: Artist
    marker: Artist | None


@dataclass(frozen=True)
class _ScaleOffsetArtists:
    scale: tuple
    offset: tuple
    frame_lines: tuple


@dataclass(frozen=True)
class _CostHistoryArtists:
    total: Artist
    own: Artist | None


@dataclass(frozen=True)
class _TrajectoryArtists:
    lines: dict


@dataclass(frozen=True)
class _SingularValueArtists:
    values: Artist
    order: Artist
    supported: Artist


def _rescale(ax: Axes) -> None:
    """Fit the axes' limits to its data (matplotlib's margins)."""
    ax.relim()
    ax.autoscale_view()


def frame_artists(figure: Figure) -> list:
    """The current-frame markers and lines of every plot in ``figure``."""
    return [artist for ax in figure.axes for _, artist in _FRAME_MOVERS.get(ax, ())]


def set_frame(figure: Figure, frame: int) -> list:
    """Move the current-frame markers of every plot in ``figure`` without redrawing the rest.

    Plots drawn with a ``frame`` argument register their marker; this moves them
    all and returns them (to draw them over a saved background, or call ``figure.canvas.draw_idle()``).
    """
    moved = []
    for ax in figure.axes:
        for positions, artist in _FRAME_MOVERS.get(ax, ()):
            _move(ax, positions, artist, int(frame))
            moved.append(artist)
    return moved


def frame_tracks(figure: Figure, n_frames: int) -> list[tuple[Line2D, np.ndarray]]:
    """Every frame marker of ``figure`` with its place at each frame, in display pixels.

    Returns
    -------
    list of (Line2D, ndarray)
        Each marker and its points at frames ``0 .. n_frames - 1``, shape
        (n_frames, K, 2), in the figure's display coordinates (pixels from the lower
        left corner), as the figure is laid out now.
    """
    frames = np.arange(max(int(n_frames), 1))
    out = []
    for ax in figure.axes:
        for positions, artist in _FRAME_MOVERS.get(ax, ()):
            xy = np.asarray(positions(frames), dtype=float)
            shown = artist.get_transform().transform(xy.reshape(-1, 2)).reshape(xy.shape)
            out.append((artist, shown))
    return out
