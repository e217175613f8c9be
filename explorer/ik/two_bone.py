"""Two-bone inverse kinematics on joint positions: the middle joint (knee, elbow) placed so
that the chain's end reaches a wanted point, with the reach eased before full extension
("soft IK"); used for the legs by the foot clean-up (:mod:`explorer.ik.footik`) and for
the arms by :mod:`explorer.ik.reach`."""

from __future__ import annotations

import numpy as np

from explorer.motion.contacts import Leg
from explorer.motion.resample import smooth_in_time
from explorer.motion.skeleton import Skeleton

__all__ = ["soft_reach", "reach_geometry", "two_bone_ik", "knee_bend", "leg_lengths", "place_leg"]


def soft_reach(dist: np.ndarray, length: float | np.ndarray, softness: float | np.ndarray) -> np.ndarray:
    """Distances ``dist`` eased so that they approach ``length`` without reaching it.

    Within ``s = softness x length`` of full reach the distance follows
    ``L - s + s (1 - exp(-(d - (L - s)) / s))``: its value and slope are continuous, and it
    stays below ``length``. This is the usual "soft IK": a hard clamp at full reach makes
    the middle joint's speed unbounded as the chain straightens (the solved bend is
    ``sqrt(upper**2 - along**2)``), so a target hovering about full reach makes the elbow
    pop. ``softness`` (a number, or per frame like ``dist``) 0 leaves ``dist`` as it is.
    """
    width = np.asarray(softness, dtype=float) * np.asarray(length, dtype=float)
    if not np.any(width > 0):
        return dist
    start = length - width
    beyond = np.maximum(dist - start, 0.0)
    eased = start + width * (1.0 - np.exp(-beyond / np.maximum(width, 1e-12)))
    return np.where((width > 0) & (dist > start), eased, dist)


