"""The plots' bookkeeping: the artists each ``plot_*`` made, the frame markers, the axis limits.

:mod:`explorer.view.plots` draws; this module remembers, per axes, the artists a
plot made (so that its ``update_*`` sets their data instead of drawing new ones),
the current-frame markers and how to move them (:func:`set_frame`), and the rule
by which an update keeps or changes an axes' limits (:func:`_rescale`).
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from explorer.errors import ExplorerError

__all__ = [
    "data_artists",
    "frame_artists",
    "set_frame",
    "STEP_COLORS",
    "FRAME_COLOR",
    "TRAJECTORY_COLORS",
    "KEEP_FILL",
    "LIMIT_MARGIN",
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


def _on_frame(ax: Axes, mover: Callable[[int], None], artist, frame: int) -> None:
    """Register ``mover(frame)``, which moves ``artist``, this axes' frame marker (see :func:`set_frame`).

    A mover already registered for ``artist`` is replaced (an update brings a new path).
    """
    movers = [(m, a) for m, a in _FRAME_MOVERS.get(ax, ()) if a is not artist]

    def move(t: int) -> None:
        _LAST_FRAME[ax] = int(t)
        mover(int(t))

    _FRAME_MOVERS[ax] = [*movers, (move, artist)]
    _LAST_FRAME[ax] = int(frame)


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

    def changing(self, ax: Axes) -> list:
        # the spines are redrawn over the image, as in a full draw
        return [self.image, self.path, self.repeats, self.deletes, self.counts, *ax.spines.values()]


@dataclass(frozen=True)
class _ScaleOffsetArtists:
    scale: tuple
    offset: tuple
    frame_lines: tuple

    def changing(self, ax: Axes) -> list:
        lines = self.scale if ax is self.scale[0].axes else self.offset
        return [*lines, ax.yaxis]


@dataclass(frozen=True)
class _CostHistoryArtists:
    total: Artist
    own: Artist | None

    def changing(self, ax: Axes) -> list:
        if self.own is not None and ax is self.own.axes:
            return [self.own, ax.yaxis]
        return [self.total, ax.title, ax.xaxis, ax.yaxis]


@dataclass(frozen=True)
class _TrajectoryArtists:
    lines: dict

    def changing(self, ax: Axes) -> list:
        return [*self.lines.get(ax, {}).values(), ax.yaxis]


@dataclass(frozen=True)
class _SingularValueArtists:
    values: Artist
    order: Artist
    supported: Artist

    def changing(self, ax: Axes) -> list:
        return [self.values, self.order, self.supported, ax.legend_, ax.title, ax.xaxis, ax.yaxis]


def data_artists(figure: Figure) -> list:
    """The artists the ``update_*`` functions change in ``figure``'s plots.

    Data (images, lines, markers), texts that hold results (counts, rounds) and the
    axis objects whose limits follow the data; the same list after every update, in
    drawing order within each axes. Frame markers are in :func:`frame_artists`.
    """
    out = []
    for ax in figure.axes:
        handles = _HANDLES.get(ax)
        if handles is not None:
            out.extend(sorted(handles.changing(ax), key=lambda a: a.get_zorder()))
    return out


KEEP_FILL = 0.4
"""With ``keep_limits``, axis limits stay while the data fit inside them and span at
least this fraction of them."""
LIMIT_MARGIN = 0.1
"""With ``keep_limits``, new limits leave this fraction of the data's span free on each
side, so that data changing a little later still fit."""


def _rescale(ax: Axes, x: bool = True, keep: bool = False) -> bool:
    """Fit the axes' limits to its data; True when the limits changed.

    ``keep``: leave a limit pair as it is while the data fit inside it (see
    :data:`KEEP_FILL`); otherwise set it to the data's range plus a margin
    (:data:`LIMIT_MARGIN`), so that the tick labels change only now and then.
    """
    before = _limits(ax)
    ax.relim()
    if not keep:
        ax.autoscale_view(scalex=x)
    else:
        pairs = [(ax.dataLim.intervaly, ax.get_ylim, ax.set_ylim)]
        if x:
            pairs.append((ax.dataLim.intervalx, ax.get_xlim, ax.set_xlim))
        for interval, get, set_ in pairs:
            limits = _kept_limits(*interval, get())
            if limits is not None:
                set_(limits)
    return _limits(ax) != before


def _limits(ax: Axes) -> tuple:
    return tuple(ax.get_xlim()), tuple(ax.get_ylim())


def _kept_limits(lo: float, hi: float, current: tuple[float, float]) -> tuple[float, float] | None:
    """New limits for data in [lo, hi], or None to keep ``current``."""
    if not (np.isfinite(lo) and np.isfinite(hi)) or lo > hi:
        return None  # no data
    c_lo, c_hi = sorted(float(c) for c in current)
    least = 0.1 * max(abs(lo), abs(hi), 1.0)  # the smallest span shown (flat data)
    span = hi - lo
    if c_lo <= lo and hi <= c_hi and (span >= KEEP_FILL * (c_hi - c_lo) or c_hi - c_lo <= 1.001 * least):
        return None
    pad = LIMIT_MARGIN * span
    new_lo, new_hi = lo - pad, hi + pad
    if new_hi - new_lo < least:
        centre = 0.5 * (lo + hi)
        new_lo, new_hi = centre - 0.5 * least, centre + 0.5 * least
    return new_lo, new_hi


def _fixed(artists: list, ax: Axes, moved: bool) -> list:
    """``artists`` without ``ax``'s axis objects when its limits did not move."""
    if moved:
        return artists
    return [a for a in artists if a is not ax.xaxis and a is not ax.yaxis]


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
