"""A motion restricted to some of its joints (for skeletons mapped onto each other)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from explorer.errors import SkeletonMismatchError
from explorer.motion.motion import Motion
from explorer.motion.skeleton import Skeleton

__all__ = ["subset_skeleton", "subset_motion"]


def subset_skeleton(skeleton: Skeleton, names: Sequence[str]) -> Skeleton:
    """The hierarchy restricted to ``names``: each kept joint hangs from its nearest kept ancestor.

    The first kept joint in topological order must be an ancestor of all others.
    Offsets are the sums of the rest offsets along the removed chain; the BVH
    channel layout is dropped.
    """
    keep = sorted(skeleton.index(n) for n in names)
    position = {j: k for k, j in enumerate(keep)}
    rest = skeleton.rest_positions()
    parents = [-1]
    for j in keep[1:]:
        p = int(skeleton.parents[j])
        while p >= 0 and p not in position:
            p = int(skeleton.parents[p])
        if p < 0:
            raise SkeletonMismatchError(
                f"joint {skeleton.names[j]} is not below {skeleton.names[keep[0]]}: "
                "a joint mapping must keep one root above all mapped joints"
            )
        parents.append(position[p])
    offsets = np.array([rest[j] - (rest[keep[parents[k]]] if k else 0.0) for k, j in enumerate(keep)])
    offsets[0] = skeleton.offsets[keep[0]] if keep[0] == 0 else rest[keep[0]]
    return Skeleton(
        tuple(skeleton.names[j] for j in keep), np.array(parents), offsets, up_axis=skeleton.up_axis
    )


def subset_motion(
    motion: Motion,
    names: Sequence[str],
    rename: Sequence[str] | None = None,
    hierarchy: Skeleton | None = None,
) -> Motion:
    """The motion restricted to the joints ``names`` (in the order of the source skeleton).

    Parameters
    ----------
    motion
        Source motion.
    names
        Joints to keep.
    rename
        New names for them, in the order of ``names``.
    hierarchy
        Use this skeleton (same number of joints) instead of the restricted one, so
        that two mapped motions share one hierarchy.
    """
    index = [motion.skeleton.index(n) for n in names]
    if hierarchy is not None:
        if hierarchy.n_joints != len(index):
            raise SkeletonMismatchError(
                f"the shared hierarchy has {hierarchy.n_joints} joints, the mapping {len(index)}"
            )
        return Motion(hierarchy, motion.positions[:, index], motion.fps, name=motion.name)
    order = np.argsort(index, kind="stable")
    sk = subset_skeleton(motion.skeleton, [names[k] for k in order])
    if rename is not None:
        new_names = [rename[k] for k in order]
        sk = Skeleton(new_names, sk.parents, sk.offsets, up_axis=sk.up_axis)
    return Motion(sk, motion.positions[:, np.array(index)[order]], motion.fps, name=motion.name)
