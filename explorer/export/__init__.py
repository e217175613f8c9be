"""Export: joint positions back to joint rotations on a target skeleton, as BVH (method section 6)."""

from __future__ import annotations

from explorer.export.retarget import continuous_euler, motion_to_bvh, plan_joints, positions_to_bvh
from explorer.export.templates import child_template, scaled_template

__all__ = [
    "positions_to_bvh",
    "motion_to_bvh",
    "continuous_euler",
    "plan_joints",
    "scaled_template",
    "child_template",
]
