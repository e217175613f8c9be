"""Resampling motions and channel arrays in time (linear interpolation, vectorized)."""

from __future__ import annotations

import numpy as np

from explorer.errors import MotionDataError
from explorer.motion.motion import Motion

__all__ = ["resample", "interpolate_frames", "resample_channels"]


def interpolate_frames(values: np.ndarray, frames: np.ndarray) -> np.ndarray:
    """Values at fractional frame indices by linear interpolation along axis 0.

    Parameters
    ----------
    values
        Shape (T, ...).
    frames
        Fractional indices in [0, T - 1], shape (N,); clipped to that range.

    Returns
    -------
    numpy.ndarray
        Shape (N, ...).

    Examples
    --------
    >>> interpolate_frames(np.array([0.0, 10.0, 20.0]), np.array([0.5, 1.25])).tolist()
    [5.0, 12.5]
    """
    values = np.asarray(values, dtype=np.float64)
    n = values.shape[0]
    f = np.clip(np.asarray(frames, dtype=np.float64), 0.0, n - 1)
    lo = np.minimum(np.floor(f).astype(np.intp), max(n - 2, 0))
    hi = np.minimum(lo + 1, n - 1)
    w = (f - lo).reshape((-1,) + (1,) * (values.ndim - 1))
    return (1.0 - w) * values[lo] + w * values[hi]


def resample_channels(values: np.ndarray, n_frames: int) -> np.ndarray:
    """Stretch (T, ...) values to ``n_frames`` frames spanning the same first and last frame."""
    if n_frames < 1:
        raise MotionDataError(f"cannot resample to {n_frames} frames")
    values = np.asarray(values, dtype=np.float64)
    if n_frames == 1:
        return values[:1].copy()
    return interpolate_frames(values, np.linspace(0.0, values.shape[0] - 1, n_frames))


def resample(motion: Motion, fps: float) -> Motion:
    """The motion at another frame rate, over the same time span (first frame kept).

    Parameters
    ----------
    motion
        Source motion.
    fps
        New frame rate (> 0).
    """
    if not np.isfinite(fps) or fps <= 0:
        raise MotionDataError(f"frame rate must be positive, got {fps}")
    span = (motion.n_frames - 1) / motion.fps
    n = int(np.floor(span * fps + 1e-9)) + 1
    frames = np.arange(n) * (motion.fps / fps)
    return motion.with_positions(interpolate_frames(motion.positions, frames), fps=fps)
