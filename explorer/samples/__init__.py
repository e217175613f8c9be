"""The generator behind ``data_samples/``: procedural adult and child-like jumps.

``python -m explorer.samples --out data_samples`` regenerates the files; see
:func:`generate_samples`.
"""

from __future__ import annotations

from explorer.samples.body import (
    ADULT_BODY,
    CHILD_BODY,
    BodyProportions,
    build_skeleton,
)
from explorer.samples.generator import TrueWarp, generate_samples, kinect_sample, true_warp
from explorer.samples.jump import (
    ADULT2_STYLE,
    ADULT2_TIMING,
    ADULT_STYLE,
    ADULT_TIMING,
    CHILD_STYLE,
    CHILD_TIMING,
    PHASE_NAMES,
    JumpTiming,
    jump_motion,
    phase_of_frames,
)
from explorer.samples.keyposes import JumpStyle

__all__ = [
    "ADULT2_STYLE",
    "ADULT2_TIMING",
    "ADULT_BODY",
    "ADULT_STYLE",
    "ADULT_TIMING",
    "CHILD_BODY",
    "CHILD_STYLE",
    "CHILD_TIMING",
    "PHASE_NAMES",
    "BodyProportions",
    "JumpStyle",
    "JumpTiming",
    "TrueWarp",
    "build_skeleton",
    "generate_samples",
    "jump_motion",
    "kinect_sample",
    "phase_of_frames",
    "true_warp",
]
