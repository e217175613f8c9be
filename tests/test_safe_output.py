"""The output for a new action: the blend of the candidates that predicted the left-out
training actions best, on real actions whose pooled statistics mislead; the warning naming
the joints whose blend is mostly the input; the novelty calibration of long clips."""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np

from explorer.style.guard.weights import CANDIDATES, STATSMAP

INPUT = CANDIDATES.index("input")


def _fitted_without(pairs: dict, action: str):
    """A translator fitted on every pair but ``action``'s; with its training pairs and the
    held-out adult and child."""
    from explorer.style.translator import Translator

    adult, child = pairs.pop(action)
    train = list(pairs.values())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Translator(progress=False).fit(train), train, adult, child


def test_the_calibration_of_long_clips_queries_a_sample_of_frames_with_the_same_answer(monkeypatch):
    """Known answer by brute force: on 6000-frame clips (a third of their frames queried)
    the calibrated distances are those of every frame, within 2 %."""
    import explorer.style.guard.novelty as novelty

    rng = np.random.default_rng(3)
    groups = [np.arange(3 * g, 3 * g + 3) for g in range(4)]
    u = [np.cumsum(rng.normal(size=(6000, 12)), axis=0) * 0.01 + shift for shift in (0.0, 0.05, 3.0)]
    reference = novelty.NoveltyReference.fit(["a", "b", "c", "d"], groups, u)
    monkeypatch.setattr(novelty, "QUERY_FRAMES", 10**6)
    brute = novelty.NoveltyReference.fit(["a", "b", "c", "d"], groups, u)
    np.testing.assert_allclose(reference.familiar, brute.familiar, rtol=0.02)
    np.testing.assert_allclose(reference.novel, brute.novel, rtol=0.02)
    assert not np.allclose(reference.familiar, reference.novel)


def test_a_new_action_whose_pooled_child_statistics_mislead_stays_near_its_input(shared_data):
    """Bandai dash after the other seven Bandai actions: the pooled childish statistics scale
    the dash's pumping arms and long strides by the walks' (statistics mapping is 1.65 times
    the input's error). The new-action blend, fitted on the seven left out one by one, puts
    most of the weight on the input and the offset input (one joint mostly the input, named in
    the warning): measured 1.07 times the input, 0.64 times statistics mapping."""
    from explorer.evaluate.baselines import StatsMapBaseline
    from explorer.evaluate.datasets import bandai_pairs
    from explorer.evaluate.metrics import compare

    translator, train, adult, child = _fitted_without(bandai_pairs(shared_data), "dash")
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        translation = translator.translate(adult)
        out = translation.motion
        mapped = StatsMapBaseline().fit(train).translate(adult)
    kept = translator.guard_.input_joints
    assert kept and set(kept) <= set(translator.guard_.names)
    assert any(f"the input itself on {len(kept)} of" in str(w.message) for w in seen)
    assert translation.novelty.to_dict()["input_joints"] == list(kept)
    assert f"the input itself on {len(kept)} of" in translation.novelty.describe()
    assert any(f"the input itself on {len(kept)} of" in note for note in translation.notes)
    anchors = {translator.skeleton_.names[j] for j in translator.skeleton_.anchors}  # the model's
    assert not set(kept) & anchors
    scores = compare({"translated": out, "statsmap": mapped, "input": adult}, child)
    assert scores["translated"].error < 1.1 * scores["input"].error
    assert scores["translated"].error < 0.7 * scores["statsmap"].error


def test_a_style_whose_statistics_do_not_carry_over_between_its_actions_beats_statsmap(shared_data):
    """Xia childlike jump after walk, run and punch. Statistics mapping is 1.56 times the
    input's error; the new-action blend fitted on the three left out one by one leans on the
    input (17 of 28 joints mostly the input): measured 0.84 times statistics mapping, 1.30
    times the input (1.18 with the whole-body vote for the input that went, 1.48 with
    neither; see the cross-family validation on the quality page)."""
    from explorer.evaluate.baselines import StatsMapBaseline
    from explorer.evaluate.datasets import xia_pairs
    from explorer.evaluate.metrics import compare

    translator, train, adult, child = _fitted_without(xia_pairs(shared_data), "jump")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = translator.translate(adult).motion
    guard = translator.guard_
    assert len(guard.input_joints) > len(guard.names) / 2
    scores = compare(
        {"translated": out, "input": adult, "statsmap": StatsMapBaseline().fit(train).translate(adult)}, child
    )
    assert scores["statsmap"].error > 1.4 * scores["input"].error
    assert scores["translated"].error < 0.9 * scores["statsmap"].error


def test_the_warning_names_the_joints_that_keep_the_input_only_when_there_are_some():
    from explorer.samples.body import ADULT_BODY
    from explorer.samples.jump import ADULT_STYLE, ADULT_TIMING, jump_motion
    from explorer.samples.walk import WalkStyle, walk_motion
    from explorer.style.translator import Translator

    walks = [walk_motion(ADULT_BODY, WalkStyle(period=p), cycles=3, fps=30.0)[0] for p in (1.0, 1.3)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        translator = Translator(progress=False).fit([(w, w) for w in walks])
    jump = jump_motion(ADULT_BODY, ADULT_TIMING, ADULT_STYLE, fps=30.0, name="jump").to_motion()
    guard = translator.guard_
    for inputs in (0, 2):
        weights = np.eye(len(CANDIDATES))[np.full(len(guard.names), STATSMAP)]
        weights[:inputs] = np.eye(len(CANDIDATES))[INPUT]
        translator.guard_ = replace(guard, weights=weights)
        assert len(translator.guard_.input_joints) == inputs
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            translator.translate(jump)
        novel = [str(w.message) for w in seen if "unlike the training pairs" in str(w.message)]
        assert len(novel) == 1
        assert ("the input itself" in novel[0]) == (inputs > 0)
        assert not inputs or f"on {inputs} of {len(guard.names)} joints" in novel[0]
