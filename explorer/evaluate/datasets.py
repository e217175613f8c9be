"""The real pairs in the shared motion-capture folder (see its README), by action.

Xia et al.: ``neutral_XX_000.bvh`` (adult) and ``childlike_XX_000.bvh`` for walk,
run, jump and punch, 120 fps. Bandai-Namco dataset 1: ``normal`` and ``childish``
takes of eight contents, 30 fps; ``walk`` has a second take of each.
"""

from __future__ import annotations

from pathlib import Path

from explorer.evaluate.protocols import Case, leave_one_out, split_case
from explorer.formats.bvh import read_bvh
from explorer.motion.motion import Motion

__all__ = ["XIA_ACTIONS", "BANDAI_ACTIONS", "xia_pairs", "bandai_pairs", "poster_cases", "cross_action_cases"]

XIA_ACTIONS = {"walk": "01", "run": "13", "jump": "16", "punch": "18"}
BANDAI_ACTIONS = ("walk", "walk-back", "walk-left", "walk-right", "run", "dash", "bye", "guide")
PERIODIC = {"xia": ("walk",), "bandai": ("walk", "walk-left", "walk-right", "bye")}
"""Clips long and periodic enough to split into a training and a test part."""


def _load(path: Path) -> Motion:
    return read_bvh(path).to_motion()


def xia_pairs(root: Path) -> dict[str, tuple[Motion, Motion]]:
    """Action -> (neutral, childlike) motions from ``root/xia``."""
    folder = Path(root) / "xia"
    return {
        action: (_load(folder / f"neutral_{code}_000.bvh"), _load(folder / f"childlike_{code}_000.bvh"))
        for action, code in XIA_ACTIONS.items()
    }


def bandai_pairs(root: Path, take: str = "001") -> dict[str, tuple[Motion, Motion]]:
    """Content -> (normal, childish) motions from ``root/bandai`` for one take."""
    folder = Path(root) / "bandai"
    out = {}
    for action in BANDAI_ACTIONS:
        adult, child = (folder / f"dataset-1_{action}_{style}_{take}.bvh" for style in ("normal", "childish"))
        if adult.is_file() and child.is_file():
            out[action] = (_load(adult), _load(child))
    return out


def poster_cases(root: Path) -> list[Case]:
    """The poster's protocol on the shared data: same action, a performance not used in
    training. The later half of each long periodic clip is held out (Xia walk; Bandai
    walks and wave), and Bandai's second walk take is translated by a model of the first."""
    cases = []
    xia = xia_pairs(root)
    for action in PERIODIC["xia"]:
        cases.append(split_case(f"xia {action} (2nd half)", *xia[action]))
    bandai = bandai_pairs(root)
    for action in PERIODIC["bandai"]:
        cases.append(split_case(f"bandai {action} (2nd half)", *bandai[action]))
    second = bandai_pairs(root, "002")
    if "walk" in second:
        cases.append(Case("bandai walk (take 2)", (bandai["walk"],), *second["walk"]))
    return cases


def cross_action_cases(root: Path) -> list[Case]:
    """Leave one action out, within each data set (Xia: 4 actions, Bandai: 8)."""
    xia = {f"xia {k}": v for k, v in xia_pairs(root).items()}
    bandai = {f"bandai {k}": v for k, v in bandai_pairs(root).items()}
    return leave_one_out(xia) + leave_one_out(bandai)
