"""The real pairs in the shared motion-capture folder (see its README), by action.

Xia et al.: ``neutral_XX_000.bvh`` (adult) and ``childlike_XX_000.bvh`` for walk,
run, jump and punch, 120 fps. Bandai-Namco dataset 1: ``normal`` and ``childish``
takes of eight contents, 30 fps; ``walk`` has a second take of each.
"""

from __future__ import annotations

import functools
from pathlib import Path

from explorer.evaluate.protocols import Case, leave_one_out, split_case
from explorer.formats.bvh import read_bvh
from explorer.motion.cycles import cover_loops
from explorer.motion.motion import Motion

__all__ = ["XIA_ACTIONS", "BANDAI_ACTIONS", "xia_pairs", "bandai_pairs", "poster_cases", "cross_action_cases"]

XIA_ACTIONS = {"walk": "01", "run": "13", "jump": "16", "punch": "18"}
BANDAI_ACTIONS = ("walk", "walk-back", "walk-left", "walk-right", "run", "dash", "bye", "guide")
PERIODIC = {"xia": ("walk",), "bandai": ("walk", "walk-left", "walk-right", "bye")}
"""Clips long and periodic enough to split into a training and a test part."""


def _load(path: Path) -> Motion:
    """The motion of a BVH file, parsed once per process (the neutral clips are in both
    Xia protocols and both styles; a Motion is read-only)."""
    path = Path(path).resolve()
    return _parse(path, path.stat().st_mtime_ns)


@functools.lru_cache(maxsize=64)
def _parse(path: Path, mtime_ns: int) -> Motion:
    return read_bvh(path).to_motion()


def xia_pairs(root: Path, style: str = "childlike") -> dict[str, tuple[Motion, Motion]]:
    """Action -> (neutral, ``style``) motions from ``root/xia`` (``childlike`` or ``old``)."""
    folder = Path(root) / "xia"
    return {
        action: (_load(folder / f"neutral_{code}_000.bvh"), _load(folder / f"{style}_{code}_000.bvh"))
        for action, code in XIA_ACTIONS.items()
    }


def bandai_pairs(root: Path, take: str = "001") -> dict[str, tuple[Motion, Motion]]:
    """Content -> (normal, childish) motions from ``root/bandai`` for one take.

    Four normal clips (run, dash, walk-back, the second walk) are single-cycle loops
    against childish takes of 2.5-8 s: each is repeated to its partner's number of cycles
    (:func:`explorer.motion.cycles.cover_loops`, as :meth:`Translator.fit` does itself),
    so that a pair shows the same cycles on both sides for training and for scoring.
    """
    folder = Path(root) / "bandai"
    out = {}
    for action in BANDAI_ACTIONS:
        adult, child = (folder / f"dataset-1_{action}_{style}_{take}.bvh" for style in ("normal", "childish"))
        if adult.is_file() and child.is_file():
            out[action] = cover_loops([(_load(adult), _load(child))])[0]
    return out


SPLIT = 0.6
"""Same-action splits train on the first 60 % of a clip and test on the last 40 %."""


def poster_cases(root: Path, fraction: float = SPLIT) -> list[Case]:
    """The poster's protocol on the shared data: same action, a performance not used in
    training. The last 40 % of each long periodic clip is held out (Xia walk, to
    childlike and to old; Bandai walks and wave), and Bandai's second walk take is
    translated by a model of the first (its adult take is a single-cycle loop, repeated
    to the child's cycles by :func:`bandai_pairs`)."""
    cases = []
    for style in ("childlike", "old"):
        xia = xia_pairs(root, style)
        for action in PERIODIC["xia"]:
            cases.append(split_case(f"xia-{style} {action} (last 40%)", *xia[action], fraction=fraction))
    bandai = bandai_pairs(root)
    for action in PERIODIC["bandai"]:
        cases.append(split_case(f"bandai {action} (last 40%)", *bandai[action], fraction=fraction))
    second = bandai_pairs(root, "002")
    if "walk" in second:
        cases.append(Case("bandai walk (take 2)", (bandai["walk"],), *second["walk"]))
    return cases


def cross_action_cases(root: Path) -> list[Case]:
    """Leave one action out, within each data set: Xia neutral -> childlike and neutral ->
    old (4 actions each), Bandai normal -> childish (8): 16 folds."""
    folds = []
    for style in ("childlike", "old"):
        folds += leave_one_out({f"xia-{style} {k}": v for k, v in xia_pairs(root, style).items()})
    folds += leave_one_out({f"bandai {k}": v for k, v in bandai_pairs(root).items()})
    return folds
