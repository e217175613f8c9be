"""Fitting the translator's guard (:class:`~explorer.style.guard.blend.Guard`) by validation.

:func:`fit_guard` leaves every training pair out in turn, fits a model without a guard on
the others (``refit``) and compares the candidate outputs (:mod:`explorer.style.guard.blend`)
on the left-out adult with the left-out child. From those predictions it fits, per joint, the
weights for a new action (:mod:`explorer.style.guard.weights`) and for a familiar input (on
each pair's later half), and it validates the timing. With one training pair, the pair's
halves stand in for left-out pairs.

Design notes: docs/notes/translator_and_guard.md.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from explorer.align.motions import MotionAlignment
from explorer.errors import ExplorerError
from explorer.motion.local import LocalMotion
from explorer.style.guard.blend import Guard, candidates
from explorer.style.guard.novelty import NoveltyReference
from explorer.style.guard.weights import CANDIDATES, MODEL, STATSMAP, fit_weights
from explorer.style.timing import inverse_warp, times_from_rate
from explorer.style.training import Pair

__all__ = ["fit_guard", "Refit", "MIN_HALF"]

Refit = Callable[[list[Pair], list[MotionAlignment]], object]
"""``refit(pairs, alignments)``: a model without a guard fitted on these pairs and their
alignments (for the translator: a clone of it fitted with ``guard=False``)."""


def fit_guard(
    model,
    refit: Refit,
    pairs: Sequence[Pair],
    alignments: Sequence[MotionAlignment],
    locals_: list[LocalMotion],
    targets: list[np.ndarray],
    ratios: Sequence[float],
) -> Guard:
    """Validate a fitted model by leaving each pair out (docs/notes/translator_and_guard.md).

    Parameters
    ----------
    model
        The fitted :class:`~explorer.style.translator.Translator` (guard not yet set).
    refit
        Fits a model without a guard on some of the pairs (the left-out fits).
    pairs, alignments
        The training pairs (at the model's frame rate) and their alignments.
    locals_
        Causal local coordinates of the training adults.
    targets
        Raw child channels of each pair in the adult's time, (T_k, C) each.
    ratios
        Each pair's timing ratio (:func:`~explorer.motion.cycles.timing_ratio` of its local
        coordinates, as the full fit's rate rule took them): the left-out timing's truth.
    """
    t = model
    c = t.n_channels_
    groups = [m.outputs[m.outputs < c] for m in t.models_]
    u_all = [t.adult_stats_.normalize(lm.channels) for lm in locals_]
    pooled = np.concatenate(u_all)
    low, high = pooled.min(axis=0), pooled.max(axis=0)
    reference = NoveltyReference.fit([m.name for m in t.models_], groups, u_all)
    weights = np.zeros((len(groups), len(CANDIDATES)))
    weights[:, STATSMAP] = 1.0
    rate_errors: dict = {}
    known = None
    if len(pairs) > 1:
        cands, learned, constant, truth = [], [], [], []
        for k in range(len(pairs)):
            keep = [i for i in range(len(pairs)) if i != k]
            sub = refit([pairs[i] for i in keep], [alignments[i] for i in keep])
            out, cand = _left_out_prediction(sub, locals_[k].channels)
            cands.append(cand)
            truth.append(ratios[k])
            constant.append(sub.rate_)
            if sub.has_rate_:
                rate = np.clip(sub.rate_stats_.denormalize(out[:, -1:])[:, 0], *sub.rate_range_)
                learned.append(max(times_from_rate(rate)[-1], 1e-9) / max(pairs[k][0].n_frames - 1, 1))
        weights = fit_weights(cands, targets, groups, t.child_stats_.std, shrink=False)
        rate_errors = _rate_errors(truth, constant, learned)
        known = _half_split_weights(t, refit, pairs, alignments, locals_, targets, groups)
    else:
        # one pair: the half split is the only validation there is. It trains on half the
        # data and undervalues the model on a familiar input (Xia childlike walk, last 40 %:
        # 0.63 x input with its weights against the model alone's 0.34), which keeps the model;
        # but it is evidence, where statistics mapping was an assumption, for an input away
        # from the training frames (Bandai walk take 2 from a model of take 1: 0.82 -> 0.79).
        # Its weights are shrunk by the nested validation between the later half's two
        # quarters: unshrunk, the sample jump's (crouch and flight to predict the landing)
        # took a second performer from 1.00 to 1.11 x statistics mapping
        halved = _half_split_weights(t, refit, pairs, alignments, locals_, targets, groups, nested=True)
        if halved is not None:
            weights = halved
    # joints above the hip centre (Bandai's joint_Root) are world anchors, not body parts: their
    # local position grows with the distance walked and only the models (with the root) follow it
    anchor_names = {t.skeleton_.names[j] for j in t.skeleton_.anchors}
    anchors = np.array([m.name in anchor_names for m in t.models_], bool)
    for table in (weights,) + (() if known is None else (known,)):
        table[anchors] = np.eye(len(CANDIDATES))[MODEL]
    for g in np.flatnonzero(anchors):  # and their inputs are not clamped
        low[groups[g]], high[groups[g]] = -np.inf, np.inf
    return Guard(tuple(m.name for m in t.models_), weights, reference, low, high, rate_errors, known)


def _rate_errors(truth: list[float], constant: list[float], learned: list[float]) -> dict[str, float]:
    """Median left-out timing errors ``|log(ratio / true ratio)|`` of the constant rates,
    the input's timing (ratio 1) and the learned rates (when there are), the ratios child
    per adult time against each pair's timing ratio (``truth``)."""
    truth_a = np.asarray(truth, float)
    errors = {
        "constant": float(np.median(np.abs(np.log(np.asarray(constant) / truth_a)))),
        "input": float(np.median(np.abs(np.log(1.0 / truth_a)))),
    }
    if learned:
        errors["learned"] = float(np.median(np.abs(np.log(np.asarray(learned) / truth_a))))
    return errors


def _left_out_prediction(sub, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A translator ``sub`` fitted without a pair, on that pair's raw adult channels ``x``:
    its normalized model outputs and the candidates (:func:`candidates`)."""
    out = sub._model_outputs(sub.adult_stats_.normalize(x))
    return out, candidates(x, out[:, : sub.n_channels_], sub.adult_stats_, sub.child_stats_)


MIN_HALF = 20
"""Frames each half of a pair needs for the half-split validation."""


def _half_split_weights(
    t, refit: Refit, pairs, alignments, locals_, targets, groups, nested: bool = False
) -> np.ndarray | None:
    """Weights validated on a half split: each pair's later half predicted by a translator
    fitted on its first half and the other pairs (a new performance of a trained action:
    the weights for a familiar input).
    With a single pair, the fit is on its first half alone. ``nested``: each later half is
    cut into two quarters and the weights are shrunk toward statistics mapping by the nested
    validation between them (:func:`~explorer.style.guard.weights.fit_weights`; the weights
    for an unfamiliar input of a single pair). None when no pair is long enough to split
    (:data:`MIN_HALF`) or no fit succeeded."""
    cands, truths = [], []
    for k, (adult, child) in enumerate(pairs):
        ha = adult.n_frames // 2
        hc = int(round(inverse_warp(alignments[k].reference_path, adult.n_frames)[ha]))
        if min(ha, adult.n_frames - ha, hc) < MIN_HALF:
            continue
        first = (adult.frames(0, ha), child.frames(0, hc))
        try:
            aligned = alignments[k].head(ha, hc, first)
            keep = [i for i in range(len(pairs)) if i != k]
            sub = refit([pairs[i] for i in keep] + [first], [alignments[i] for i in keep] + [aligned])
        except ExplorerError:
            continue
        cands.append(_left_out_prediction(sub, locals_[k].channels[ha:])[1])
        truths.append(targets[k][ha:])
    if not cands:
        return None
    if nested:
        cands = [piece for cand in cands for piece in np.array_split(cand, 2, axis=1)]
        truths = [piece for truth in truths for piece in np.array_split(truth, 2, axis=0)]
    # not shrunk for a familiar input: the nested validation leaves out whole pairs (a new
    # action), not the question these weights answer (a new performance of a trained one)
    return fit_weights(cands, truths, groups, t.child_stats_.std, shrink=nested)
