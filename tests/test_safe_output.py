"""Issue 8: the output for a new action is shrunk toward the input itself where, over the
body, that predicted most left-out training actions better than statistics mapping."""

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


def _reference(adults):
    """The novelty reference of the guard over ``adults`` and their normalized channels."""
    from explorer.motion.local import DEFAULT_FLOOR_FRACTION, to_local
    from explorer.style.guard.novelty import NoveltyReference
    from explorer.style.training import pooled_stats

    local = [to_local(a, causal=True) for a in adults]
    stats = pooled_stats(local, DEFAULT_FLOOR_FRACTION)
    groups = local[0].groups()
    u = [stats.normalize(m.channels) for m in local]
    return NoveltyReference.fit(list(groups), list(groups.values()), u), u


def test_two_walks_are_one_family_of_actions_and_a_jump_another():
    """Known answer: generated walks with 1.0 s and 1.3 s cycles (the same poses at other
    speeds) are nearer each other than the novel distance, the jump is far from both."""
    from explorer.samples.body import ADULT_BODY
    from explorer.samples.jump import ADULT_STYLE, ADULT_TIMING, jump_motion
    from explorer.samples.walk import WalkStyle, walk_motion

    slow, fast = (walk_motion(ADULT_BODY, WalkStyle(period=p), cycles=3, fps=30.0)[0] for p in (1.3, 1.0))
    jump = jump_motion(ADULT_BODY, ADULT_TIMING, ADULT_STYLE, fps=30.0, name="jump").to_motion()
    reference, u = _reference([slow, jump, fast])
    distance = reference.pair_novelty(u)
    assert np.all(np.diag(distance) == 0) and distance[0, 2] < 1 and distance[2, 0] < 1
    assert distance[1, 0] > 1 and distance[0, 1] > 1
    assert reference.families(u) == [[0, 2], [1]]
    assert reference.families(u[:1]) == [[0]]


def test_the_calibration_of_long_clips_queries_a_sample_of_frames_with_the_same_answer(monkeypatch):
    """Known answer by brute force: on 6000-frame clips (a third of their frames queried)
    the calibrated distances and the pair distances are those of every frame, within 2 %."""
    import explorer.style.guard.novelty as novelty

    rng = np.random.default_rng(3)
    groups = [np.arange(3 * g, 3 * g + 3) for g in range(4)]
    u = [np.cumsum(rng.normal(size=(6000, 12)), axis=0) * 0.01 + shift for shift in (0.0, 0.05, 3.0)]
    reference = novelty.NoveltyReference.fit(["a", "b", "c", "d"], groups, u)
    sampled = reference.pair_novelty(u)
    monkeypatch.setattr(novelty, "QUERY_FRAMES", 10**6)
    every = reference.pair_novelty(u)
    np.testing.assert_allclose(sampled, every, rtol=0.02, atol=0.02)
    brute = novelty.NoveltyReference.fit(["a", "b", "c", "d"], groups, u)
    np.testing.assert_allclose(reference.familiar, brute.familiar, rtol=0.02)
    np.testing.assert_allclose(reference.novel, brute.novel, rtol=0.02)
    assert reference.families(u) == [[0, 1], [2]]


def test_explorer_fit_names_the_pairs_validated_together_as_like_actions(tmp_path, capsys):
    """The command line: fitted on two generated walks and a jump, ``fit`` says the walks
    were left out together (the known answer above); a loaded model keeps no families."""
    from explorer.cli.main import main
    from explorer.export.retarget import motion_to_bvh
    from explorer.formats.bvh import write_bvh
    from explorer.samples.body import ADULT_BODY
    from explorer.samples.jump import ADULT_STYLE, ADULT_TIMING, jump_motion
    from explorer.samples.walk import WalkStyle, walk_motion
    from explorer.style.translator import Translator

    motions = {
        "slow_walk": walk_motion(ADULT_BODY, WalkStyle(period=1.3), cycles=3, fps=30.0)[0],
        "jump": jump_motion(ADULT_BODY, ADULT_TIMING, ADULT_STYLE, fps=30.0, name="jump").to_motion(),
        "fast_walk": walk_motion(ADULT_BODY, WalkStyle(period=1.0), cycles=3, fps=30.0)[0],
    }
    args = ["fit", "-o", str(tmp_path / "model.npz"), "--quiet"]
    for name, motion in motions.items():
        write_bvh(tmp_path / f"{name}.bvh", motion_to_bvh(motion))
        args += ["--pair", str(tmp_path / f"{name}.bvh"), str(tmp_path / f"{name}.bvh")]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(args) == 0
    out = capsys.readouterr().out
    assert "left out together in validation, as like actions: slow_walk.bvh + fast_walk.bvh\n" in out
    assert Translator.load(tmp_path / "model.npz").guard_.families == ()


def test_bandai_walk_and_walk_right_are_one_family_and_the_dash_is_alone(shared_data):
    """Real data, the eight Bandai normal adults: only the walk and the walk-right are nearer
    each other than the novel distance (measured 0.86 on average; walk-left to walk 1.58,
    the dash 28 or more from everything)."""
    from explorer.evaluate.datasets import bandai_pairs

    pairs = bandai_pairs(shared_data)
    names = list(pairs)
    reference, u = _reference([a for a, _ in pairs.values()])
    families = [[names[k] for k in f] for f in reference.families(u)]
    assert sorted(families) == sorted(
        [["walk", "walk-right"]] + [[n] for n in names if n not in ("walk", "walk-right")]
    )
    dash = names.index("dash")
    assert np.delete(reference.pair_novelty(u)[dash], dash).min() > 10


def test_a_new_action_whose_pooled_child_statistics_mislead_keeps_its_input(shared_data):
    """Bandai dash after the other seven Bandai actions: the pooled childish statistics scale
    the dash's pumping arms and long strides by the walks' (statistics mapping is 1.65 times
    the input's error). The safe output is chosen on the training pairs predicted with their
    like actions left out (the walk and the walk-right together): over the body the input
    beat statistics mapping on most of them, so every joint's new-action blend is shrunk
    toward the input (10 of 22 joints mostly the input, named in the warning), and the dash,
    far from every training frame, keeps much of its own motion. Measured 1.02 times the
    input (1.23 with the walks left out one by one), 0.62 times statistics mapping."""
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
    assert scores["translated"].error < 1.05 * scores["input"].error
    assert scores["translated"].error < 0.7 * scores["statsmap"].error


def test_a_style_whose_statistics_do_not_carry_over_between_its_actions_keeps_its_input(shared_data):
    """Xia childlike jump after walk, run and punch. Statistics mapping is 1.56 times the
    input's error; over the body the input beat it on two of the three left-out training
    actions (walk and punch), so every joint's new-action blend is shrunk toward the input
    (22 of 28 joints mostly the input) and the jump, far from the training frames, keeps
    mostly its own motion: measured 1.18 times the input (1.48 without the body vote), 0.76
    times statistics mapping."""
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
