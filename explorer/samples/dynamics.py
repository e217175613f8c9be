"""How a procedural child moves differently in time: shifted, lagged and ringing joint curves.

A static map (per-channel mean and deviation, :class:`explorer.evaluate.baselines.StatsMapBaseline`)
turns the adult's pose into the child's at the same phase; it cannot make one body part early
or late against another, overshoot a target or ring after an impact. :func:`follow` gives a
curve those dynamics: it shifts the curve in time and passes it through an under-damped
second-order filter, ``x'' = w^2 (u - x) - 2 zeta w x'``, from a given frame on, starting in
the curve's own state there (same value and rate, so joining the curve is C1).
:func:`explorer.samples.jump.jump_motion` applies it to a style's arm swing and elbow
(shifted and filtered over the whole jump) and to its legs from touch-down on (the landing
crouch overshoots and the hips bounce while the toes stay planted).

The sample child (:data:`explorer.samples.jump.CHILD_STYLE`) uses the shift alone, 87 ms
early, the median arm-against-leg lag of the real child pairs (``benchmarks/child_dynamics.py``);
the filters stay off, as the real jump shows no second-order response (0 % of statistics
mapping's residual removed on the Xia childlike jump's legs and hips).
"""

from __future__ import annotations

import numpy as np

__all__ = ["follow", "SUBSTEPS"]

SUBSTEPS = 16
"""Integration steps per frame (semi-implicit Euler, input interpolated linearly)."""


def follow(
    curve: np.ndarray, fps: float, hz: float, damping: float, shift: float = 0.0, start: int = 0
) -> np.ndarray:
    """``curve`` (T,) shifted by ``shift`` seconds and through a second-order filter from ``start`` on.

    Parameters
    ----------
    curve
        The curve, one value per frame.
    fps
        Frame rate.
    hz
        Natural frequency of the filter; 0 for no filter (only the shift).
    damping
        Damping ratio (below 1: it overshoots and rings).
    shift
        Seconds the curve is moved later (negative: earlier); values beyond the ends are the
        end values.
    start
        First filtered frame: before it the output is the shifted curve, from it on the
        filter, starting at the shifted curve's value and rate there.

    Returns
    -------
    numpy.ndarray
        Shape (T,).

    Examples
    --------
    >>> step = np.r_[np.zeros(10), np.ones(50)]
    >>> out = follow(step, 60.0, hz=3.0, damping=0.3)
    >>> bool(out.max() > 1.3), round(float(out[-1]), 2)
    (True, 1.0)
    """
    frames = np.arange(curve.shape[0], dtype=float)
    shifted = np.interp(frames - shift * fps, frames, curve)
    if hz <= 0:
        return shifted
    w, dt = 2 * np.pi * hz, 1.0 / (fps * SUBSTEPS)
    out = shifted.copy()
    rate = np.gradient(shifted) * fps
    x, v = shifted[start], rate[start]
    for t in range(start + 1, curve.shape[0]):
        for k in range(1, SUBSTEPS + 1):
            u = shifted[t - 1] + (shifted[t] - shifted[t - 1]) * k / SUBSTEPS
            v += dt * (w * w * (u - x) - 2.0 * damping * w * v)
            x += dt * v
        out[t] = x
    return out
