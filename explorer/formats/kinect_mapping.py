"""Map BVH rigs onto the 20 Kinect v1 joints.

Correspondences (source joints whose mean position gives each Kinect joint), chosen from
the real files in ``shared/data``:

========================  =================  ===============  ===============
Kinect                    Xia / CMU (31)     Bandai (22)      MB-Lab (71)
========================  =================  ===============  ===============
HipCenter                 Hips               Hips             pelvis
Spine                     Spine              Spine            spine02
ShoulderCenter            Neck               Neck             neck
Head                      Head               Head             head
ShoulderLeft              LeftArm            UpperArm_L       upperarm_L
ElbowLeft                 LeftForeArm        LowerArm_L       lowerarm_L
WristLeft                 LeftHand           Hand_L           hand_L
HandLeft                  LeftHandIndex1     Hand_L (*)       middle01_L
HipLeft                   LeftUpLeg          UpperLeg_L       thigh_L
KneeLeft                  LeftLeg            LowerLeg_L       calf_L
AnkleLeft                 LeftFoot           Foot_L           foot_L
FootLeft                  LeftToeBase        Toes_L           toes_L
========================  =================  ===============  ===============

and the same on the right. Notes:

- Kinect's ShoulderCenter is the base of the neck between the shoulders: Xia's ``Neck``
  (which coincides with ``Spine1``), Bandai's ``Neck``, MB-Lab's ``neck``.
- Kinect's Spine sits about a quarter to a half of the way up the torso: Xia ``Spine``
  (half way: the rig has nothing lower), Bandai ``Spine`` (38 %), MB-Lab ``spine02`` (23 %).
- Kinect's Hand is the middle of the hand, a few centimetres past the wrist. Xia's
  ``LeftFingerBase`` coincides with the wrist ``LeftHand``; ``LeftHandIndex1`` is 4 cm
  further, so it is used. MB-Lab's ``middle01_L`` is the knuckle of the middle finger.
  (*) Bandai has no joint past the wrist (its ``Hand_L`` End Site has a zero offset), so
  the map gives ``Hand_L`` for both WristLeft and HandLeft and :func:`motion_to_kinect`
  places the hand :data:`HAND_EXTENSION` times the forearm length past the wrist, along
  the forearm.
- A Kinect skeleton maps onto itself.
- Where a rig lacks the preferred joint, the next candidate in :data:`RIGS` is used (a CMU
  rig without ``LeftHandIndex1`` uses ``LeftFingerBase``, then ``LeftHand``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from explorer.errors import MotionDataError, SkeletonMismatchError
from explorer.formats.kinect import KINECT_JOINTS, measured_kinect_skeleton
from explorer.motion.motion import Motion
from explorer.motion.skeleton import Skeleton
from explorer.motion.units import CMU_UNIT, TO_Y_UP, detect_unit

__all__ = [
    "RIGS",
    "HAND_EXTENSION",
    "CMU_UNIT",
    "kinect_joint_map",
    "recognise_rig",
    "detect_unit_scale",
    "detect_up_axis",
    "motion_to_kinect",
    "template_targets",
]

HAND_EXTENSION = 0.3
"""Wrist-to-hand distance as a fraction of the forearm, for rigs with no joint past the wrist."""

_Candidates = tuple[tuple[str, ...], ...]


def _sided(table: Mapping[str, _Candidates], mirror: Callable[[str], str]) -> dict[str, _Candidates]:
    """Complete a left-side table with its mirrored right side."""
    out = dict(table)
    for name, candidates in table.items():
        if name.endswith("Left"):
            out[name.replace("Left", "Right")] = tuple(tuple(mirror(j) for j in c) for c in candidates)
    return out


def _xia_mirror(name: str) -> str:
    if name.startswith("Left"):
        return "Right" + name[4:]
    return "R" + name[1:] if name.startswith("L") else name


def _suffix_mirror(name: str) -> str:
    return name[:-2] + "_R" if name.endswith("_L") else name


_XIA_LEFT: dict[str, _Candidates] = {
    "HipCenter": (("Hips",),),
    "Spine": (("Spine",), ("LowerBack",)),
    "ShoulderCenter": (("Neck",), ("Spine1",)),
    "Head": (("Head",),),
    "ShoulderLeft": (("LeftArm",),),
    "ElbowLeft": (("LeftForeArm",),),
    "WristLeft": (("LeftHand",),),
    "HandLeft": (("LeftHandIndex1",), ("LeftFingerBase",), ("LeftHand",)),
    "HipLeft": (("LeftUpLeg",),),
    "KneeLeft": (("LeftLeg",),),
    "AnkleLeft": (("LeftFoot",),),
    "FootLeft": (("LeftToeBase",), ("LeftFoot",)),
}
_BANDAI_LEFT: dict[str, _Candidates] = {
    "HipCenter": (("Hips",),),
    "Spine": (("Spine",),),
    "ShoulderCenter": (("Neck",),),
    "Head": (("Head",),),
    "ShoulderLeft": (("UpperArm_L",),),
    "ElbowLeft": (("LowerArm_L",),),
    "WristLeft": (("Hand_L",),),
    "HandLeft": (("Hand_L",),),
    "HipLeft": (("UpperLeg_L",),),
    "KneeLeft": (("LowerLeg_L",),),
    "AnkleLeft": (("Foot_L",),),
    "FootLeft": (("Toes_L",), ("Foot_L",)),
}
_MBLAB_LEFT: dict[str, _Candidates] = {
    "HipCenter": (("pelvis",),),
    "Spine": (("spine02",), ("spine01",)),
    "ShoulderCenter": (("neck",),),
    "Head": (("head",),),
    "ShoulderLeft": (("upperarm_L",),),
    "ElbowLeft": (("lowerarm_L",),),
    "WristLeft": (("hand_L",),),
    "HandLeft": (("middle01_L",), ("middle00_L",), ("hand_L",)),
    "HipLeft": (("thigh_L",),),
    "KneeLeft": (("calf_L",),),
    "AnkleLeft": (("foot_L",),),
    "FootLeft": (("toes_L",), ("foot_L",)),
}

RIGS: dict[str, dict[str, _Candidates]] = {
    "kinect": {name: ((name,),) for name in KINECT_JOINTS},
    "xia/cmu": _sided(_XIA_LEFT, _xia_mirror),
    "bandai": _sided(_BANDAI_LEFT, _suffix_mirror),
    "mb-lab": _sided(_MBLAB_LEFT, _suffix_mirror),
}
"""Per rig, per Kinect joint, the candidate source-joint groups in order of preference."""


def _resolve(skeleton: Skeleton, table: Mapping[str, _Candidates]) -> dict[str, tuple[str, ...] | None]:
    present = set(skeleton.names)
    return {
        kinect: next((group for group in table[kinect] if set(group) <= present), None)
        for kinect in KINECT_JOINTS
    }


def recognise_rig(skeleton: Skeleton) -> str:
    """Name of the rig in :data:`RIGS` whose joints the skeleton has.

    Raises
    ------
    SkeletonMismatchError
        For an unknown rig; the message lists the Kinect joints that could not be mapped
        with the closest known rig.

    Examples
    --------
    >>> from explorer.formats.kinect import kinect_skeleton
    >>> recognise_rig(kinect_skeleton())
    'kinect'
    """
    best, best_missing = "", list(KINECT_JOINTS)
    for rig, table in RIGS.items():
        resolved = _resolve(skeleton, table)
        missing = [k for k, group in resolved.items() if group is None]
        if not missing:
            return rig
        if len(missing) < len(best_missing):
            best, best_missing = rig, missing
    closest = f" (closest known rig: {best})" if best else ""
    raise SkeletonMismatchError(
        f"cannot map this {skeleton.n_joints}-joint skeleton onto the Kinect joints: no source joint "
        f"for {', '.join(best_missing)}{closest}. Known rigs: {', '.join(RIGS)}; rename the joints "
        "or add the rig to explorer.formats.kinect_mapping.RIGS"
    )


def kinect_joint_map(skeleton: Skeleton) -> dict[str, tuple[str, ...]]:
    """For each Kinect joint, the source joint(s) whose mean position gives it.

    Parameters
    ----------
    skeleton
        A Xia/CMU, Bandai, MB-Lab or Kinect skeleton, recognised by its joint names.

    Returns
    -------
    dict
        Kinect joint name -> tuple of source joint names, in Kinect order.

    Raises
    ------
    SkeletonMismatchError
        Unknown rig; the message lists the Kinect joints that could not be mapped.

    Examples
    --------
    >>> from explorer.formats.kinect import kinect_skeleton
    >>> kinect_joint_map(kinect_skeleton())["HandLeft"]
    ('HandLeft',)
    """
    resolved = _resolve(skeleton, RIGS[recognise_rig(skeleton)])
    return {k: group for k, group in resolved.items() if group is not None}


def detect_unit_scale(motion: Motion) -> float:
    """Metres per unit of a motion, from its standing height (:attr:`Motion.height`) and
    the unit table shared with the rest of explorer (:data:`explorer.motion.units.UNIT_RANGES`).

    Raises
    ------
    MotionDataError
        For a height in none of these ranges; pass ``unit_scale`` to
        :func:`motion_to_kinect` instead.
    """
    return detect_unit(motion.height, motion.name or "motion", "pass unit_scale (metres per unit)")


def detect_up_axis(positions: np.ndarray, hint: int | None = None) -> tuple[int, int]:
    """Up axis and its sign of Kinect-ordered positions, from the median hip-to-head vector.

    Parameters
    ----------
    positions
        Kinect joint positions, shape (T, 20, 3), any axes.
    hint
        An axis known from the rig (``Skeleton.up_axis``); only the sign is then detected.

    Returns
    -------
    (axis, sign)
        For example ``(2, 1)`` for Z up.
    """
    up = np.median(positions[:, KINECT_JOINTS.index("Head")] - positions[:, 0], axis=0)
    axis = int(np.argmax(np.abs(up))) if hint is None else int(hint)
    return axis, 1 if up[axis] >= 0 else -1


def motion_to_kinect(motion: Motion, unit_scale: float | None = None) -> Motion:
    """The 20 Kinect joints of a motion, in metres, Y up, on a measured Kinect skeleton.

    Each Kinect joint is the mean of its source joints (:func:`kinect_joint_map`). The
    unit comes from the standing height (:func:`detect_unit_scale`) unless ``unit_scale``
    is given. A rig that is not Y up (MB-Lab is Z up) is turned Y up by a proper rotation
    (never a mirror, so left stays left); the up axis is the rig's ``up_axis`` when set,
    otherwise the dominant axis of the median hip-to-head vector. The horizontal facing is
    kept. On a rig without a hand joint (Bandai) the hand is placed
    :data:`HAND_EXTENSION` forearms past the wrist.

    Parameters
    ----------
    motion
        A motion on a recognised rig, shape (T, J, 3).
    unit_scale
        Metres per unit of the motion; detected when None.

    Returns
    -------
    Motion
        Positions (T, 20, 3) on :func:`~explorer.formats.kinect.measured_kinect_skeleton`,
        same frame rate, name and repaired frame count.

    Raises
    ------
    SkeletonMismatchError
        Unknown rig.
    MotionDataError
        Unit not detectable, non-positive ``unit_scale``, or NaN positions.

    Examples
    --------
    >>> from explorer.formats.bvh import read_bvh  # doctest: +SKIP
    >>> kin = motion_to_kinect(read_bvh("xia/neutral_16_000.bvh").to_motion())  # doctest: +SKIP
    >>> round(kin.height, 2)  # doctest: +SKIP
    1.42
    """
    mapping = kinect_joint_map(motion.skeleton)
    motion.check_finite()
    if unit_scale is None:
        scale = detect_unit_scale(motion)
    else:
        scale = float(unit_scale)
        if not np.isfinite(scale) or scale <= 0:
            raise MotionDataError(
                f"unit_scale must be a positive number of metres per unit, got {unit_scale}"
            )
    sk = motion.skeleton
    positions = np.stack(
        [motion.positions[:, [sk.index(n) for n in mapping[k]]].mean(axis=1) for k in KINECT_JOINTS], axis=1
    )
    positions = positions * scale
    axis, sign = detect_up_axis(positions, sk.up_axis)
    positions = positions @ TO_Y_UP[(axis, sign)].T
    for side in ("Left", "Right"):
        if mapping[f"Hand{side}"] == mapping[f"Wrist{side}"]:
            wrist = positions[:, KINECT_JOINTS.index(f"Wrist{side}")]
            elbow = positions[:, KINECT_JOINTS.index(f"Elbow{side}")]
            positions[:, KINECT_JOINTS.index(f"Hand{side}")] = wrist + HAND_EXTENSION * (wrist - elbow)
    return Motion(
        measured_kinect_skeleton(positions),
        positions,
        motion.fps,
        name=motion.name,
        repaired_frames=motion.repaired_frames,
    )


def template_targets(template: Skeleton) -> dict[str, str]:
    """For a template skeleton, which Kinect joint each of its joints should be placed at.

    The map of :func:`kinect_joint_map` read the other way: a template joint that alone
    gives a Kinect joint is paired with it. A template joint that gives two Kinect joints
    (Bandai's ``Hand_L`` is both WristLeft and HandLeft) keeps the first in Kinect order
    (WristLeft). Template joints with no Kinect counterpart are left out.

    Returns
    -------
    dict
        Template joint name -> Kinect joint name, in template joint order.

    Raises
    ------
    SkeletonMismatchError
        Unknown rig.

    Examples
    --------
    >>> from explorer.formats.kinect import kinect_skeleton
    >>> template_targets(kinect_skeleton())["Head"]
    'Head'
    """
    targets: dict[str, str] = {}
    for kinect, group in kinect_joint_map(template).items():
        if len(group) == 1 and group[0] not in targets:
            targets[group[0]] = kinect
    return {name: targets[name] for name in template.names if name in targets}
