"""The translator's guard: what to output where the learned residual is not to be trusted.

Four candidate outputs per channel (``statsmap``, ``input``, ``offset``, ``model``:
:func:`candidates`) are blended per joint with non-negative weights summing to 1. A
:class:`Guard` holds two tables of weights, validated by
:func:`explorer.style.guard.validation.fit_guard`: for a familiar input and for a new action;
the joint's familiarity (:mod:`explorer.style.guard.novelty`) moves between them
(:meth:`Guard.effective_weights`).

Design notes: docs/notes/translator_and_guard.md.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from explorer.motion.local import ChannelStats
from explorer.motion.resample import smooth_in_time
from explorer.style.guard.novelty import Novelty, NoveltyReference
from explorer.style.guard.weights import INPUT, MODEL

__all__ = ["Guard", "candidates", "blend", "guarded_channels"]


def candidates(x: np.ndarray, model_out: np.ndarray, adult: ChannelStats, child: ChannelStats) -> np.ndarray:
    """The candidate outputs for raw adult channels ``x`` (T, C), raw units, shape (4, T, C):
    statistics mapping, the input, the offset input and the model, whose normalized output
    (T, C) for ``adult.normalize(x)`` is ``model_out``."""
    mapped = child.denormalize(adult.normalize(x))
    return np.stack([mapped, x, x - adult.mean + child.mean, child.denormalize(model_out)])


@dataclass(frozen=True, eq=False)
class Guard:
    """Learned state of the guard.

    Attributes
    ----------
    names
        Model (group) names, in the translator's model order.
    weights
        Candidate weights for a new action, shape (G, 4), in the order of
        :data:`~explorer.style.guard.weights.CANDIDATES`; with one training pair, those
        validated on its later half and shrunk between its two quarters (statistics mapping
        when it is too short to split). A joint above the hip centre (Bandai's
        ``joint_Root``: a world anchor, not a body part, whose local position grows with the
        distance walked) keeps the model in both tables.
    reference
        Novelty calibration of the training inputs.
    input_low, input_high
        Range of the normalized training inputs per channel (the models' inputs are
        clamped to it), shape (C,).
    rate_errors
        Left-out timing errors (median |log ratio| to the pairs' timing ratios) of
        ``constant``, ``input`` and ``learned`` timing (``learned`` is used only where it
        beat ``constant``); empty with one pair. Model files written before 2026-12-25 also
        hold ``error_constant`` and ``error_input``, no longer used.
    known
        Weights for a familiar input, shape (G, 4), validated on the later half of each
        training pair after fitting on its first half and the other pairs; None for the
        model alone (a single training pair, or no pair long enough to split).
    smoothing
        Seconds of Gaussian smoothing of the output (:mod:`explorer.style.smoothing`),
        chosen at ``fit``; 0 for none (and for model files written before it).
    """

    names: tuple[str, ...]
    weights: np.ndarray
    reference: NoveltyReference
    input_low: np.ndarray
    input_high: np.ndarray
    rate_errors: dict
    known: np.ndarray | None = None
    smoothing: float = 0.0

    @staticmethod
    def rate_for(rate: float, novelty: Novelty) -> float:
        """The constant rate for an input of this novelty: geometric interpolation between
        ``rate`` (familiar) and the input's own timing (1, a new action) by the mean
        familiarity. On the new-action folds the input's own durations were closer to the
        child's than the training pairs' rate on both data families (docs/quality.md). An
        uncalibrated novelty (a single training pair, whose novel distance is a guess) keeps
        ``rate``."""
        if not novelty.calibrated:
            return float(rate)
        s = float(np.mean(novelty.familiarity)) if novelty.familiarity.size else 1.0
        return float(np.exp(s * np.log(rate)))

    @property
    def input_joints(self) -> tuple[str, ...]:
        """The groups whose output for a new action is mostly the input itself."""
        return tuple(n for n, row in zip(self.names, self.weights) if row[INPUT] > 0.5)

    def assess(self, u: np.ndarray) -> Novelty:
        """The novelty of normalized adult channels ``u`` (T, C) against the training inputs,
        naming the joints that keep the input far from them."""
        return replace(self.reference.assess(u), safe_inputs=self.input_joints)

    @property
    def learned_timing_wins(self) -> bool:
        """Whether learned timing beat the constant rate in validation (False without validation)."""
        e = self.rate_errors
        return "learned" in e and "constant" in e and e["learned"] < e["constant"]

    def effective_weights(self, novelty: Novelty) -> np.ndarray:
        """Per group weights for an input of this novelty, shape (G, 4): the familiar weights
        (:attr:`known`, the model alone without them) moving to the new-action weights as the
        familiarity goes from 1 to 0."""
        s = novelty.familiarity[:, None]
        known = np.eye(self.weights.shape[1])[MODEL] if self.known is None else self.known
        return s * known + (1.0 - s) * self.weights

    def finish(self, channels: np.ndarray, fps: float) -> np.ndarray:
        """Output ``channels`` (T', C) smoothed by :attr:`smoothing` (no jerkier than the
        training children)."""
        return smooth_in_time(channels, fps, self.smoothing) if self.smoothing > 0 else channels

    def to_arrays(self) -> tuple[dict[str, np.ndarray], dict]:
        """Arrays and header entries for a model file."""
        arrays = {"guard_weights": self.weights, "guard_low": self.input_low, "guard_high": self.input_high}
        if self.known is not None:
            arrays["guard_known"] = self.known
        arrays.update(self.reference.to_arrays("guard_ref_"))
        header = {"names": list(self.names), "rate_errors": self.rate_errors, "smoothing": self.smoothing}
        return arrays, header

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], header: dict) -> Guard:
        """Inverse of :meth:`to_arrays` (the fallback table, the statistics-mapping range and the
        arm beats of files written before those rules went are not read)."""
        names = tuple(header["names"])
        return cls(
            names, arrays["guard_weights"], NoveltyReference.from_arrays(names, arrays, "guard_ref_"),
            arrays["guard_low"], arrays["guard_high"], dict(header["rate_errors"]), arrays.get("guard_known"),
            _seconds(header.get("smoothing", 0.0)),
        )  # fmt: skip


def _seconds(value) -> float:
    """A number of seconds from a model file's header (not a text, not a boolean)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"smoothing must be a number, got {value!r}")
    return float(value)


def blend(weights: np.ndarray, groups, cands: np.ndarray) -> np.ndarray:
    """Per group the candidates (4, T, C) blended with its weights (G, 4); channels of no
    group keep the model's output."""
    result = cands[MODEL].copy()
    for g, cols in enumerate(groups):
        result[:, cols] = np.tensordot(weights[g], cands[:, :, cols], axes=1)
    return result


def guarded_channels(
    guard: Guard, models, x: np.ndarray, out: np.ndarray, adult, child, novelty: Novelty
) -> np.ndarray:
    """Raw output channels (T, C): per model group, the candidates blended with the
    weights for this input's novelty; channels of no group keep the model's output."""
    c = x.shape[1]
    groups = [model.outputs[model.outputs < c] for model in models]
    cands = candidates(x, out[:, :c], adult, child)
    return blend(guard.effective_weights(novelty), groups, cands)
