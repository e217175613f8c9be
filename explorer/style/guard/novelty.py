"""How unlike the training inputs a new adult motion is, per joint.

A joint's distance to the training data is the mean over the input's frames of the distance
of its normalized local channels to the nearest training frame, calibrated on the training
pairs (*familiar*: each adult's later half against its first half; *novel*: each adult
against the other pairs). Familiarity goes from 1 at the familiar distance to 0 at the novel
one.

Design notes: docs/notes/translator_and_guard.md.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["Novelty", "NoveltyReference", "NOVEL_SCORE", "NOVELTY_WARNING"]

NOVEL_SCORE = 0.5
"""Above this score (1 - mean familiarity) an input is reported as unlike the training pairs."""
QUERY_FRAMES = 2000
"""Most frames of one adult queried, evenly spaced, in the calibration (:meth:`NoveltyReference.fit`):
a mean distance over frames needs no more (eight random-walk adults of 20,000 frames: the
calibration 48 -> 16 s)."""
NOVELTY_WARNING = "this motion is unlike the training pairs: the result is close to statistics mapping"


@dataclass(frozen=True, eq=False)
class Novelty:
    """Novelty of one input.

    Attributes
    ----------
    names
        Group names (joints, ``root``).
    distance
        Each group's mean nearest-neighbour distance (normalized units), shape (G,).
    familiarity
        1 (like a trained performance) to 0 (like a new action), shape (G,).
    calibrated
        False when the reference had a single training pair (no novel distance measured):
        the input is then never reported as novel.
    safe_inputs
        The groups whose output for a new action is mostly the input itself
        (:attr:`explorer.style.guard.blend.Guard.input_joints`), named in the warning.
    """

    names: tuple[str, ...]
    distance: np.ndarray
    familiarity: np.ndarray
    calibrated: bool = True
    safe_inputs: tuple[str, ...] = ()

    @property
    def score(self) -> float:
        """1 - mean familiarity: 0 for a trained action, 1 for something new."""
        return float(1.0 - np.mean(self.familiarity)) if self.familiarity.size else 0.0

    @property
    def is_novel(self) -> bool:
        """True when :attr:`score` is above :data:`NOVEL_SCORE` (never when not :attr:`calibrated`)."""
        return self.calibrated and self.score > NOVEL_SCORE

    def least_familiar(self, k: int = 3) -> list[str]:
        """The ``k`` groups with the lowest familiarity."""
        return [self.names[i] for i in np.argsort(self.familiarity, kind="stable")[:k]]

    @property
    def warning(self) -> str:
        """:data:`NOVELTY_WARNING`, with the joints that keep the input where there are some."""
        if not self.safe_inputs:
            return NOVELTY_WARNING
        return (
            f"{NOVELTY_WARNING} (or to the input itself on {len(self.safe_inputs)} of {len(self.names)}"
            " joints, where that held up better on the left-out training pairs)"
        )

    def describe(self) -> str:
        """One line: the score and the least familiar joints, with the warning when novel."""
        text = f"novelty {self.score:.2f} (least familiar: {', '.join(self.least_familiar())})"
        if not self.calibrated:
            return f"{text}; not calibrated (a single training pair): no warning given"
        return f"{text}; {self.warning}" if self.is_novel else text

    def to_dict(self) -> dict:
        """JSON-ready values."""
        return {
            "score": self.score,
            "novel": self.is_novel,
            "calibrated": self.calibrated,
            "per_joint": {n: float(f) for n, f in zip(self.names, self.familiarity)},
            "input_joints": list(self.safe_inputs),
        }


def _distances(trees: list[cKDTree | None], groups: Sequence[np.ndarray], u: np.ndarray) -> np.ndarray:
    out = np.zeros(len(groups))
    for g, (tree, cols) in enumerate(zip(trees, groups)):
        if tree is not None and cols.size:
            d, _ = tree.query(u[:, cols], k=1)
            out[g] = float(np.mean(d))
    return out


def _sampled(u: np.ndarray) -> np.ndarray:
    """At most :data:`QUERY_FRAMES` of the frames of ``u``, evenly spaced."""
    return u[:: max(1, -(-u.shape[0] // QUERY_FRAMES))]


def _trees(frames: np.ndarray, groups: Sequence[np.ndarray]) -> list[cKDTree | None]:
    return [cKDTree(frames[:, cols]) if cols.size and len(frames) else None for cols in groups]


@dataclass(frozen=True, eq=False)
class NoveltyReference:
    """The training inputs' frames and the calibrated distances.

    Attributes
    ----------
    names
        Group names.
    groups
        Input columns of each group.
    frames
        Normalized training adult channels, all pairs stacked, shape (N, C).
    familiar, novel
        Calibrated distances per group, shape (G,).
    calibrated
        False for a single training pair (``novel`` is then four times ``familiar``).
    """

    names: tuple[str, ...]
    groups: tuple[np.ndarray, ...]
    frames: np.ndarray
    familiar: np.ndarray
    novel: np.ndarray
    calibrated: bool = True

    @cached_property
    def trees(self) -> list[cKDTree | None]:
        """Per group, the KD-tree of the training frames (built on first use, once)."""
        return _trees(self.frames, self.groups)

    @classmethod
    def fit(
        cls, names: Sequence[str], groups: Sequence[np.ndarray], inputs: Sequence[np.ndarray]
    ) -> NoveltyReference:
        """Calibrate on the normalized training adults ``inputs`` (one (T, C) array per pair)."""
        groups = tuple(np.asarray(c, dtype=np.intp) for c in groups)
        same, new = [], []
        for k, u in enumerate(inputs):
            half = max(1, u.shape[0] // 2)
            if u.shape[0] >= 4:
                same.append(_distances(_trees(u[:half], groups), groups, _sampled(u[half:])))
            if len(inputs) > 1:
                others = np.concatenate([v for i, v in enumerate(inputs) if i != k])
                new.append(_distances(_trees(others, groups), groups, _sampled(u)))
        familiar = np.median(same, axis=0) if same else np.full(len(groups), 0.1)
        familiar = np.maximum(familiar, 1e-3)
        novel = np.median(new, axis=0) if new else 4.0 * familiar
        novel = np.maximum(novel, 1.5 * familiar)
        frames = np.concatenate(list(inputs))
        return cls(tuple(names), groups, frames, familiar, novel, calibrated=len(inputs) > 1)

    def assess(self, u: np.ndarray) -> Novelty:
        """Novelty of normalized adult channels ``u`` (T, C)."""
        d = _distances(self.trees, self.groups, u)
        familiarity = np.clip((self.novel - d) / (self.novel - self.familiar), 0.0, 1.0)
        empty = np.array([c.size == 0 for c in self.groups], bool)
        familiarity[empty] = 1.0
        return Novelty(self.names, d, familiarity, self.calibrated)

    def to_arrays(self, prefix: str) -> dict[str, np.ndarray]:
        """Arrays for a model file (names go in its header)."""
        out = {
            f"{prefix}frames": self.frames,
            f"{prefix}familiar": self.familiar,
            f"{prefix}novel": self.novel,
            f"{prefix}calibrated": np.array(self.calibrated),
        }
        for g, cols in enumerate(self.groups):
            out[f"{prefix}group{g}"] = cols
        return out

    @classmethod
    def from_arrays(
        cls, names: Sequence[str], arrays: dict[str, np.ndarray], prefix: str
    ) -> NoveltyReference:
        """Inverse of :meth:`to_arrays`."""
        groups = tuple(arrays[f"{prefix}group{g}"].astype(np.intp) for g in range(len(names)))
        familiar, novel = arrays[f"{prefix}familiar"], arrays[f"{prefix}novel"]
        flag = arrays.get(f"{prefix}calibrated")  # files before the flag: a single pair left 4 x familiar
        calibrated = bool(flag) if flag is not None else not np.allclose(novel, 4.0 * familiar)
        return cls(tuple(names), groups, arrays[f"{prefix}frames"], familiar, novel, calibrated)


def novelty_against(pairs, motion) -> Novelty:
    """Novelty of ``motion`` against the adults of training ``pairs`` (no model needed),
    as a translator fitted on those pairs with the default settings would assess it."""
    from explorer.motion.local import DEFAULT_FLOOR_FRACTION, detect_up_axis, to_local
    from explorer.style.training import check_pairs, pooled_stats

    pairs = check_pairs(pairs)
    up = detect_up_axis(pairs[0][0])
    adults = [to_local(a, up, causal=True) for a, _ in pairs]
    stats = pooled_stats(adults, DEFAULT_FLOOR_FRACTION)
    groups = adults[0].groups()
    reference = NoveltyReference.fit(
        list(groups), list(groups.values()), [stats.normalize(a.channels) for a in adults]
    )
    return reference.assess(stats.normalize(to_local(motion, up, causal=True).channels))
