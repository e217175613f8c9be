"""Forward kinematics from BVH channels, vectorized over frames.

The loop runs over joints (tens), never over frames.
"""

from __future__ import annotations

import numpy as np

from explorer.errors import SkeletonMismatchError
from explorer.motion.rotations import axis_rotation
from explorer.motion.skeleton import Skeleton

__all__ = [
    "channels_to_local",
    "forward_kinematics",
    "positions_from_channels",
    "channel_slices",
]

_AXIS = {"X": 0, "Y": 1, "Z": 2}


def channel_slices(skeleton: Skeleton) -> list[slice]:
    """Column slice of each joint's channels in a BVH frame, in joint order."""
    if skeleton.channels is None:
        raise SkeletonMismatchError("this skeleton has no BVH channel layout")
    slices, start = [], 0
    for chans in skeleton.channels:
        slices.append(slice(start, start + len(chans)))
        start += len(chans)
    return slices


def channels_to_local(skeleton: Skeleton, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Local rotations and translations of every joint from BVH channel values.

    A joint with position channels takes them as its translation (they replace the
    OFFSET, the convention of the Bandai and MB-Lab files, where a joint's constant
    position channels equal its OFFSET); a missing position component keeps the
    OFFSET's value. Rotation channels compose in the order listed.

    Parameters
    ----------
    skeleton
        Skeleton with a channel layout.
    values
        Channel values, shape (T, C), degrees for rotations.

    Returns
    -------
    rotations : numpy.ndarray
        Shape (T, J, 3, 3).
    translations : numpy.ndarray
        Shape (T, J, 3).
    """
    values = np.asarray(values, dtype=np.float64)
    n_frames = values.shape[0]
    n_joints = skeleton.n_joints
    rotations = np.broadcast_to(np.eye(3), (n_frames, n_joints, 3, 3)).copy()
    translations = np.broadcast_to(skeleton.offsets, (n_frames, n_joints, 3)).copy()
    for j, (chans, cols) in enumerate(zip(skeleton.channels, channel_slices(skeleton))):
        block = values[:, cols]
        rot = None
        for k, name in enumerate(chans):
            axis = _AXIS[name[0]]
            if name.endswith("position"):
                translations[:, j, axis] = block[:, k]
            else:
                step = axis_rotation(axis, np.deg2rad(block[:, k]))
                rot = step if rot is None else rot @ step
        if rot is not None:
            rotations[:, j] = rot
    return rotations, translations


def forward_kinematics(
    skeleton: Skeleton, rotations: np.ndarray, translations: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """World positions and rotations from local ones.

    Parameters
    ----------
    skeleton
        The hierarchy (only ``parents`` is used).
    rotations
        Local rotations, shape (T, J, 3, 3).
    translations
        Local translations (offsets), shape (T, J, 3).

    Returns
    -------
    positions : numpy.ndarray
        Shape (T, J, 3).
    global_rotations : numpy.ndarray
        Shape (T, J, 3, 3).
    """
    glob = np.empty_like(rotations)
    pos = np.empty_like(translations)
    glob[:, 0] = rotations[:, 0]
    pos[:, 0] = translations[:, 0]
    for j in range(1, skeleton.n_joints):
        p = skeleton.parents[j]
        glob[:, j] = glob[:, p] @ rotations[:, j]
        pos[:, j] = pos[:, p] + np.einsum("tij,tj->ti", glob[:, p], translations[:, j])
    return pos, glob


def positions_from_channels(skeleton: Skeleton, values: np.ndarray) -> np.ndarray:
    """World joint positions, shape (T, J, 3), from BVH channel values (T, C)."""
    rotations, translations = channels_to_local(skeleton, values)
    return forward_kinematics(skeleton, rotations, translations)[0]
