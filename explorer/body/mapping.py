"""A skeleton's mapping onto the canonical body: found automatically, completed by a file."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from explorer.body.canonical import CANONICAL_JOINTS, CANONICAL_PARENTS, REQUIRED
from explorer.body.mapfile import JointMapFile, read_joint_map
from explorer.body.names import best_family
from explorer.errors import SkeletonMismatchError
from explorer.motion.skeleton import Skeleton

__all__ = ["RigMapping", "map_skeleton", "mapped_joints"]


@dataclass(frozen=True, eq=False)
class RigMapping:
    """Which joint of a skeleton is which canonical joint.

    Attributes
    ----------
    skeleton
        The rig.
    family
        The rig family recognised (``"xia/cmu"``, ``"bandai"`` ...) or the map file's rig.
    joints
        Canonical joint -> rig joint name, in canonical order; joints the rig lacks are absent.
    source
        ``"automatic"`` or the joint-map file (with the family it completed).
    """

    skeleton: Skeleton
    family: str
    joints: dict[str, str]
    source: str = "automatic"

    @property
    def derived(self) -> tuple[str, ...]:
        """Canonical joints the rig lacks (derived from the others)."""
        return tuple(c for c in CANONICAL_JOINTS if c not in self.joints)

    @property
    def measured(self) -> np.ndarray:
        """Bool mask (21,) of the canonical joints the rig has."""
        return np.array([c in self.joints for c in CANONICAL_JOINTS])

    def indices(self) -> np.ndarray:
        """Rig joint index of each canonical joint, -1 where derived, shape (21,)."""
        return np.array(
            [self.skeleton.index(self.joints[c]) if c in self.joints else -1 for c in CANONICAL_JOINTS]
        )

    def unmapped_joints(self) -> tuple[str, ...]:
        """Rig joints outside the canonical body (fingers, twist bones, clavicles, props)."""
        used = set(self.joints.values())
        return tuple(n for n in self.skeleton.names if n not in used)

    def as_dict(self) -> dict:
        """JSON-ready summary: family, source, joints, derived."""
        return {
            "family": self.family,
            "source": self.source,
            "joints": dict(self.joints),
            "derived": list(self.derived),
        }


def _check(skeleton: Skeleton, joints: dict[str, str], where: str) -> None:
    missing = [c for c in REQUIRED if c not in joints]
    if missing:
        raise SkeletonMismatchError(
            f"{where}cannot map this {skeleton.n_joints}-joint skeleton onto the canonical body: "
            f"no joint for {', '.join(missing)}. Its joints are: {', '.join(skeleton.names)}. "
            'Give a joint map (--joint-map FILE, JSON: {"joints": {"wrist_l": "MyLeftHand", ...}})'
        )
    seen: dict[str, str] = {}
    for canonical, name in joints.items():
        if name in seen:
            raise SkeletonMismatchError(
                f"{where}canonical joints {seen[name]} and {canonical} are both mapped to joint {name!r}; "
                "each canonical joint needs a joint of its own"
            )
        seen[name] = canonical
    # every mapped joint must lie below the nearest mapped canonical ancestor's joint
    for c, canonical in enumerate(CANONICAL_JOINTS):
        if canonical not in joints:
            continue
        p = CANONICAL_PARENTS[c]
        while p >= 0 and CANONICAL_JOINTS[p] not in joints:
            p = CANONICAL_PARENTS[p]
        if p < 0:
            continue
        ancestor = skeleton.index(joints[CANONICAL_JOINTS[p]])
        j = skeleton.index(joints[canonical])
        while j >= 0 and j != ancestor:
            j = int(skeleton.parents[j])
        if j < 0:
            raise SkeletonMismatchError(
                f"{where}{canonical} is mapped to {joints[canonical]!r}, which is not below "
                f"{CANONICAL_JOINTS[p]} ({joints[CANONICAL_JOINTS[p]]!r}) in the hierarchy"
            )


def map_skeleton(
    skeleton: Skeleton, joint_map: str | Path | JointMapFile | None = None, name: str = ""
) -> RigMapping:
    """Map a skeleton onto the canonical body by its joint names, completed by a joint map.

    Parameters
    ----------
    skeleton
        Any rig.
    joint_map
        A joint-map file (or its parsed content) whose entries override the automatic ones.
    name
        The motion file, for messages.

    Raises
    ------
    SkeletonMismatchError
        A rig that cannot be mapped (the message lists the canonical joints lacking and the
        joints the rig has), a map naming a joint the skeleton does not have, two canonical
        joints mapped to one joint, or a joint outside its canonical parent's subtree.

    Examples
    --------
    >>> from explorer.samples import ADULT_BODY, build_skeleton
    >>> m = map_skeleton(build_skeleton(ADULT_BODY))
    >>> m.family, m.joints["shoulder_l"], m.joints["neck"]
    ('xia/cmu', 'LeftArm', 'Neck1')
    """
    family, joints, _ = best_family(skeleton.names)
    where = f"{name}: " if name else ""
    source = "automatic"
    label = family.name
    if joint_map is not None:
        file = joint_map if isinstance(joint_map, JointMapFile) else read_joint_map(joint_map)
        present = set(skeleton.names)
        for canonical, joint in file.joints.items():
            if joint is not None and joint not in present:
                raise SkeletonMismatchError(
                    f"{where}joint map {file.path} maps {canonical} to {joint!r}, which is not a joint of "
                    f"this skeleton; its joints are: {', '.join(skeleton.names)}"
                )
        # the file wins: drop automatic entries that name a joint the file reassigns
        taken = {j for j in file.joints.values() if j is not None}
        joints = {c: j for c, j in joints.items() if c not in file.joints and j not in taken}
        joints.update({c: j for c, j in file.joints.items() if j is not None})
        joints = {c: joints[c] for c in CANONICAL_JOINTS if c in joints}
        source = file.path
        label = file.rig
        where = f"{where}with joint map {file.path}: "
    _check(skeleton, joints, where)
    return RigMapping(skeleton, label, joints, source)


def mapped_joints(skeleton: Skeleton) -> dict[str, str]:
    """Canonical name -> joint name of ``skeleton`` by :func:`map_skeleton`, or an empty dict
    where the rig mapping does not recognise it (for the features that only apply to
    recognised limbs: the export's arms)."""
    try:
        return map_skeleton(skeleton).joints
    except SkeletonMismatchError:
        return {}
