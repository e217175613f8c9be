"""Issue 8: the guard's weight fit (nested shrink toward statistics mapping), its effect on the
models' outputs and the rate it gives an unfamiliar input."""

from __future__ import annotations

import numpy as np
import pytest

from explorer.style.guard.weights import CANDIDATES, STATSMAP, fit_weights

OFFSET = CANDIDATES.index("offset")


def _pairs(shifts, biases, n=200, seed=0):
    """Per pair: candidates (4, n, 3) and a target ``y = x + shift``: statistics mapping is
    ``y + bias`` (plus small noise), the input ``x``, the offset ``x + 0.5`` and the model
    ``x - 0.5``."""
    rng = np.random.default_rng(seed)
    cands, targets = [], []
    for shift, bias in zip(shifts, biases):
        x = rng.normal(size=(n, 3))
        y = x + shift
        cands.append(np.stack([y + bias + 0.01 * rng.normal(size=(n, 3)), x, x + 0.5, x - 0.5]))
        targets.append(y)
    return cands, targets


def _errors(weights, cands, targets) -> tuple[float, float]:
    """Mean squared errors over the pairs of the blend and of statistics mapping."""
    blend = np.concatenate([np.tensordot(weights[0], c, axes=1) - y for c, y in zip(cands, targets)])
    mapped = np.concatenate([c[STATSMAP] - y for c, y in zip(cands, targets)])
    return float(np.mean(blend**2)), float(np.mean(mapped**2))


def test_weights_that_hold_on_every_left_out_pair_are_kept():
    cands, targets = _pairs([0.5, 0.5, 0.5], [0.8, -0.8, 0.8])
    weights = fit_weights(cands, targets, [np.arange(3)], np.ones(3))
    assert weights[0, OFFSET] == pytest.approx(1.0, abs=1e-6)


def test_weights_that_fail_on_a_left_out_pair_shrink_to_statistics_mapping():
    # fitted on both pairs, offset and model average to the input, which beats statistics
    # mapping on both (off by 0.5 against 0.8); but the weights fitted on one pair (the
    # offset, or the model) are off by 1.0 on the other: the nested validation sees it and
    # keeps statistics mapping
    cands, targets = _pairs([0.5, -0.5], [-0.8, 0.8])
    raw = fit_weights(cands, targets, [np.arange(3)], np.ones(3), shrink=False)
    blend, mapped = _errors(raw, cands, targets)
    assert raw[0, STATSMAP] < 0.1
    assert blend == pytest.approx(0.5**2, rel=0.05) and mapped == pytest.approx(0.8**2, rel=0.05)
    shrunk = fit_weights(cands, targets, [np.arange(3)], np.ones(3))
    np.testing.assert_allclose(shrunk[0], np.eye(4)[STATSMAP], atol=1e-12)


def _arms_delayed(motion, frames: int = 6):
    """The planted child of one pair: forearms and hands lag the shoulders by ``frames``
    (a style statistics mapping, channel by channel, cannot express and a model can)."""
    from explorer.motion.motion import Motion

    sk, pos = motion.skeleton, np.array(motion.positions)
    for side in ("Left", "Right"):
        shoulder = motion.positions[:, sk.index(f"{side}Arm")]
        for name in (f"{side}ForeArm", f"{side}Hand", f"{side}FingerBase", f"{side}HandIndex1"):
            rel = motion.positions[:, sk.index(name)] - shoulder
            pos[:, sk.index(name)] = shoulder + np.concatenate([np.repeat(rel[:1], frames, 0), rel[:-frames]])
    return Motion(sk, pos, motion.fps, name=f"{motion.name} (child)")


def test_with_one_pair_the_weights_for_an_unfamiliar_input_are_validated_on_its_later_half():
    """With one training pair there is no pair to leave out: the blend for an unfamiliar
    input is the one validated on the pair's later half, shrunk by the nested validation
    between its quarters (it was statistics mapping by assumption). The model wins there on
    the lagging arms, in both quarters; statistics mapping on the trunk."""
    import warnings

    from explorer.samples.body import ADULT_BODY
    from explorer.samples.walk import WalkStyle, walk_motion
    from explorer.style.guard.validation import MIN_HALF
    from explorer.style.guard.weights import MODEL
    from explorer.style.translator import Translator

    walk = walk_motion(ADULT_BODY, WalkStyle(), cycles=4, fps=30.0, name="walk")[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        guard = Translator(progress=False).fit([(walk, _arms_delayed(walk))]).guard_
    arms = np.array(["Hand" in n or "ForeArm" in n for n in guard.names])
    assert np.all(guard.weights[arms, MODEL] > 0.9)
    # the trunk, which the planted style leaves alone, is mapped exactly by its statistics
    trunk = np.isin(guard.names, ["Spine", "Spine1", "Neck", "Head", "LeftArm", "RightArm"])
    np.testing.assert_array_equal(guard.weights[trunk, STATSMAP], 1.0)
    assert guard.known is None  # a familiar input: the model alone
    # a pair too short to split leaves nothing to validate on: statistics mapping
    short = walk.frames(0, 2 * MIN_HALF - 2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        guard = Translator(progress=False).fit([(short, _arms_delayed(short))]).guard_
    np.testing.assert_array_equal(guard.weights[:, STATSMAP], 1.0)


def test_a_model_of_one_walk_take_beats_statistics_mapping_on_the_other_take(shared_data):
    """Bandai walk take 2 translated by a model of take 1 (the benchmark's fold): its arms
    are unlike take 1's (familiarity 0-0.2 on six joints), where the half split's weights now
    apply. Measured 0.885 times statistics mapping's error (0.913 with statistics mapping
    assumed there)."""
    import warnings

    from explorer.evaluate.baselines import StatsMapBaseline
    from explorer.evaluate.datasets import poster_cases
    from explorer.evaluate.metrics import compare
    from explorer.style.translator import Translator

    case = next(c for c in poster_cases(shared_data) if c.name == "bandai walk (take 2)")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = Translator(progress=False).fit(list(case.train)).translate(case.adult).motion
        mapped = StatsMapBaseline().fit(list(case.train)).translate(case.adult)
    scores = compare({"translated": out, "statsmap": mapped}, case.child)
    assert scores["translated"].error < 0.9 * scores["statsmap"].error


def test_an_unfamiliar_input_moves_from_the_pairs_rate_to_its_own_timing():
    """Known answer: familiarity 1 keeps the pairs' rate, 0 the input's timing (rate 1), and
    in between the geometric interpolation; an uncalibrated novelty (one training pair) keeps
    the pairs' rate."""
    from explorer.style.guard.blend import Guard
    from explorer.style.guard.novelty import Novelty

    def novelty(familiarity, calibrated=True):
        f = np.asarray(familiarity, float)
        return Novelty(("a", "b"), np.zeros(2), f, calibrated)

    assert Guard.rate_for(1.3, novelty([1.0, 1.0])) == pytest.approx(1.3)
    assert Guard.rate_for(1.3, novelty([0.0, 0.0])) == pytest.approx(1.0)
    assert Guard.rate_for(1.3, novelty([0.0, 1.0])) == pytest.approx(np.sqrt(1.3))
    assert Guard.rate_for(1.3, novelty([0.0, 0.0], calibrated=False)) == 1.3
