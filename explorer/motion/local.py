"""Local coordinates and per-channel normalization (method.md section 2), with inverses.

A joint's local position is its offset from the hip centre turned by minus the smoothed
heading; the root keeps four channels (height, forward and lateral velocity in the heading
frame, yaw rate) that integrate back to the world trajectory. ``LocalMotion.channels`` has
shape (T, 3 J + 4): joint ``j``'s x, y, z in columns ``3j .. 3j+2``, then ``root.height``,
``root.forward``, ``root.lateral``, ``root.yaw_rate``.

Design notes: docs/notes/alignment.md.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.ndimage import gaussian_filter1d

from explorer.errors import MotionDataError
from explorer.motion.motion import Motion, standing_height
from explorer.motion.rotations import axis_rotation
from explorer.motion.skeleton import AXIS_NAMES, Skeleton

__all__ = [
    "LocalMotion",
    "ChannelStats",
    "to_local",
    "to_world",
    "detect_up_axis",
    "ROOT_CHANNELS",
    "DEFAULT_HEADING_SMOOTHING",
    "DEFAULT_FLOOR_FRACTION",
]

ROOT_CHANNELS = ("height", "forward", "lateral", "yaw_rate")
DEFAULT_HEADING_SMOOTHING = 0.1
"""Seconds: standard deviation of the Gaussian that smooths the heading."""
DEFAULT_FLOOR_FRACTION = 0.01
"""Deviation floor as a fraction of skeleton height (per second for velocities)."""


def detect_up_axis(motion: Motion) -> int:
    """The up axis of a motion: the axis along which the spine stands above the legs.

    Uses the mean, over frames, of the centroid of the hip centre's unsided child
    subtree (spine, arms, head) minus the centroid of its sided subtrees (legs).
    The skeleton's ``up_axis`` wins when it is set.

    Returns
    -------
    int
        0, 1 or 2.
    """
    sk = motion.skeleton
    if sk.up_axis is not None:
        return sk.up_axis
    hip = sk.hip_index
    left, right = sk.hip_pair()
    legs = set(sk.subtree(left)) | set(sk.subtree(right))
    upper = [j for kid in sk.children(hip) for j in sk.subtree(kid) if j not in legs and kid not in legs]
    if not upper:
        raise MotionDataError(f"{motion.name or 'motion'}: cannot tell the up axis; give it explicitly")
    pos = motion.positions
    direction = pos[:, upper].mean(axis=(0, 1)) - pos[:, sorted(legs)].mean(axis=(0, 1))
    return int(np.argmax(np.abs(direction)))


def _rotate_about_up(vectors: np.ndarray, up: int, yaw: np.ndarray) -> np.ndarray:
    """Rotate (T, ..., 3) vectors by ``yaw`` (T,) about axis ``up``."""
    rot = axis_rotation(up, yaw)
    return np.einsum("tij,t...j->t...i", rot, vectors)


@dataclass(frozen=True, eq=False)
class LocalMotion:
    """A motion in local coordinates with its root channels.

    Attributes
    ----------
    skeleton
        The hierarchy (up axis set).
    fps
        Frame rate.
    joints
        Local joint positions, shape (T, J, 3).
    root
        Root channels, shape (T, 4): height, forward and lateral velocity (per
        second), yaw rate (radians per second).
    start
        World position of the hip centre at frame 0, shape (3,).
    start_yaw
        Heading at frame 0, radians.
    name
        Where it came from.
    """

    skeleton: Skeleton
    fps: float
    joints: np.ndarray
    root: np.ndarray
    start: np.ndarray
    start_yaw: float
    name: str = ""

    @property
    def up_axis(self) -> int:
        """The up axis, 0, 1 or 2."""
        assert self.skeleton.up_axis is not None
        return self.skeleton.up_axis

    @property
    def n_frames(self) -> int:
        """Number of frames T."""
        return self.joints.shape[0]

    @cached_property
    def height(self) -> float:
        """Standing height from the measured bone lengths (see :attr:`Motion.height`); computed once."""
        parents = self.skeleton.parents.copy()
        parents[0] = 0
        lengths = np.median(np.linalg.norm(self.joints - self.joints[:, parents], axis=2), axis=0)
        return standing_height(self.skeleton, lengths)

    @property
    def channels(self) -> np.ndarray:
        """All channels, shape (T, 3 J + 4)."""
        return np.concatenate([self.joints.reshape(self.n_frames, -1), self.root], axis=1)

    @property
    def channel_names(self) -> list[str]:
        """Names like ``LeftArm.x`` and ``root.height``, one per column of :attr:`channels`."""
        names = [f"{n}.{a}" for n in self.skeleton.names for a in AXIS_NAMES]
        return names + [f"root.{c}" for c in ROOT_CHANNELS]

    def groups(self, include_fixed: bool = False) -> dict[str, np.ndarray]:
        """Column indices of each joint's three channels, and of the root channels.

        Parameters
        ----------
        include_fixed
            Also list joints that sit at the hip centre by construction (the hip
            itself and joints joined to it by zero-length offsets), whose local
            channels are identically zero.
        """
        out: dict[str, np.ndarray] = {}
        fixed = fixed_joints(self.skeleton)
        for j, name in enumerate(self.skeleton.names):
            if include_fixed or j not in fixed:
                out[name] = np.arange(3 * j, 3 * j + 3)
        n = 3 * self.skeleton.n_joints
        out["root"] = np.arange(n, n + len(ROOT_CHANNELS))
        return out

    def channel_floors(self, fraction: float = DEFAULT_FLOOR_FRACTION) -> np.ndarray:
        """Deviation floor per channel, shape (3 J + 4,).

        ``fraction`` x skeleton height for positions and the root height,
        ``fraction`` x height per second for the velocities and ``fraction`` x 2 pi
        radians per second for the yaw rate.
        """
        floors = np.full(3 * self.skeleton.n_joints + 4, fraction * self.height)
        floors[-1] = fraction * 2 * np.pi
        return floors

    def with_channels(
        self, channels: np.ndarray, fps: float | None = None, name: str | None = None
    ) -> LocalMotion:
        """A new local motion from channels of shape (T', 3 J + 4), same start and skeleton."""
        channels = np.asarray(channels, dtype=np.float64)
        n = 3 * self.skeleton.n_joints
        if channels.ndim != 2 or channels.shape[1] != n + len(ROOT_CHANNELS):
            raise MotionDataError(
                f"channels must have shape (T, {n + len(ROOT_CHANNELS)}), got {channels.shape}"
            )
        return LocalMotion(
            self.skeleton,
            self.fps if fps is None else fps,
            channels[:, :n].reshape(len(channels), -1, 3),
            channels[:, n:],
            self.start,
            self.start_yaw,
            self.name if name is None else name,
        )


def fixed_joints(skeleton: Skeleton) -> set[int]:
    """Joints that coincide with the hip centre by construction (zero-length chain)."""
    hip = skeleton.hip_index
    fixed = {hip}
    for j in range(hip + 1, skeleton.n_joints):
        if skeleton.parents[j] in fixed and np.linalg.norm(skeleton.offsets[j]) < 1e-12:
            channels = skeleton.channels[j] if skeleton.channels is not None else ()
            if not any(c.endswith("position") for c in channels):
                fixed.add(j)
    return fixed


def raw_heading(positions: np.ndarray, skeleton: Skeleton, up_axis: int, name: str = "") -> np.ndarray:
    """Per-frame heading yaw in radians, unwrapped, not smoothed, shape (T,).

    Parameters
    ----------
    positions
        World positions, shape (T, J, 3).
    skeleton
        Gives the left and right hips.
    up_axis
        0, 1 or 2.
    name
        For messages.
    """
    left, right = skeleton.hip_pair()
    across = positions[:, left] - positions[:, right]
    up = np.zeros(3)
    up[up_axis] = 1.0
    forward = np.cross(across, up)
    a1, a2 = (up_axis + 1) % 3, (up_axis + 2) % 3
    norm = np.hypot(forward[:, a1], forward[:, a2])
    vertical = norm <= 1e-9 * np.linalg.norm(across, axis=1)
    if np.any(vertical):
        raise MotionDataError(
            f"{name or 'motion'}: frame {int(np.argmax(vertical))}: the left and right hips are "
            "vertically above each other (or coincide), so the heading is undefined"
        )
    return np.unwrap(np.arctan2(forward[:, a2], forward[:, a1]))


def causal_smoothing_factor(smoothing: float, fps: float) -> float:
    """Pole of the one-pole low-pass that smooths the heading causally (0 for none)."""
    return float(np.exp(-1.0 / (smoothing * fps))) if smoothing > 0 else 0.0


def smooth_heading(yaw: np.ndarray, fps: float, smoothing: float, causal: bool = False) -> np.ndarray:
    """Smooth an unwrapped heading over time.

    ``causal=False``: a Gaussian of standard deviation ``smoothing`` seconds
    (centred, uses future frames). ``causal=True``: a one-pole low-pass with time
    constant ``smoothing`` seconds starting at the first value, so frame t depends on
    frames 0..t only (what streaming translation needs).
    """
    if smoothing <= 0 or len(yaw) < 2:
        return np.asarray(yaw, dtype=np.float64).copy()
    if not causal:
        return gaussian_filter1d(yaw, smoothing * fps, mode="nearest")
    from scipy.signal import lfilter  # scipy.signal takes 0.8 s to import: only when needed

    alpha = causal_smoothing_factor(smoothing, fps)
    return lfilter([1.0 - alpha], [1.0, -alpha], yaw, zi=[alpha * yaw[0]])[0]


def heading(
    motion: Motion, up_axis: int, smoothing: float = DEFAULT_HEADING_SMOOTHING, causal: bool = False
) -> np.ndarray:
    """Per-frame heading yaw in radians, unwrapped and smoothed, shape (T,)."""
    yaw = raw_heading(motion.positions, motion.skeleton, up_axis, motion.name)
    return smooth_heading(yaw, motion.fps, smoothing, causal)


def to_local(
    motion: Motion,
    up_axis: int | None = None,
    heading_smoothing: float = DEFAULT_HEADING_SMOOTHING,
    causal: bool = False,
) -> LocalMotion:
    """Local coordinates of a motion.

    Parameters
    ----------
    motion
        World positions, shape (T, J, 3), T >= 1.
    up_axis
        0, 1 or 2; detected from the motion (or taken from its skeleton) when None.
    heading_smoothing
        Seconds; 0 disables smoothing.
    causal
        Make frame t depend on frames 0..t only: the heading is smoothed by a
        one-pole low-pass instead of a centred Gaussian, and the root velocities of
        frame 0 are zero instead of copies of frame 1's. Used by translation, so that
        streaming and batch agree.

    Returns
    -------
    LocalMotion

    Examples
    --------
    >>> local = to_local(motion)  # doctest: +SKIP
    >>> np.allclose(to_world(local).positions, motion.positions)  # doctest: +SKIP
    True
    """
    motion.check_finite()
    up = detect_up_axis(motion) if up_axis is None else int(up_axis)
    skeleton = motion.skeleton.with_up_axis(up)
    yaw = heading(motion, up, heading_smoothing, causal)
    hip = motion.positions[:, skeleton.hip_index]
    relative = motion.positions - hip[:, None, :]
    joints = _rotate_about_up(relative, up, -yaw)
    root = np.zeros((motion.n_frames, len(ROOT_CHANNELS)))
    root[:, 0] = hip[:, up]
    if motion.n_frames > 1:
        step = np.diff(hip, axis=0)
        step[:, up] = 0.0
        step_local = _rotate_about_up(step, up, -yaw[1:]) * motion.fps
        a1, a2 = (up + 1) % 3, (up + 2) % 3
        root[1:, 1] = step_local[:, a1]
        root[1:, 2] = step_local[:, a2]
        root[1:, 3] = np.diff(yaw) * motion.fps
        if not causal:
            root[0, 1:] = root[1, 1:]
    return LocalMotion(skeleton, motion.fps, joints, root, hip[0].copy(), float(yaw[0]), motion.name)


def to_world(local: LocalMotion) -> Motion:
    """World positions from local coordinates: the inverse of :func:`to_local`.

    Returns
    -------
    Motion
        Positions of shape (T, J, 3); the hip trajectory is integrated from the
        root channels starting at ``local.start`` and ``local.start_yaw``.
    """
    up = local.up_axis
    n = local.n_frames
    fps = local.fps
    yaw = np.full(n, local.start_yaw)
    if n > 1:
        yaw[1:] = local.start_yaw + np.cumsum(local.root[1:, 3] / fps)
    a1, a2 = (up + 1) % 3, (up + 2) % 3
    step_local = np.zeros((n, 3))
    step_local[:, a1] = local.root[:, 1] / fps
    step_local[:, a2] = local.root[:, 2] / fps
    step = _rotate_about_up(step_local, up, yaw)
    step[0] = 0.0
    hip = local.start + np.cumsum(step, axis=0)
    hip[:, up] = local.root[:, 0]
    positions = _rotate_about_up(local.joints, up, yaw) + hip[:, None, :]
    return Motion(local.skeleton, positions, fps, name=local.name)


@dataclass(frozen=True)
class ChannelStats:
    """Mean and (floored) standard deviation per channel, to normalize and undo it.

    Attributes
    ----------
    mean
        Shape (C,).
    std
        Shape (C,), never below the floor it was fitted with, so never zero.
    constant
        Shape (C,) bool: channels whose raw deviation was below the floor.
    """

    mean: np.ndarray
    std: np.ndarray
    constant: np.ndarray

    @classmethod
    def fit(cls, channels: np.ndarray, floor: np.ndarray | float) -> ChannelStats:
        """Statistics of ``channels`` (T, C) over time, deviations floored at ``floor``."""
        x = np.asarray(channels, dtype=np.float64)
        floor = np.broadcast_to(np.asarray(floor, dtype=np.float64), x.shape[1:])
        if np.any(floor <= 0):
            raise MotionDataError("the deviation floor must be positive")
        mean = x.mean(axis=0)
        raw = x.std(axis=0)
        return cls(mean, np.maximum(raw, floor), raw < floor)

    def normalize(self, channels: np.ndarray) -> np.ndarray:
        """``(x - mean) / std`` for channels of shape (T, C)."""
        return (np.asarray(channels, dtype=np.float64) - self.mean) / self.std

    def denormalize(self, channels: np.ndarray) -> np.ndarray:
        """``x * std + mean``: the inverse of :meth:`normalize`."""
        return np.asarray(channels, dtype=np.float64) * self.std + self.mean

    def to_dict(self) -> dict[str, np.ndarray]:
        """Plain arrays, for saving without pickle."""
        return {"mean": self.mean, "std": self.std, "constant": self.constant}

    @classmethod
    def from_dict(cls, data: dict[str, np.ndarray]) -> ChannelStats:
        """Inverse of :meth:`to_dict`."""
        return cls(
            np.asarray(data["mean"], float),
            np.asarray(data["std"], float),
            np.asarray(data["constant"], bool),
        )
