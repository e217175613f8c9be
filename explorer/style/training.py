"""Training data of the translator: pair checks, paths per group, pooled statistics."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from explorer.align.motions import MotionAlignment
from explorer.errors import SettingsError, SkeletonMismatchError
from explorer.motion.local import ChannelStats, LocalMotion
from explorer.motion.motion import Motion

__all__ = ["check_pairs", "path_for", "pooled_stats", "principal_basis", "still_frames", "STATIC_SPEED"]


def check_pairs(pairs: Sequence[tuple[Motion, Motion]]) -> list[tuple[Motion, Motion]]:
    """The training pairs as a list, checked: at least one, all on one skeleton structure.

    Raises
    ------
    SettingsError
        No pairs, or a bare ``(adult, child)`` tuple instead of a list of pairs.
    SkeletonMismatchError
        A motion on another rig; the message names the pair and the motion.
    """
    if isinstance(pairs, tuple) and len(pairs) == 2 and isinstance(pairs[0], Motion):
        raise SettingsError("pairs must be a sequence of (adult, child) pairs: wrap a single pair in a list")
    pairs = [tuple(p) for p in pairs]
    if not pairs:
        raise SettingsError("fit needs at least one (adult, child) pair")
    reference = pairs[0][0].skeleton
    for k, (adult, child) in enumerate(pairs):
        for motion, role in ((adult, "adult"), (child, "child")):
            if not motion.skeleton.same_structure(reference):
                raise SkeletonMismatchError(
                    f"pair {k}: the {role} {motion.name or ''} has another skeleton than the first adult; "
                    "all training motions must share one rig (convert them first)"
                )
    return pairs


def path_for(alignment: MotionAlignment, name: str) -> np.ndarray:
    """The path a group's channels follow: its own per joint, else the reference path."""
    if alignment.warp == "per-joint" and name in alignment.group_names:
        return alignment.path(name)
    return alignment.reference_path


STATIC_SPEED = 0.2
"""A frame whose joints move slower than this fraction of the clip's median speed is still."""


def still_frames(motion: LocalMotion) -> np.ndarray:
    """Frames where the joints move slower than :data:`STATIC_SPEED` of the clip's median
    speed (standing before and after a jump), shape (T,) bool."""
    speed = np.linalg.norm(np.diff(motion.joints, axis=0), axis=2).mean(axis=1)
    speed = np.concatenate([speed[:1], speed])
    return speed < STATIC_SPEED * np.median(speed)


def pooled_stats(locals_: list[LocalMotion], floor_fraction: float) -> ChannelStats:
    channels = np.concatenate([m.channels for m in locals_])
    floors = np.mean([m.channel_floors(floor_fraction) for m in locals_], axis=0)
    return ChannelStats.fit(channels, floors)


def principal_basis(x: np.ndarray, k: int) -> np.ndarray:
    """The leading ``k`` principal directions of (T, d) data (columns, orthonormal).

    Not centred: the data are normalized channels whose means are (near) zero, and an
    uncentred basis keeps ``x @ basis @ basis.T`` an exact projection."""
    _, s, vt = np.linalg.svd(x, full_matrices=False)
    k = max(1, min(k, int(np.sum(s > 1e-9 * s[0]))))
    return vt[:k].T
