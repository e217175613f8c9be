"""Time-warp arithmetic for translation: inverse warps, warp rates, retiming.

A DTW path ``p`` (shape (T',)) gives for each child frame the adult frame it
matches. Translation works the other way round, in the adult's (input's) time:
``inverse_warp`` gives for each adult frame the (fractional) child frame it
corresponds to, and ``warp_rate`` its derivative, the local number of child frames
per adult frame (method.md section 5). ``retime`` resamples channels onto the
uniform frames of the child's time from an integrated rate.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import gaussian_filter1d

from explorer.errors import MotionDataError
from explorer.motion.resample import interpolate_frames

__all__ = [
    "inverse_warp",
    "smooth_inverse_warp",
    "warp_rate",
    "retime",
    "times_from_rate",
    "DEFAULT_RATE_SMOOTHING",
]

DEFAULT_RATE_SMOOTHING = 0.05
"""Seconds: the Gaussian that smooths a warp rate (DTW paths are staircases)."""


def inverse_warp(path: np.ndarray, n_adult: int) -> np.ndarray:
    """Child frame (fractional) of every adult frame, shape (T,).

    An adult frame used by several child frames maps to their mean; an adult
    frame the warp deletes is interpolated between its neighbours. The result is
    non-decreasing, starts at 0 and ends at T' - 1.

    Examples
    --------
    >>> inverse_warp(np.array([0, 0, 1, 3]), 4).tolist()
    [0.0, 2.0, 2.5, 3.0]
    """
    path = np.asarray(path, dtype=np.intp)
    counts = np.bincount(path, minlength=n_adult).astype(float)
    sums = np.bincount(path, weights=np.arange(len(path), dtype=float), minlength=n_adult)
    used = counts > 0
    frames = np.arange(n_adult, dtype=float)
    q = np.interp(frames, frames[used], sums[used] / counts[used])
    q[0], q[-1] = 0.0, len(path) - 1.0
    return np.maximum.accumulate(q)


def smooth_inverse_warp(
    path: np.ndarray, n_adult: int, fps: float, smoothing: float = DEFAULT_RATE_SMOOTHING
) -> np.ndarray:
    """:func:`inverse_warp` smoothed by a Gaussian of ``smoothing`` seconds (ends kept).

    A DTW path at a high frame rate is a staircase that alternates repetitions and
    deletions; resampling the child along it unsmoothed puts that zigzag into the
    training outputs as jitter.
    """
    q = inverse_warp(path, n_adult)
    sigma = smoothing * fps
    if sigma > 0 and n_adult > 2:
        q = gaussian_filter1d(q, sigma, mode="nearest")
        q = np.maximum.accumulate(np.clip(q, 0.0, len(path) - 1.0))
    return q


def warp_rate(
    path: np.ndarray,
    n_adult: int,
    fps: float,
    smoothing: float = DEFAULT_RATE_SMOOTHING,
    still: np.ndarray | None = None,
) -> np.ndarray:
    """Child frames per adult frame along the warp, smoothed, shape (T,).

    Parameters
    ----------
    path
        DTW path, shape (T',).
    n_adult
        T.
    fps
        Frame rate, for the smoothing.
    smoothing
        Seconds of Gaussian smoothing.
    still
        Optional bool mask (T,) of adult frames where the adult stands still. There
        many child frames match one pose equally well and the path repeats or skips
        at will, so the inverse warp is replaced by a straight line across each still
        stretch: the rate there is the ratio of the two still durations.
    """
    q = inverse_warp(path, n_adult)
    if still is not None and still.any() and not still.all():
        frames = np.arange(n_adult)
        anchors = ~np.asarray(still, bool)
        anchors[[0, -1]] = True
        q = np.interp(frames, frames[anchors], q[anchors])
    rate = np.gradient(q) if n_adult > 1 else np.ones(1)
    sigma = smoothing * fps
    if sigma > 0 and n_adult > 2:
        rate = gaussian_filter1d(rate, sigma, mode="nearest")
    return np.maximum(rate, 0.0)


def times_from_rate(rate: np.ndarray) -> np.ndarray:
    """Child time (in child frames) of every input frame: 0 at the first, then the
    running sum of the rate (trapezoidal), shape (T,)."""
    rate = np.maximum(np.asarray(rate, dtype=np.float64), 0.0)
    if rate.size < 2:
        return np.zeros(rate.size)
    return np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]))])


def retime(values: np.ndarray, child_time: np.ndarray) -> np.ndarray:
    """Resample (T, ...) values given at child times ``child_time`` onto uniform child frames.

    Parameters
    ----------
    values
        Channels in input time, shape (T, ...).
    child_time
        Non-decreasing child time of each input frame, shape (T,), starting at 0.

    Returns
    -------
    numpy.ndarray
        Shape (round(child_time[-1]) + 1, ...).
    """
    child_time = np.asarray(child_time, dtype=np.float64)
    if np.any(np.diff(child_time) < 0):
        raise MotionDataError("the child time must not decrease")
    n_out = int(round(child_time[-1])) + 1
    if n_out < 2:
        raise MotionDataError(
            "the predicted timing collapses the motion to one frame; use timing 'input' or 'reference'"
        )
    targets = np.linspace(0.0, child_time[-1], n_out)
    # input frame (fractional) of every uniform child frame: invert the monotone map
    strictly = child_time + np.arange(len(child_time)) * 1e-12
    frames = np.interp(targets, strictly, np.arange(len(child_time), dtype=float))
    return interpolate_frames(values, frames)
