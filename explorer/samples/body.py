"""Procedural body proportions and the CMU/Xia 31-joint skeleton built from them.

The hierarchy, joint names and channel layout are those of the CMU skeleton used
by the Xia et al. 2015 clips (``Hips`` root with six channels, every other joint
``Zrotation Yrotation Xrotation``, zero-length ``LHipJoint``/``RHipJoint``,
``LowerBack``, ``Neck``, ``LeftShoulder``, ``LeftFingerBase``, ``LThumb`` ...), so
code written for that rig recognises it. The offsets are our own numbers, in
centimetres, built from a few segment lengths:

- Y up, the body faces +Z, its left is +X;
- legs hang straight down in the rest pose (hip, knee, ankle on a vertical line),
  the foot points forward and the toe joint touches the ground;
- arms are in a T-pose along +X (left) and -X (right), as in the CMU rest pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.errors import ExplorerError
from explorer.formats.bvh import BVH_JOINT_CHANNELS, BVH_ROOT_CHANNELS
from explorer.motion.skeleton import EndSite, Skeleton

__all__ = [
    "BodyProportions",
    "ADULT_BODY",
    "CHILD_BODY",
    "JOINT_NAMES",
    "build_skeleton",
]

#: Joint names in hierarchy order with their parent's name (CMU/Xia topology).
_HIERARCHY: tuple[tuple[str, str | None], ...] = (
    ("Hips", None),
    ("LHipJoint", "Hips"),
    ("LeftUpLeg", "LHipJoint"),
    ("LeftLeg", "LeftUpLeg"),
    ("LeftFoot", "LeftLeg"),
    ("LeftToeBase", "LeftFoot"),
    ("RHipJoint", "Hips"),
    ("RightUpLeg", "RHipJoint"),
    ("RightLeg", "RightUpLeg"),
    ("RightFoot", "RightLeg"),
    ("RightToeBase", "RightFoot"),
    ("LowerBack", "Hips"),
    ("Spine", "LowerBack"),
    ("Spine1", "Spine"),
    ("Neck", "Spine1"),
    ("Neck1", "Neck"),
    ("Head", "Neck1"),
    ("LeftShoulder", "Spine1"),
    ("LeftArm", "LeftShoulder"),
    ("LeftForeArm", "LeftArm"),
    ("LeftHand", "LeftForeArm"),
    ("LeftFingerBase", "LeftHand"),
    ("LeftHandIndex1", "LeftFingerBase"),
    ("LThumb", "LeftHand"),
    ("RightShoulder", "Spine1"),
    ("RightArm", "RightShoulder"),
    ("RightForeArm", "RightArm"),
    ("RightHand", "RightForeArm"),
    ("RightFingerBase", "RightHand"),
    ("RightHandIndex1", "RightFingerBase"),
    ("RThumb", "RightHand"),
)

JOINT_NAMES: tuple[str, ...] = tuple(name for name, _ in _HIERARCHY)


@dataclass(frozen=True)
class BodyProportions:
    """Segment lengths of a procedural body, in centimetres.

    Attributes
    ----------
    name
        A label (``"adult"``, ``"child"`` ...).
    hip_width
        Half the distance between the hip joints.
    hip_drop
        How far the hip joints sit below the hip centre (the root).
    thigh, shank
        Hip to knee and knee to ankle.
    ankle_height
        Ankle above the ground when the foot is flat.
    foot_length
        Horizontal distance from the ankle to the toe joint.
    toe_length
        Toe joint to the tip of the toes (End Site).
    lower_back, chest
        The two spine segments: hip centre to ``Spine`` (mid back), ``Spine`` to
        ``Spine1`` (the neck base, where the neck and the arms branch off).
    neck
        Neck base to ``Neck1``.
    head
        ``Neck1`` to the ``Head`` joint (middle of the head).
    head_top
        ``Head`` joint to the top of the head (End Site).
    shoulder_width
        Half the distance between the shoulder joints.
    shoulder_rise
        Shoulder joints above the neck base (negative: below).
    upper_arm, forearm
        Shoulder to elbow and elbow to wrist.
    hand
        Wrist to the knuckles (``LeftHandIndex1``).
    finger
        Knuckles to the finger tips (End Site).
    """

    name: str
    hip_width: float
    hip_drop: float
    thigh: float
    shank: float
    ankle_height: float
    foot_length: float
    toe_length: float
    lower_back: float
    chest: float
    neck: float
    head: float
    head_top: float
    shoulder_width: float
    shoulder_rise: float
    upper_arm: float
    forearm: float
    hand: float
    finger: float

    def __post_init__(self) -> None:
        for key, value in self.__dict__.items():
            if key in ("name", "shoulder_rise"):
                continue
            if not np.isfinite(value) or value <= 0:
                raise ExplorerError(f"body {self.name!r}: {key} must be a positive length in cm, got {value}")

    @property
    def stature(self) -> float:
        """Standing height from the ground to the top of the head, in cm."""
        return (
            self.ankle_height + self.shank + self.thigh + self.hip_drop
            + self.lower_back + self.chest + self.neck + self.head + self.head_top
        )  # fmt: skip

    @property
    def leg_length(self) -> float:
        """Height of the hip joints above the ground when standing, in cm."""
        return self.ankle_height + self.shank + self.thigh


#: A 174 cm adult.
ADULT_BODY = BodyProportions(
    name="adult", hip_width=9.0, hip_drop=5.0, thigh=42.0, shank=42.0, ankle_height=7.5,
    foot_length=15.0, toe_length=5.0, lower_back=20.0, chest=26.0, neck=9.0,
    head=12.5, head_top=10.0, shoulder_width=17.5, shoulder_rise=-2.0, upper_arm=30.0,
    forearm=26.0, hand=9.0, finger=8.0,
)  # fmt: skip

#: A 118 cm child (about 6 to 7 years): relatively larger head, shorter legs.
CHILD_BODY = BodyProportions(
    name="child", hip_width=6.0, hip_drop=4.0, thigh=26.0, shank=25.5, ankle_height=5.0,
    foot_length=11.0, toe_length=3.5, lower_back=13.0, chest=16.5, neck=5.5,
    head=12.0, head_top=9.0, shoulder_width=11.5, shoulder_rise=-1.5, upper_arm=19.0,
    forearm=16.0, hand=6.0, finger=5.0,
)  # fmt: skip


def _offsets(body: BodyProportions) -> dict[str, tuple[float, float, float]]:
    b = body
    leg = {
        "UpLeg": (b.hip_width, -b.hip_drop, 0.0),
        "Leg": (0.0, -b.thigh, 0.0),
        "Foot": (0.0, -b.shank, 0.0),
        "ToeBase": (0.0, -b.ankle_height, b.foot_length),
    }
    arm = {
        "Arm": (b.shoulder_width, b.shoulder_rise, 0.0),
        "ForeArm": (b.upper_arm, 0.0, 0.0),
        "Hand": (b.forearm, 0.0, 0.0),
        "HandIndex1": (b.hand, 0.0, 0.0),
    }
    out: dict[str, tuple[float, float, float]] = {
        "Spine": (0.0, b.lower_back, 0.0),
        "Spine1": (0.0, b.chest, 0.0),
        "Neck1": (0.0, b.neck, 0.0),
        "Head": (0.0, b.head, 0.0),
    }
    for side, sign in (("Left", 1.0), ("Right", -1.0)):
        for key, (x, y, z) in leg.items():
            out[f"{side}{key}"] = (sign * x, y, z)
        for key, (x, y, z) in arm.items():
            out[f"{side}{key}"] = (sign * x, y, z)
    return out


def build_skeleton(body: BodyProportions) -> Skeleton:
    """The CMU/Xia 31-joint skeleton with the offsets of ``body``.

    As in the CMU rig, ``LowerBack``, ``Neck``, ``LeftShoulder``/``RightShoulder``,
    ``LeftFingerBase``/``RightFingerBase`` and the thumbs have zero offsets.

    Parameters
    ----------
    body
        Segment lengths in cm.

    Returns
    -------
    Skeleton
        31 joints, 96 channels, 7 End Sites, Y up; the root offset is zero.

    Examples
    --------
    >>> sk = build_skeleton(ADULT_BODY)
    >>> sk.describe()
    '31 joints, 96 channels, 7 End Sites, Y up'
    """
    index = {name: i for i, name in enumerate(JOINT_NAMES)}
    parents = np.array([-1 if p is None else index[p] for _, p in _HIERARCHY])
    table = _offsets(body)
    offsets = np.array([table.get(name, (0.0, 0.0, 0.0)) for name in JOINT_NAMES], dtype=float)
    channels = tuple(BVH_ROOT_CHANNELS if i == 0 else BVH_JOINT_CHANNELS for i in range(len(JOINT_NAMES)))
    b = body
    sites = (
        EndSite(index["LeftToeBase"], (0.0, 0.0, b.toe_length)),
        EndSite(index["RightToeBase"], (0.0, 0.0, b.toe_length)),
        EndSite(index["Head"], (0.0, b.head_top, 0.0)),
        EndSite(index["LeftHandIndex1"], (b.finger, 0.0, 0.0)),
        EndSite(index["LThumb"], (0.0, 0.0, 0.0)),
        EndSite(index["RightHandIndex1"], (-b.finger, 0.0, 0.0)),
        EndSite(index["RThumb"], (0.0, 0.0, 0.0)),
    )
    return Skeleton(JOINT_NAMES, parents, offsets, channels, sites, up_axis=1)
