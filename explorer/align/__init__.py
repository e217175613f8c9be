"""Correspondence of an adult and a child clip: iterative motion warping.

``dtw`` (time warp), ``spacewarp`` (smooth scale and offset), ``imw`` (their
alternation), all on arrays of normalized channels.
"""

from __future__ import annotations

from explorer.align.dtw import TimeWarp, frame_costs, time_warp
from explorer.align.imw import WarpParams, WarpResult, imw, imw_groups
from explorer.align.spacewarp import SpaceWarp, space_warp

__all__ = [
    "TimeWarp",
    "frame_costs",
    "time_warp",
    "SpaceWarp",
    "space_warp",
    "WarpParams",
    "WarpResult",
    "imw",
    "imw_groups",
]
