"""Time warp: the monotone frame correspondence of iterative motion warping.

A path ``p`` maps every child (output) frame ``i'`` to an adult (input) frame
``p[i']`` with ``p[0] = 0``, ``p[-1] = T - 1`` and steps ``p[i'+1] - p[i']`` of 0
(the adult frame is repeated), 1, or 2 (one adult frame is deleted). It is found by
dynamic programming over the child frames, each row vectorized over the adult axis.

Costs are stored in a *window* layout: ``costs[i', k]`` is the cost of adult frame
``lo[i'] + k``. Without a band ``lo = 0`` and the window is the whole adult axis; with
a band of half-width ``w`` only adult frames within ``w`` of the diagonal from
(0, 0) to (T'-1, T-1) are kept, so the work is O(T' w) instead of O(T' T).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.errors import AlignmentError

__all__ = ["TimeWarp", "Window", "frame_costs", "time_warp", "check_lengths", "window"]


@dataclass(frozen=True, eq=False)
class TimeWarp:
    """Result of a time warp.

    Attributes
    ----------
    path
        Adult frame of every child frame, shape (T',), int, non-decreasing.
    cost
        Sum of the frame costs along the path.
    """

    path: np.ndarray
    cost: float


@dataclass(frozen=True, eq=False)
class Window:
    """Which adult frames each child frame may be matched with.

    Attributes
    ----------
    lo
        First adult frame of each child frame's window, shape (T',).
    width
        Number of adult frames in every window.
    valid
        Whether window cell ``k`` of child frame ``i'`` (adult frame ``lo[i'] + k``) is
        inside the band, shape (T', width), bool.
    """

    lo: np.ndarray
    width: int
    valid: np.ndarray


def check_lengths(
    n_adult: int, n_child: int, *, deletions: bool = True, max_repeats: int | None = None
) -> None:
    """Raise AlignmentError unless a path exists between clips of these lengths.

    Parameters
    ----------
    n_adult, n_child
        Number of adult (input) frames T and child (output) frames T'.
    deletions, max_repeats
        The step rules (see :func:`time_warp`).

    Raises
    ------
    AlignmentError
        For a clip shorter than 2 frames or lengths no admissible path joins; the
        message says what to change.

    Examples
    --------
    >>> check_lengths(150, 152)
    >>> check_lengths(10, 4)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    explorer.errors.AlignmentError: the adult clip (10 frames) is too long for the child clip (4 frames): ...
    """
    for who, n in (("adult", n_adult), ("child", n_child)):
        if n < 2:
            raise AlignmentError(
                f"the {who} clip has {n} frame(s); a time warp needs at least 2 frames in each clip"
            )
    if deletions and n_adult > 2 * n_child - 1:
        raise AlignmentError(
            f"the adult clip ({n_adult} frames) is too long for the child clip ({n_child} frames): "
            f"a warp that deletes at most every other adult frame reaches at most {2 * n_child - 1} "
            "adult frames; trim the adult clip or resample it to a lower frame rate"
        )
    if not deletions and n_adult > n_child:
        raise AlignmentError(
            f"with deletions off the adult clip ({n_adult} frames) cannot be longer than the child "
            f"clip ({n_child} frames); allow deletions or trim the adult clip"
        )
    if max_repeats is not None and n_child > (max_repeats + 1) * n_adult:
        raise AlignmentError(
            f"the child clip ({n_child} frames) is too long for the adult clip ({n_adult} frames) "
            f"with at most {max_repeats} repetition(s) in a row (at most {(max_repeats + 1) * n_adult} "
            "child frames); raise max_repeats (or set it to None) or trim the child clip"
        )


def window(n_child: int, n_adult: int, band: int | None = None) -> Window:
    """The window of adult frames each child frame may use.

    Parameters
    ----------
    n_child, n_adult
        T' and T.
    band
        Half-width in adult frames around the diagonal from (0, 0) to (T'-1, T-1);
        None for no band.

    Returns
    -------
    Window
        ``lo`` (T',), ``width`` and ``valid`` (T', width).

    Examples
    --------
    >>> w = window(5, 5, band=1)
    >>> w.width, w.lo.tolist()
    (3, [0, 0, 1, 2, 2])
    """
    if band is None:
        return Window(np.zeros(n_child, dtype=np.intp), n_adult, np.ones((n_child, n_adult), bool))
    centre = np.arange(n_child) * ((n_adult - 1) / max(n_child - 1, 1))
    first = np.clip(np.ceil(centre - band - 1e-9), 0, n_adult - 1).astype(np.intp)
    last = np.clip(np.floor(centre + band + 1e-9), 0, n_adult - 1).astype(np.intp)
    width = int((last - first).max()) + 1
    lo = np.minimum(first, n_adult - width)
    cols = lo[:, None] + np.arange(width)
    valid = (cols >= first[:, None]) & (cols <= last[:, None])
    return Window(lo, width, valid)


def frame_costs(warped: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Squared distance between every child frame and every (warped) adult frame.

    Parameters
    ----------
    warped
        Adult channels, already scaled and offset (``a * u + b``), shape (T, C).
    v
        Child channels, shape (T', C).

    Returns
    -------
    numpy.ndarray
        Costs, shape (T', T), computed with one matrix product.

    Examples
    --------
    >>> frame_costs(np.array([[0.0], [1.0]]), np.array([[1.0], [3.0]])).tolist()
    [[1.0, 0.0], [9.0, 4.0]]
    """
    warped = np.asarray(warped, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    cost = (v * v).sum(axis=1)[:, None] + (warped * warped).sum(axis=1)[None, :] - 2.0 * (v @ warped.T)
    return np.maximum(cost, 0.0)


def time_warp(
    cost: np.ndarray,
    *,
    deletions: bool = True,
    max_repeats: int | None = None,
    band: int | None = None,
) -> TimeWarp:
    """The path of least total cost.

    Parameters
    ----------
    cost
        Frame costs, shape (T', T): child frame ``i'`` against adult frame ``p``
        (see :func:`frame_costs`).
    deletions
        Allow steps of 2 (one adult frame skipped). Off gives Hsu's original warp.
    max_repeats
        Most consecutive repetitions (steps of 0); None for no limit.
    band
        Only adult frames within this many frames of the diagonal; None for all.

    Returns
    -------
    TimeWarp
        The path (T',) and its cost.

    Raises
    ------
    AlignmentError
        When no path satisfies the rules (lengths, band), or the costs are not finite.

    Examples
    --------
    >>> u = np.array([[0.0], [1.0], [2.0]])
    >>> v = np.array([[0.0], [0.0], [2.0]])
    >>> time_warp(frame_costs(u, v)).path.tolist()
    [0, 0, 2]
    """
    cost = np.asarray(cost, dtype=np.float64)
    if cost.ndim != 2:
        raise AlignmentError(f"frame costs must have shape (T', T), got {cost.shape}")
    n_child, n_adult = cost.shape
    check_lengths(n_adult, n_child, deletions=deletions, max_repeats=max_repeats)
    bad = ~np.isfinite(cost)
    if bad.any():
        i, p = np.argwhere(bad)[0]
        raise AlignmentError(f"frame cost of child frame {i} against adult frame {p} is not finite")
    win = window(n_child, n_adult, band)
    if band is None:
        windowed = cost
    else:
        cols = win.lo[:, None] + np.arange(win.width)
        windowed = np.where(win.valid, np.take_along_axis(cost, cols, axis=1), np.inf)
    paths, totals = warp_paths(
        windowed[:, :, None], win.lo, n_adult, deletions=deletions, max_repeats=max_repeats
    )
    return TimeWarp(paths[0], float(totals[0]))


def warp_paths(
    costs: np.ndarray,
    lo: np.ndarray,
    n_adult: int,
    *,
    deletions: bool = True,
    max_repeats: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Optimal paths for a batch of cost tables in window layout (the DP core).

    Parameters
    ----------
    costs
        Shape (T', W, G): ``costs[i', k, g]`` is the cost of adult frame ``lo[i'] + k``
        in problem ``g``; ``inf`` marks cells outside the band. (Problems on the last
        axis, so that each DP row works on contiguous blocks.)
    lo
        Window starts, shape (T',); ``lo[0] = 0`` and ``lo[-1] + W = T``.
    n_adult
        T.
    deletions, max_repeats
        Step rules, as in :func:`time_warp`.

    Returns
    -------
    paths : numpy.ndarray
        Shape (G, T'), int.
    totals : numpy.ndarray
        Path costs, shape (G,).

    Raises
    ------
    AlignmentError
        When the last cell cannot be reached (band too narrow).
    """
    costs = np.asarray(costs, dtype=np.float64)
    lo = np.asarray(lo, dtype=np.intp)
    if max_repeats is None:
        return _dp_free(costs, lo, n_adult, deletions)
    return _dp_limited(costs, lo, n_adult, deletions, int(max_repeats))


def _unreachable() -> AlignmentError:
    return AlignmentError(
        "no admissible path reaches the last frames inside the band; widen the band "
        "(or set it to None), allow deletions or raise max_repeats"
    )


def _dp_free(costs: np.ndarray, lo: np.ndarray, n_adult: int, deletions: bool):
    """DP without a repetition limit: one state per cell.

    Two padded row buffers (adult frame p at index p + 2, inf elsewhere) alternate,
    and the comparisons are written straight into the back-pointer arrays.
    """
    n_child, width, n_groups = costs.shape
    old = np.full((n_adult + 2, n_groups), np.inf)
    new = np.full((n_adult + 2, n_groups), np.inf)
    is_rep = np.zeros((n_child, width, n_groups), dtype=bool)
    is_del = np.zeros((n_child, width, n_groups), dtype=bool)
    best = np.empty((width, n_groups))
    old[2] = costs[0, 0]
    for i in range(1, n_child):
        lp, l = lo[i - 1], lo[i]
        diag = old[l + 1 : l + 1 + width]
        rep = old[l + 2 : l + 2 + width]
        np.less(rep, diag, out=is_rep[i])
        np.minimum(diag, rep, out=best)
        if deletions:
            dele = old[l : l + width]
            np.less(dele, best, out=is_del[i])
            np.minimum(best, dele, out=best)
        np.add(costs[i], best, out=new[l + 2 : l + 2 + width])
        old[lp + 2 : lp + 2 + width] = np.inf
        old, new = new, old
    totals = old[n_adult + 1].copy()
    if not np.isfinite(totals).all():
        raise _unreachable()
    paths = np.empty((n_groups, n_child), dtype=np.intp)
    p = np.full(n_groups, n_adult - 1, dtype=np.intp)
    paths[:, -1] = p
    g = np.arange(n_groups)
    for i in range(n_child - 1, 0, -1):
        cell = p - lo[i]
        step = np.where(is_del[i, cell, g], 2, np.where(is_rep[i, cell, g], 0, 1))
        p = p - step
        paths[:, i - 1] = p
    return paths, totals


def _dp_limited(costs: np.ndarray, lo: np.ndarray, n_adult: int, deletions: bool, k: int):
    """DP with at most ``k`` consecutive repetitions: state r = repetitions so far."""
    n_child, width, n_groups = costs.shape
    g = np.arange(n_groups)[None, :]
    buf = np.full((n_adult + 2, k + 1, n_groups), np.inf)  # adult frame p at index p + 2
    back_step = np.empty((n_child, width, n_groups), dtype=np.int8)
    back_r = np.empty((n_child, width, n_groups), dtype=np.int16)
    prev = np.full((width, k + 1, n_groups), np.inf)
    prev[0, 0] = costs[0, 0]
    span = np.arange(width + 2)[:, None]
    for i in range(1, n_child):
        lp, l = lo[i - 1], lo[i]
        buf[lp + 2 : lp + 2 + width] = prev
        near = buf[l : l + width + 2]  # adult frames l - 2 .. l + width - 1
        r_arg = near.argmin(axis=1)  # (W + 2, G): best repetition state per frame
        r_min = np.take_along_axis(near, r_arg[:, None, :], axis=1)[:, 0, :]
        best = r_min[1 : 1 + width]
        step = np.ones((width, n_groups), dtype=np.int8)
        if deletions:
            dele = r_min[:width]
            del_better = dele < best
            best = np.where(del_better, dele, best)
            step[del_better] = 2
        back_step[i] = step
        back_r[i] = r_arg[span[2:] - step, g]
        new = np.empty_like(prev)
        new[:, 0] = costs[i] + best
        if k > 0:
            new[:, 1:] = costs[i][:, None, :] + near[2:, :-1]
        prev = new
        buf[lp + 2 : lp + 2 + width] = np.inf
    end = n_adult - 1 - lo[-1]
    r = prev[end].argmin(axis=0)
    totals = prev[end].min(axis=0)
    if not np.isfinite(totals).all():
        raise _unreachable()
    paths = np.empty((n_groups, n_child), dtype=np.intp)
    p = np.full(n_groups, n_adult - 1, dtype=np.intp)
    paths[:, -1] = p
    gi = np.arange(n_groups)
    for i in range(n_child - 1, 0, -1):
        cell = p - lo[i]
        moved = r == 0
        step = np.where(moved, back_step[i, cell, gi], 0)
        r = np.where(moved, back_r[i, cell, gi], r - 1)
        p = p - step
        paths[:, i - 1] = p
    return paths, totals
