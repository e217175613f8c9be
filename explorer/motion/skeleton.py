"""The skeleton: joint names, parent structure, rest offsets and BVH channel layout.

Conventions
-----------
- Joints are stored in topological order: ``parents[j] < j`` for every joint but
  the root (index 0, parent -1).
- ``offsets[j]`` is joint *j*'s rest position relative to its parent, in the
  parent's frame (BVH ``OFFSET``).
- ``channels[j]`` is the BVH channel list of joint *j* (for example
  ``("Zrotation", "Yrotation", "Xrotation")``), or ``()`` when the joint has none.
  A skeleton that did not come from BVH (Kinect) has ``channels=None``.
- End Sites are kept as ``(parent joint index, offset)`` pairs; they carry no
  channels and no positions in a :class:`~explorer.motion.motion.Motion`.
- ``up_axis`` is 0, 1 or 2 (X, Y or Z) when known.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from explorer.errors import SkeletonMismatchError
from explorer.limits import MAX_DEPTH, MAX_JOINTS, joint_depths

__all__ = ["Skeleton", "EndSite", "joint_side", "AXIS_NAMES"]

AXIS_NAMES = ("x", "y", "z")

POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")
ROTATION_CHANNELS = ("Xrotation", "Yrotation", "Zrotation")
VALID_CHANNELS = POSITION_CHANNELS + ROTATION_CHANNELS


@dataclass(frozen=True)
class EndSite:
    """A BVH End Site: a fixed point below a leaf joint.

    Attributes
    ----------
    parent
        Index of the joint the End Site hangs from.
    offset
        Its offset from that joint, shape (3,).
    """

    parent: int
    offset: tuple[float, float, float]


def joint_side(name: str) -> Literal["left", "right"] | None:
    """Tell from a joint name whether it is on the left or the right side.

    Recognises the spellings of the rigs explorer meets: ``LeftUpLeg``,
    ``LHipJoint``, ``UpperLeg_L``, ``thigh_L``, ``HipLeft``, ``l_hip``.

    Examples
    --------
    >>> joint_side("LHipJoint"), joint_side("thigh_R"), joint_side("Spine")
    ('left', 'right', None)
    """
    low = name.lower()
    if "left" in low:
        return "left"
    if "right" in low:
        return "right"
    if re.search(r"[_.\-]l$|^l[_.\-]", low) or re.match(r"^L[A-Z]", name):
        return "left"
    if re.search(r"[_.\-]r$|^r[_.\-]", low) or re.match(r"^R[A-Z]", name):
        return "right"
    return None


@dataclass(frozen=True, eq=False)
class Skeleton:
    """A joint hierarchy with rest offsets.

    Parameters
    ----------
    names
        Joint names, unique, in topological order.
    parents
        Parent index per joint, shape (J,); -1 for the root (joint 0 only).
    offsets
        Rest offsets relative to the parent, shape (J, 3).
    channels
        BVH channel names per joint, or None for a skeleton without a BVH layout.
    end_sites
        BVH End Sites.
    up_axis
        0, 1 or 2 for X, Y or Z up; None when unknown.

    Examples
    --------
    >>> sk = Skeleton(("hip", "knee"), np.array([-1, 0]), np.array([[0, 0, 0], [0, -1.0, 0]]))
    >>> sk.n_joints, sk.children(0)
    (2, (1,))
    """

    names: tuple[str, ...]
    parents: np.ndarray
    offsets: np.ndarray
    channels: tuple[tuple[str, ...], ...] | None = None
    end_sites: tuple[EndSite, ...] = ()
    up_axis: int | None = None
    _index: dict[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        names = tuple(str(n) for n in self.names)
        parents = np.asarray(self.parents, dtype=np.int64).reshape(-1)
        offsets = np.asarray(self.offsets, dtype=np.float64)
        n = len(names)
        if n == 0:
            raise SkeletonMismatchError("a skeleton needs at least one joint")
        if len(set(names)) != n:
            dup = sorted({x for x in names if names.count(x) > 1})
            raise SkeletonMismatchError(f"joint names must be unique; repeated: {', '.join(dup)}")
        if parents.shape != (n,):
            raise SkeletonMismatchError(f"parents has shape {parents.shape}, expected ({n},)")
        if offsets.shape != (n, 3):
            raise SkeletonMismatchError(f"offsets has shape {offsets.shape}, expected ({n}, 3)")
        if parents[0] != -1 or np.any(parents[1:] < 0) or np.any(parents[1:] >= np.arange(1, n)):
            raise SkeletonMismatchError(
                "joints must be in topological order: joint 0 is the root (parent -1) and "
                "every other joint's parent comes before it"
            )
        if n > MAX_JOINTS:
            raise SkeletonMismatchError(f"{n} joints: more than the {MAX_JOINTS} a skeleton may have")
        depth = joint_depths(parents)
        if depth.max() > MAX_DEPTH:
            deep = int(np.argmax(depth > MAX_DEPTH))
            raise SkeletonMismatchError(
                f"joint {names[deep]} is nested more than {MAX_DEPTH} deep: no body skeleton is that deep"
            )
        if not np.all(np.isfinite(offsets)):
            raise SkeletonMismatchError("offsets must be finite")
        if self.channels is not None:
            chans = tuple(tuple(str(c) for c in cs) for cs in self.channels)
            if len(chans) != n:
                raise SkeletonMismatchError(f"channels lists {len(chans)} joints, expected {n}")
            for name, cs in zip(names, chans):
                bad = [c for c in cs if c not in VALID_CHANNELS]
                if bad:
                    raise SkeletonMismatchError(f"joint {name}: unknown channel(s) {bad}")
            object.__setattr__(self, "channels", chans)
        if self.up_axis is not None and self.up_axis not in (0, 1, 2):
            raise SkeletonMismatchError(f"up_axis must be 0, 1 or 2, got {self.up_axis!r}")
        for site in self.end_sites:
            if not 0 <= site.parent < n:
                raise SkeletonMismatchError(f"End Site parent {site.parent} out of range")
        parents.setflags(write=False)
        offsets = offsets.copy()
        offsets.setflags(write=False)
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "parents", parents)
        object.__setattr__(self, "offsets", offsets)
        object.__setattr__(self, "end_sites", tuple(self.end_sites))
        object.__setattr__(self, "_index", {nm: i for i, nm in enumerate(names)})

    # ------------------------------------------------------------------ structure
    @property
    def n_joints(self) -> int:
        """Number of joints J."""
        return len(self.names)

    @property
    def n_channels(self) -> int:
        """Total number of BVH channels (0 without a BVH layout)."""
        return 0 if self.channels is None else sum(len(c) for c in self.channels)

    def index(self, name: str) -> int:
        """Index of the joint called ``name``.

        Raises
        ------
        SkeletonMismatchError
            When there is no such joint; the message lists the joints.
        """
        try:
            return self._index[name]
        except KeyError:
            raise SkeletonMismatchError(
                f"no joint named {name!r}; joints are: {', '.join(self.names)}"
            ) from None

    def children(self, j: int) -> tuple[int, ...]:
        """Indices of the direct children of joint ``j``."""
        return tuple(int(i) for i in np.flatnonzero(self.parents == j))

    def subtree(self, j: int) -> tuple[int, ...]:
        """Joint ``j`` and all joints below it, in topological order."""
        inside = np.zeros(self.n_joints, dtype=bool)
        inside[j] = True
        for i in range(j + 1, self.n_joints):
            inside[i] = inside[self.parents[i]]
        return tuple(int(i) for i in np.flatnonzero(inside))

    def same_structure(self, other: Skeleton) -> bool:
        """True when both skeletons have the same joint names and parents."""
        return self.names == other.names and np.array_equal(self.parents, other.parents)

    # ------------------------------------------------------------------ anatomy
    @property
    def hip_index(self) -> int:
        """The hip centre: the first joint from the root with two or more children.

        This is the root of local coordinates (the BVH root for Xia/CMU, ``Hips``
        under Bandai's ``joint_Root``, ``pelvis`` under MB-Lab's ``root``, Kinect's
        ``HipCenter``).
        """
        j = 0
        while True:
            kids = self.children(j)
            if len(kids) != 1:
                return j
            j = kids[0]

    @property
    def anchors(self) -> tuple[int, ...]:
        """Joints above the hip centre (the single-child chain from the root to it), such as
        Bandai's ``joint_Root`` and MB-Lab's ``root``: world anchors, not body parts. Their
        hip-relative position is where the performer stands in the capture volume (it grows
        with the distance walked); empty where the hip centre is the root (Xia/CMU, Kinect).
        """
        return tuple(range(self.hip_index))

    def hip_pair(self) -> tuple[int, int]:
        """Left and right hip joints: the first joint with a non-zero offset in the
        left and the right leg below the hip centre.

        Raises
        ------
        SkeletonMismatchError
            When no left/right pair can be told from the joint names.
        """
        return self._side_pair(self.hip_index)

    def _side_pair(self, centre: int) -> tuple[int, int]:
        sides: dict[str, int] = {}
        for kid in self.children(centre):
            # A branch holding both sides is the spine (its arms are sided), not a leg.
            found = {joint_side(self.names[j]) for j in self.subtree(kid)} - {None}
            if len(found) != 1 or next(iter(found)) in sides:
                continue
            side = next(iter(found))
            j = kid
            while np.linalg.norm(self.offsets[j]) < 1e-9 and len(self.children(j)) == 1:
                j = self.children(j)[0]
            sides[side] = j
        if set(sides) != {"left", "right"}:
            raise SkeletonMismatchError(
                f"cannot tell the left and right hips below joint {self.names[centre]!r} from the joint names"
            )
        return sides["left"], sides["right"]

    def rest_positions(self) -> np.ndarray:
        """World positions of the joints in the rest pose, shape (J, 3), root at its offset."""
        pos = np.zeros((self.n_joints, 3))
        pos[0] = self.offsets[0]
        for j in range(1, self.n_joints):
            pos[j] = pos[self.parents[j]] + self.offsets[j]
        return pos

    def bone_lengths(self) -> np.ndarray:
        """Length of each joint's offset, shape (J,); the root's is 0."""
        lengths = np.linalg.norm(self.offsets, axis=1)
        lengths[0] = 0.0
        return lengths

    # ------------------------------------------------------------------ copies
    def with_offsets(self, offsets: np.ndarray) -> Skeleton:
        """A copy with new rest offsets (same names, parents, channels, End Sites)."""
        return Skeleton(self.names, self.parents, offsets, self.channels, self.end_sites, self.up_axis)

    def scaled(self, factor: float) -> Skeleton:
        """A copy with every offset (End Sites too) multiplied by ``factor``."""
        sites = tuple(EndSite(s.parent, tuple(float(v) * factor for v in s.offset)) for s in self.end_sites)
        return Skeleton(self.names, self.parents, self.offsets * factor, self.channels, sites, self.up_axis)

    def with_up_axis(self, up_axis: int | None) -> Skeleton:
        """A copy with ``up_axis`` set."""
        return Skeleton(self.names, self.parents, self.offsets, self.channels, self.end_sites, up_axis)

    def describe(self) -> str:
        """A one-line summary, for example ``31 joints, 96 channels, 7 End Sites, Y up``."""
        parts = [f"{self.n_joints} joints"]
        if self.channels is not None:
            parts.append(f"{self.n_channels} channels")
            parts.append(f"{len(self.end_sites)} End Sites")
        if self.up_axis is not None:
            parts.append(f"{AXIS_NAMES[self.up_axis].upper()} up")
        return ", ".join(parts)
