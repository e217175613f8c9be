"""How a procedural child moves differently in time: one body part early against the others.

A static map (per-channel mean and deviation, :class:`explorer.evaluate.baselines.StatsMapBaseline`)
turns the adult's pose into the child's at the same phase; it cannot make one body part early
or late against another. :func:`shifted` moves a joint curve in time;
:func:`explorer.samples.jump.jump_motion` applies it to a style's arm swing and elbow.

The sample child (:data:`explorer.samples.jump.CHILD_STYLE`) swings its arms 87 ms early, the
median arm-against-leg lag of the real child pairs (``benchmarks/child_dynamics.py``). No
second-order response (overshoot, a landing bounce) is planted: the real jump shows none (0 % of
statistics mapping's residual removed on the Xia childlike jump's legs and hips by such a
filter; docs/notes/bodies_and_samples.md).
"""

from __future__ import annotations

import numpy as np

__all__ = ["shifted"]


def shifted(curve: np.ndarray, fps: float, seconds: float) -> np.ndarray:
    """``curve`` (T,) moved ``seconds`` later (negative: earlier), interpolated linearly
    between frames; values beyond the ends are the end values.

    Examples
    --------
    >>> shifted(np.arange(6.0), 10.0, -0.1)
    array([1., 2., 3., 4., 5., 5.])
    """
    frames = np.arange(curve.shape[0], dtype=float)
    return np.interp(frames - seconds * fps, frames, curve)
