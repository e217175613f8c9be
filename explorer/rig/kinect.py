"""Kinect v1 joints and BVH rigs, both ways, through the canonical body.

- :func:`to_kinect_joints`: a motion on any mappable rig (Xia/CMU, Bandai, MB-Lab,
  Mixamo, SMPL, Unreal, ...) as the 20 Kinect joints, in metres, Y up (``explorer
  convert IN.bvh OUT.csv``, Kinect CSV outputs of ``translate``, the generated samples).
- :func:`kinect_on_template`: a motion on the Kinect skeleton written on a BVH template
  rig (``explorer convert IN.csv OUT.bvh --skeleton T.bvh``, ``translate --skeleton``
  for a model trained on Kinect CSVs), by the same retargeting as BVH to BVH.

Each Kinect joint is its canonical joint (:mod:`explorer.rig.names`, family
``kinect-v1``): HipCenter the pelvis, Spine the spine, ShoulderCenter the base of the
neck at shoulder height, HandLeft the hand (placed past the wrist on rigs with none, as
Bandai's), FootLeft the toe. Kinect has no chest.
"""

from __future__ import annotations

import numpy as np

from explorer.formats.bvh import BvhData
from explorer.formats.kinect import KINECT_JOINTS, measured_kinect_skeleton
from explorer.motion.motion import Motion
from explorer.rig.body import to_canonical
from explorer.rig.canonical import canonical_index
from explorer.rig.mapping import RigMapping
from explorer.rig.names import FAMILIES

__all__ = ["to_kinect_joints", "kinect_on_template"]

_KINECT = next(f for f in FAMILIES if f.name == "kinect-v1").table
_FROM_CANONICAL = {names[0]: canonical for canonical, names in _KINECT.items()}


def to_kinect_joints(motion: Motion, mapping: RigMapping | None = None, unit: float | None = None) -> Motion:
    """The 20 Kinect joints of a motion on any mappable rig, in metres, Y up.

    Parameters
    ----------
    motion
        World positions on any mappable rig (the Kinect skeleton included).
    mapping
        The rig's mapping; found from the joint names when None.
    unit
        Metres per unit of the motion; detected from its standing height when None
        (:func:`explorer.motion.units.detect_unit`).

    Returns
    -------
    Motion
        Positions (T, 20, 3) on :func:`~explorer.formats.kinect.measured_kinect_skeleton`,
        same frame rate, name and repaired frame count.

    Raises
    ------
    SkeletonMismatchError
        A rig that cannot be mapped (the message names the missing joints).
    MotionDataError
        NaN positions, or a unit that cannot be detected or is not positive.

    Examples
    --------
    >>> from explorer.formats.bvh import read_bvh
    >>> kin = to_kinect_joints(read_bvh("data_samples/adult_jump.bvh").to_motion())  # doctest: +SKIP
    >>> kin.skeleton.names[:2]  # doctest: +SKIP
    ('HipCenter', 'Spine')
    """
    canon = to_canonical(motion, mapping, unit=unit).motion
    idx = [canonical_index(_FROM_CANONICAL[k]) for k in KINECT_JOINTS]
    positions = np.ascontiguousarray(canon.positions[:, idx])
    return Motion(
        measured_kinect_skeleton(positions), positions, motion.fps, name=motion.name,
        repaired_frames=motion.repaired_frames,
    )  # fmt: skip


def kinect_on_template(
    kinect: Motion, template: BvhData, mapping: RigMapping | None = None, name: str = ""
) -> BvhData:
    """A motion on the Kinect skeleton (metres, Y up) written on a BVH template rig.

    The template's up axis comes from its frames, its bones keep their lengths and the
    motion is scaled to its standing height (:mod:`explorer.rig.retarget`); template
    joints with no Kinect counterpart (fingers, twist bones) keep their rest pose.

    Parameters
    ----------
    kinect
        Motion on the 20-joint Kinect skeleton.
    template
        A BVH file's data, on any mappable rig.
    mapping
        The template's mapping; found from its joint names when None.
    name
        Name of the result (the motion's by default).
    """
    from explorer.rig.retarget import retarget_motion, target_rig

    rig = target_rig(template.skeleton, mapping, motion=template.to_motion())
    return retarget_motion(kinect, rig, keep_rotations=False, name=name or kinect.name)