def reach_geometry(
    dist: np.ndarray,
    upper: float | np.ndarray,
    lower: float | np.ndarray,
    softness: float | np.ndarray = 0.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where two bones put their joint for a target at ``dist`` from the chain's root.

    Returns ``(d, along, radius)``: the distance reached (``dist`` eased by
    :func:`soft_reach`, within what the bones can span), and the middle joint's distance
    along the root-target line and off it. Shapes broadcast (a (T, 1) distance, or (T, K)
    distances tried per frame)."""
    d = np.clip(
        soft_reach(dist, upper + lower, softness), np.abs(upper - lower) + 1e-9, (upper + lower) * (1 - 1e-9)
    )
    along = (upper**2 - lower**2 + d**2) / (2 * d)
    return d, along, np.sqrt(np.maximum(upper**2 - along**2, 0.0))


def two_bone_ik(
    hip: np.ndarray,
    target: np.ndarray,
    knee: np.ndarray,
    upper: float,
    lower: float,
    softness: float | np.ndarray = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Knee and ankle positions that put the ankle at ``target`` (or as near as the leg reaches).

    Parameters
    ----------
    hip, target, knee
        Hip, wanted ankle and current knee positions, shape (T, 3); the knee gives the
        bend plane.
    upper, lower
        Thigh and shin lengths: numbers, or shape (T, 1) per frame.
    softness
        Fraction of the chain's length over which the reach eases out before full
        extension (:func:`soft_reach`), a number or shape (T, 1); 0: the target is reached
        wherever it can be.

    Returns
    -------
    (knee, ankle)
        Shape (T, 3) each; ``|knee - hip| = upper`` and ``|ankle - knee| = lower``.
    """
    span = target - hip
    dist = np.linalg.norm(span, axis=1, keepdims=True)
    axis = span / np.maximum(dist, 1e-12)
    d, along, radius = reach_geometry(dist, upper, lower, softness)
    bend = knee - hip
    bend = bend - np.sum(bend * axis, axis=1, keepdims=True) * axis
    norm = np.linalg.norm(bend, axis=1, keepdims=True)
    fallback = np.cross(axis, np.array([1.0, 0.0, 0.0]))
    fallback /= np.maximum(np.linalg.norm(fallback, axis=1, keepdims=True), 1e-12)
    bend = np.where(norm > 1e-9, bend / np.maximum(norm, 1e-12), fallback)
    new_knee = hip + along * axis + radius * bend
    return new_knee, hip + d * axis


def leg_lengths(pos: np.ndarray, leg: Leg) -> tuple[np.ndarray, np.ndarray]:
    """Per frame, the thigh and shin lengths (T, 1) of ``leg`` in positions ``pos`` (T, J, 3):
    the IK keeps the leg's own lengths, so a frame where nothing is pinned does not change."""
    upper = np.linalg.norm(pos[:, leg.knee] - pos[:, leg.hip], axis=1, keepdims=True)
    return upper, np.linalg.norm(pos[:, leg.ankle] - pos[:, leg.knee], axis=1, keepdims=True)


def knee_bend(
    hip: np.ndarray, knee: np.ndarray, ankle: np.ndarray, fps: float = 1.0, seconds: float = 0.0
) -> np.ndarray:
    """The knee's offset from its own hip-ankle line, (T, 3): the leg's bend plane, smoothed
    over a Gaussian of ``seconds`` at ``fps`` (:func:`~explorer.motion.resample.smooth_in_time`;
    0: none).

    Measured from the given leg's own axis, not from the solved one's: near full extension
    the knee is a centimetre off the line, and its offset from another axis (the hip towards
    a pinned ankle a few centimetres away) points wherever that axis leans, turning the bend
    plane from frame to frame (the Xia childlike walk as a new action: the right knee 17 times
    as jerky as before the clean-up). The smoothing sums the offsets as vectors, so a bent
    knee's plane outweighs a nearly straight one's.
    """
    axis = ankle - hip
    axis = axis / np.maximum(np.linalg.norm(axis, axis=1, keepdims=True), 1e-12)
    bend = knee - hip
    bend = bend - np.sum(bend * axis, axis=1, keepdims=True) * axis
    return smooth_in_time(bend, fps, seconds)


def place_leg(
    pos: np.ndarray,
    skeleton: Skeleton,
    leg: Leg,
    target: np.ndarray,
    moved: np.ndarray | None,
    lengths: tuple[np.ndarray, np.ndarray],
    toe_goal: np.ndarray,
    toe_weight: np.ndarray,
    flat: list[int],
    softness: float = 0.0,
    fps: float = 1.0,
    bend_smoothing: float = 0.0,
) -> None:
    """In place on ``pos`` (T, J, 3): on the ``moved`` frames (None: every frame) the knee by
    two-bone IK from the hip towards the ankle ``target`` (T, 3) (thigh and shin ``lengths``),
    the reach eased by ``softness`` before full extension (:func:`soft_reach`), in the bend
    plane of :func:`knee_bend` (smoothed over ``bend_smoothing`` seconds at ``fps``), the ankle and what hangs
    below it moved with it; then the toe (with what hangs below it) moved horizontally by
    ``toe_weight`` (T,) of the way to ``toe_goal`` (T, 3). A frame whose target is its own
    ankle keeps its leg, up to the easing near full extension and the smoothing of its bend
    plane: with a softness, solve every frame, so that the leg keeps one solution where a pin
    fades in or out."""
    frames = np.ones(pos.shape[0], dtype=bool) if moved is None else moved
    if frames.any():
        hip = pos[:, leg.hip]
        hint = hip + knee_bend(hip, pos[:, leg.knee], pos[:, leg.ankle], fps, bend_smoothing)
        knee, ankle = two_bone_ik(hip, target, hint, *lengths, softness)
        shift = ankle - pos[:, leg.ankle]
        pos[frames, leg.knee] = knee[frames]
        pos[np.ix_(frames, list(skeleton.subtree(leg.ankle)))] += shift[frames][:, None, :]
    toe_shift = np.zeros_like(toe_goal)
    toe_shift[:, flat] = toe_weight[:, None] * (toe_goal[:, flat] - pos[:, leg.toe][:, flat])
    pos[:, list(skeleton.subtree(leg.toe))] += toe_shift[:, None, :]
