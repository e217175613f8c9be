"""Kinect joint positions onto a BVH template (``explorer convert IN.csv OUT.bvh --skeleton T.bvh``)."""

from __future__ import annotations

import numpy as np

from explorer.errors import MotionDataError, SkeletonMismatchError
from explorer.export.retarget import positions_to_bvh
from explorer.formats.bvh import BvhData
from explorer.formats.kinect_mapping import recognise_rig, template_targets
from explorer.limits import MIN_EXTENT
from explorer.motion.motion import Motion, standing_height
from explorer.motion.skeleton import Skeleton
from explorer.motion.units import TO_Y_UP

__all__ = ["kinect_to_bvh", "template_up_axis"]

RIG_UP_AXES = {"mb-lab": 2}
"""Up axis of rigs that are not Y up."""


def template_up_axis(template: Skeleton) -> int:
    """The template's up axis: its own when set, else its rig's (MB-Lab: Z), else Y."""
    if template.up_axis is not None:
        return template.up_axis
    return RIG_UP_AXES.get(recognise_rig(template), 1)


def kinect_to_bvh(kinect: Motion, template: Skeleton, name: str = "") -> BvhData:
    """Put a Kinect recording (metres, Y up) on a BVH template skeleton.

    The template joints that correspond to Kinect joints
    (:func:`~explorer.formats.kinect_mapping.template_targets`) are placed at them;
    the others get identity local rotations (fingers, twist bones) or pass rotation
    through (zero-length offsets). The recording is scaled to the template's
    standing height and turned onto the template's up axis.

    Parameters
    ----------
    kinect
        Motion on the 20-joint Kinect skeleton.
    template
        BVH skeleton with a channel layout (Xia/CMU, Bandai or MB-Lab rig).
    name
        Name of the result.

    Returns
    -------
    BvhData

    Raises
    ------
    SkeletonMismatchError, MotionDataError
        When the template or the recording has no extent (standing height under
        :data:`~explorer.limits.MIN_EXTENT`), instead of a division by zero.
    """
    template_height, kinect_height = standing_height(template), kinect.height
    if not template_height >= MIN_EXTENT:
        raise SkeletonMismatchError(
            f"the template skeleton has no extent (standing height {template_height:.3g}): "
            "its joints collapse to one point"
        )
    if not kinect_height >= MIN_EXTENT:
        raise MotionDataError(
            f"{kinect.name or 'the Kinect recording'}: the joints collapse to one point "
            f"(standing height {kinect_height:.3g} m)"
        )
    targets = template_targets(template)
    kinect_names = kinect.skeleton.names
    scale = template_height / kinect_height
    turn = TO_Y_UP[(template_up_axis(template), 1)].T  # Y up -> the template's up
    positions = np.full((kinect.n_frames, template.n_joints, 3), np.nan)
    known = np.zeros(template.n_joints, dtype=bool)
    for joint, target in targets.items():
        j = template.index(joint)
        positions[:, j] = (kinect.positions[:, kinect_names.index(target)] * scale) @ turn.T
        known[j] = True
    return positions_to_bvh(positions, template, kinect.fps, known=known, name=name or kinect.name)
