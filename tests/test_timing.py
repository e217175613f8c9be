"""Timing of a translation (issue 25): one-shot and cyclic pairs, and the duration error."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from explorer.evaluate.metrics import Evaluation
from explorer.evaluate.protocols import summarize
from explorer.motion.cycles import cycle
from explorer.motion.motion import Motion
from explorer.samples.body import ADULT_BODY, CHILD_BODY
from explorer.samples.jump import ADULT_STYLE, ADULT_TIMING, jump_motion
from explorer.samples.walk import WalkStyle, walk_motion
from explorer.style.translator import Translator
from tests.test_translator import stretched

FPS = 30.0


def _translated(adult: Motion, child: Motion):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Translator(progress=False).fit([(adult, child)]).translate(adult)


def test_a_one_shot_pair_is_timed_by_its_stretch():
    jump = jump_motion(ADULT_BODY, ADULT_TIMING, ADULT_STYLE, fps=FPS).to_motion()
    assert cycle(jump).period is None  # one-shot: no inner period
    slow = stretched(jump, 1.3, 1.0)
    translation = _translated(jump, slow)
    stretch = (slow.n_frames - 1) / (jump.n_frames - 1)  # 1.3 to a frame
    assert stretch == pytest.approx(1.3, abs=0.01) and translation.rate == pytest.approx(stretch)
    assert translation.motion.n_frames == pytest.approx(slow.n_frames, abs=1)


def test_a_cyclic_pair_is_timed_by_its_periods_not_its_durations():
    adult = walk_motion(ADULT_BODY, WalkStyle(period=1.0), cycles=3.0, fps=FPS)[0]
    child = walk_motion(CHILD_BODY, WalkStyle(period=1.25), cycles=2.0, fps=FPS)[0]
    assert cycle(adult).period is not None and cycle(child).period is not None
    translation = _translated(adult, child)
    assert translation.rate == pytest.approx(1.25, rel=0.02)  # the durations say 0.83
    assert cycle(translation.motion).seconds(FPS) == pytest.approx(1.25, rel=0.03)


def _evaluation(duration: float, failed: bool = False) -> Evaluation:
    error = float("nan") if failed else 0.1
    return Evaluation(error, {}, duration, 1.0, (10, 10), np.arange(10), failed=failed)


def test_the_duration_error_is_the_mean_absolute_log_ratio_failures_included():
    durations = {"a": 1.15, "b": 1 / 1.15, "c": 1.0, "d": 2.5}
    results = {
        name: {"m": _evaluation(d, failed=d > 2), "identity": _evaluation(1.0)}
        for name, d in durations.items()
    }
    summary = summarize(results)
    assert summary["m"]["duration_log_error"] == pytest.approx((2 * np.log(1.15) + np.log(2.5)) / 4)
    assert summary["identity"]["duration_log_error"] == 0.0


def test_the_timing_error_takes_the_period_ratio_where_both_clips_repeat():
    cyclic = Evaluation(0.1, {}, 0.8, 1.0, (10, 10), np.arange(10), tempo_ratio=1.1)  # more child cycles
    one_shot = Evaluation(0.1, {}, 1.2, 1.0, (10, 10), np.arange(10))
    results = {
        "walk": {"m": cyclic, "identity": _evaluation(1.0)},
        "jump": {"m": one_shot, "identity": _evaluation(1.0)},
    }
    summary = summarize(results)
    assert summary["m"]["timing_log_error"] == pytest.approx((np.log(1.1) + np.log(1.2)) / 2)
    assert summary["m"]["duration_log_error"] == pytest.approx((-np.log(0.8) + np.log(1.2)) / 2)
