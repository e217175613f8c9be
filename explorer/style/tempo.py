"""Constant-rate timing: the child/adult timing ratio of the training pairs.

On the real pairs a single rate (child frames per input frame) put every same-action
case within 10 % of the child's timing (its period where both clips repeat, else its
duration), where the learned per-frame rate got 4 of 7 (issue 8). :func:`rate_rule`
chooses between a few rules for that rate by leave-one-pair-out validation on the
training pairs' own timing ratios (of their periods where both clips repeat, of their
durations otherwise: :mod:`explorer.motion.cycles`), and :func:`constant_times` turns
the rate into the child time of every input frame (what
:func:`explorer.style.timewarp.retime` resamples along).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["RATE_RULES", "duration_ratios", "rule_rate", "rate_rule", "constant_times", "input_frames"]

RATE_RULES: tuple[str, ...] = ("median", "geometric", "pooled")
"""``median`` of the pairs' ratios, their ``geometric`` mean, or the ``pooled`` ratio
(all child frames over all adult frames)."""


def duration_ratios(adult_frames: Sequence[int], child_frames: Sequence[int]) -> np.ndarray:
    """Child duration over adult duration of each pair (same frame rate), shape (P,)."""
    a = np.maximum(np.asarray(adult_frames, float) - 1.0, 1.0)
    c = np.maximum(np.asarray(child_frames, float) - 1.0, 1.0)
    return c / a


def rule_rate(
    rule: str, adult_frames: np.ndarray, child_frames: np.ndarray, ratios: np.ndarray | None = None
) -> float:
    """The rate one rule gives for these pairs (frame counts, shape (P,) each; ``ratios``:
    their timing ratios, the duration ratios when None)."""
    ratios = duration_ratios(adult_frames, child_frames) if ratios is None else np.asarray(ratios, float)
    if rule == "median":
        return float(np.median(ratios))
    if rule == "geometric":
        return float(np.exp(np.mean(np.log(ratios))))
    if rule == "pooled":
        return float(
            np.sum(np.maximum(np.asarray(child_frames) - 1, 1))
            / np.sum(np.maximum(np.asarray(adult_frames) - 1, 1))
        )
    raise ValueError(f"unknown rate rule {rule!r}")


def rate_rule(
    adult_frames: Sequence[int], child_frames: Sequence[int], ratios: Sequence[float] | None = None
) -> tuple[str, float, dict[str, float]]:
    """The rule with the smallest leave-one-pair-out timing error, its rate on all pairs,
    and every rule's validation error.

    The error of a rule is the median over pairs of ``|log(predicted / true ratio)|``
    when that pair is left out (the median: one odd pair must not decide). The true
    ratio of a pair is its entry of ``ratios`` (:func:`explorer.motion.cycles.timing_ratio`:
    the ratio of the periods of two periodic clips, which may hold different numbers of
    cycles), its duration ratio when None. With one pair there is nothing to validate
    and the rule is ``median`` (that pair's ratio).

    Returns
    -------
    (rule, rate, errors)
        ``errors`` maps each rule to its validation error (empty with one pair).

    Examples
    --------
    >>> rule, rate, _ = rate_rule([100, 200, 150], [80, 160, 120])
    >>> round(rate, 2)
    0.8
    """
    a = np.asarray(adult_frames, float)
    c = np.asarray(child_frames, float)
    truth = duration_ratios(a, c) if ratios is None else np.asarray(ratios, float)
    if a.size < 2:
        return "median", rule_rate("median", a, c, truth), {}
    errors = {}
    for rule in RATE_RULES:
        keep = ~np.eye(a.size, dtype=bool)
        predicted = np.array([rule_rate(rule, a[k], c[k], truth[k]) for k in keep])
        errors[rule] = float(np.median(np.abs(np.log(predicted / truth))))
    best = min(RATE_RULES, key=lambda r: (errors[r], RATE_RULES.index(r)))
    return best, rule_rate(best, a, c, truth), errors


def constant_times(n_frames: int, rate: float) -> np.ndarray:
    """Child time (in child frames) of every input frame at a constant rate, shape (T,)."""
    return float(rate) * np.arange(int(n_frames), dtype=float)


def input_frames(child_time: np.ndarray) -> np.ndarray:
    """Fractional input frame of every uniform output frame of
    :func:`explorer.style.timewarp.retime` (the inverse of ``child_time``), shape (T',)."""
    child_time = np.asarray(child_time, float)
    n_out = int(round(child_time[-1])) + 1
    targets = np.linspace(0.0, child_time[-1], max(n_out, 1))
    strictly = child_time + np.arange(len(child_time)) * 1e-12
    return np.interp(targets, strictly, np.arange(len(child_time), dtype=float))
