"""Issue 8: the output of a joint unlike anything trained (its safe output) is the input
itself where that predicted every left-out training pair better than statistics mapping."""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np

from explorer.style.blend import CANDIDATES, STATSMAP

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


def test_a_new_action_whose_pooled_child_statistics_mislead_keeps_closer_to_its_input(shared_data):
    """Bandai dash after the other seven Bandai actions: the pooled childish statistics scale
    the dash's pumping arms and long strides by the walks' (statistics mapping is 1.65 times
    the input's error); on the joints where the input beat statistics mapping on every
    left-out training action the dash keeps its own motion. Measured 1.23 times the input
    (1.40 when statistics mapping was the fallback everywhere), 0.74 times statistics
    mapping."""
    from explorer.evaluate.datasets import bandai_pairs
    from explorer.evaluate.metrics import compare
    from explorer.style.baselines import StatsMapBaseline

    translator, train, adult, child = _fitted_without(bandai_pairs(shared_data), "dash")
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        out = translator.translate(adult)
        mapped = StatsMapBaseline().fit(train).translate(adult)
    kept = translator.guard_.input_fallbacks
    assert kept and set(kept) <= set(translator.guard_.names)
    assert any(f"the input itself on {len(kept)} of" in str(w.message) for w in seen)
    assert translator.last_novelty_.to_dict()["input_joints"] == list(kept)
    assert f"the input itself on {len(kept)} of" in translator.last_novelty_.describe()
    scores = compare({"translated": out, "statsmap": mapped, "input": adult}, child)
    assert scores["translated"].error < 1.3 * scores["input"].error
    assert scores["translated"].error < 0.8 * scores["statsmap"].error


def test_a_style_whose_statistics_do_not_carry_over_between_its_actions_keeps_its_input(shared_data):
    """Xia childlike jump after walk, run and punch. Statistics mapping is 1.56 times the
    input's error; over the body the input beat it on two of the three left-out training
    actions (walk and punch), so every joint's safe output is the input and the jump, far
    from the training frames, keeps mostly its own motion: measured 1.11 times the input
    (1.48 with the per-joint rule alone), 0.71 times statistics mapping."""
    from explorer.evaluate.datasets import xia_pairs
    from explorer.evaluate.metrics import compare
    from explorer.style.baselines import StatsMapBaseline

    translator, train, adult, child = _fitted_without(xia_pairs(shared_data), "jump")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = translator.translate(adult)
    guard = translator.guard_
    assert set(guard.input_fallbacks) == set(guard.names)
    scores = compare(
        {"translated": out, "input": adult, "statsmap": StatsMapBaseline().fit(train).translate(adult)}, child
    )
    assert scores["statsmap"].error > 1.4 * scores["input"].error
    assert scores["translated"].error < 1.2 * scores["input"].error
    assert scores["translated"].error < 0.8 * scores["statsmap"].error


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
        fallback = np.eye(len(CANDIDATES))[np.full(len(guard.names), STATSMAP)]
        fallback[:inputs] = np.eye(len(CANDIDATES))[INPUT]
        translator.guard_ = replace(guard, fallback=fallback)
        assert len(translator.guard_.input_fallbacks) == inputs
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            translator.translate(jump)
        novel = [str(w.message) for w in seen if "unlike the training pairs" in str(w.message)]
        assert len(novel) == 1
        assert ("the input itself" in novel[0]) == (inputs > 0)
        assert not inputs or f"on {inputs} of {len(guard.names)} joints" in novel[0]
