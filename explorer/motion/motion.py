"""The motion: world joint positions over time on a skeleton."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from explorer.errors import MotionDataError
from explorer.motion.skeleton import Skeleton, joint_side

__all__ = ["Motion", "standing_height"]


def standing_height(skeleton: Skeleton, bone_lengths: np.ndarray | None = None) -> float:
    """Standing height of a skeleton: longest leg chain plus longest spine-to-head chain.

    Independent of the rest pose (Bandai's rest pose lies along X, MB-Lab's is Z up),
    so it can be compared across rigs.

    Parameters
    ----------
    skeleton
        The hierarchy.
    bone_lengths
        Length of each joint's bone, shape (J,); the skeleton's offsets by default.
    """
    lengths = skeleton.bone_lengths() if bone_lengths is None else np.asarray(bone_lengths, float)
    hip = skeleton.hip_index
    depth = np.zeros(skeleton.n_joints)
    for j in range(hip + 1, skeleton.n_joints):
        depth[j] = depth[skeleton.parents[j]] + lengths[j]
    legs, spine = 0.0, 0.0
    for kid in skeleton.children(hip):
        sub = list(skeleton.subtree(kid))
        sided = [joint_side(skeleton.names[j]) for j in sub]
        if any(s is not None for s in sided[:3]):
            legs = max(legs, float(depth[sub].max()))
        else:
            unsided = [j for j, s in zip(sub, sided) if s is None]
            spine = max(spine, float(depth[unsided].max()))
    height = legs + spine
    if height <= 0:
        height = float(np.ptp(skeleton.rest_positions(), axis=0).max())
    return height


@dataclass(frozen=True, eq=False)
class Motion:
    """World joint positions of a skeleton over time.

    Parameters
    ----------
    skeleton
        The joint hierarchy.
    positions
        World positions, shape (T, J, 3); time on axis 0. Stored read-only.
    fps
        Frame rate in frames per second.
    name
        Where the motion came from (a file name), for messages.
    repaired_frames
        Number of joint-frames that were filled in on reading (Kinect dropouts).

    Examples
    --------
    >>> from explorer.motion.skeleton import Skeleton
    >>> sk = Skeleton(("a", "b"), np.array([-1, 0]), np.array([[0, 0, 0], [0, 1.0, 0]]))
    >>> m = Motion(sk, np.zeros((6, 2, 3)), fps=30)
    >>> m.n_frames, m.duration
    (6, 0.2)
    """

    skeleton: Skeleton
    positions: np.ndarray
    fps: float
    name: str = ""
    repaired_frames: int = 0

    def __post_init__(self) -> None:
        pos = np.array(self.positions, dtype=np.float64)
        label = self.name or "motion"
        if pos.ndim != 3 or pos.shape[2] != 3:
            raise MotionDataError(f"{label}: positions must have shape (T, J, 3), got {pos.shape}")
        if pos.shape[1] != self.skeleton.n_joints:
            raise MotionDataError(
                f"{label}: positions have {pos.shape[1]} joints, the skeleton {self.skeleton.n_joints}"
            )
        if not np.isfinite(self.fps) or self.fps <= 0:
            raise MotionDataError(f"{label}: frame rate must be positive, got {self.fps}")
        pos.setflags(write=False)
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "fps", float(self.fps))

    @property
    def n_frames(self) -> int:
        """Number of frames T."""
        return self.positions.shape[0]

    @property
    def duration(self) -> float:
        """Duration in seconds, ``T / fps`` (each frame lasts one frame time)."""
        return self.n_frames / self.fps

    @cached_property
    def height(self) -> float:
        """Standing height from the measured bone lengths (median over frames); computed once."""
        return standing_height(self.skeleton, self.measured_bone_lengths())

    def measured_bone_lengths(self) -> np.ndarray:
        """Median over frames of each joint's distance to its parent, shape (J,)."""
        parents = self.skeleton.parents.copy()
        parents[0] = 0
        bones = self.positions - self.positions[:, parents]
        return np.median(np.linalg.norm(bones, axis=2), axis=0)

    def check_finite(self) -> None:
        """Raise :class:`MotionDataError` naming the first frame and joint that is not finite."""
        bad = ~np.isfinite(self.positions).all(axis=2)
        if bad.any():
            t, j = np.argwhere(bad)[0]
            raise MotionDataError(
                f"{self.name or 'motion'}: {int(bad.any(axis=1).sum())} frame(s) have NaN or "
                f"infinite positions, the first at frame {t}, joint {self.skeleton.names[j]}"
            )

    def with_positions(
        self, positions: np.ndarray, fps: float | None = None, name: str | None = None
    ) -> Motion:
        """A new motion on the same skeleton with other positions (and frame rate)."""
        return Motion(
            self.skeleton,
            positions,
            self.fps if fps is None else fps,
            self.name if name is None else name,
        )

    def frames(self, start: int, stop: int | None = None) -> Motion:
        """A new motion holding frames ``start:stop``."""
        return self.with_positions(self.positions[start:stop])
