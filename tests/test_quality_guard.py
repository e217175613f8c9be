"""Issue 8: constant timing, the guard on unfamiliar input, novelty, foot contacts and skate."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from explorer.evaluate.baselines import StatsMapBaseline
from explorer.evaluate.metrics import compare, evaluate
from explorer.ik.footik import clean_feet, keep_contacts, travel_correction
from explorer.ik.two_bone import two_bone_ik
from explorer.motion.contacts import detect_contacts, foot_skate
from explorer.motion.motion import Motion
from explorer.motion.resample import interpolate_frames
from explorer.samples.body import ADULT_BODY
from explorer.samples.jump import ADULT_STYLE, ADULT_TIMING, jump_motion
from explorer.samples.walk import WalkStyle, walk_motion
from explorer.style.timing import rate_rule
from explorer.style.translator import Translator

TEMPO = 1.25
FPS = 30.0


def planted(motion: Motion, tempo: float = TEMPO) -> Motion:
    """The planted child style: ``tempo`` times slower, the head raised and pushed forward
    (offset), the forward swing of the forearms and hands 1.6 times larger (amplitude)."""
    n = int(round((motion.n_frames - 1) * tempo)) + 1
    pos = interpolate_frames(motion.positions, np.linspace(0, motion.n_frames - 1, n))
    sk = motion.skeleton
    h = motion.height
    pos[:, sk.index("Head"), 1] += 0.04 * h
    pos[:, sk.index("Head"), 2] += 0.03 * h
    for side in ("Left", "Right"):
        shoulder = pos[:, sk.index(f"{side}Arm")]
        for name in (f"{side}ForeArm", f"{side}Hand", f"{side}FingerBase", f"{side}HandIndex1"):
            j = sk.index(name)
            pos[:, j, 2] = shoulder[:, 2] + 1.6 * (pos[:, j, 2] - shoulder[:, 2])
    return Motion(sk, pos, motion.fps, name=f"{motion.name} (child)")


def _walk(style: WalkStyle, cycles: float, name: str) -> Motion:
    return walk_motion(ADULT_BODY, style, cycles=cycles, fps=FPS, name=name)[0]


@pytest.fixture(scope="module")
def planted_pairs():
    walk = _walk(WalkStyle(), 3, "walk")
    march = _walk(WalkStyle(period=1.3, stride=0.9, lift=0.25, arm_swing=0.6), 3, "march")
    return [(walk, planted(walk)), (march, planted(march))]


@pytest.fixture(scope="module")
def planted_translator(planted_pairs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Translator(progress=False).fit(planted_pairs)


def test_rate_rule_recovers_a_constant_ratio_and_validates():
    rule, rate, errors = rate_rule([101, 201, 151], [126, 251, 189])
    assert rate == pytest.approx(1.25, rel=0.01)
    assert set(errors) == {"median", "geometric", "pooled"} and rule in errors
    assert rate_rule([11], [21])[1] == pytest.approx(2.0)


def test_default_recovers_the_planted_tempo(planted_translator):
    assert planted_translator.timing == "constant"
    assert planted_translator.rate_ == pytest.approx(TEMPO, rel=0.05)
    new = _walk(WalkStyle(period=1.0, stride=1.2), 2.5, "new walk")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = planted_translator.translate(new).motion
    assert out.duration / new.duration == pytest.approx(TEMPO, rel=0.05)


def test_on_a_new_action_far_from_alike_training_pairs_the_guard_warns_and_beats_the_input(
    planted_pairs, planted_translator
):
    """Trained on two generated walks, a jump: the models alone are 1.7 times the input's
    error, the guard's new-action blend 0.75 times. It is 1.29 times statistics mapping (the
    planted style is static, which statistics mapping expresses exactly), a known limit: the
    blend was validated between two alike walks only, and moving the model's share to
    statistics mapping far beyond the validated distances cost 3.9 % on Bandai's
    new actions in the cross-family validation. 1.15 before the foot clean-up's changes of
    2026-12-25, 1.23 before the left-out fits kept the full fit's dynamics (with two pairs the
    left-out one is half of them; on real folds of two training pairs that change tied, 0.865
    -> 0.866 times statistics mapping: docs/experiments.md)."""
    jump = jump_motion(ADULT_BODY, ADULT_TIMING, ADULT_STYLE, fps=FPS, name="jump").to_motion()
    child = planted(jump)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        out = planted_translator.translate(jump).motion
    assert planted_translator.novelty(jump).is_novel
    assert any("unlike the training pairs" in str(w.message) for w in seen)
    stats = StatsMapBaseline().fit(planted_pairs).translate(jump)
    alone = planted_translator.translate(jump, guard=False).motion
    results = compare({"translated": out, "statsmap": stats, "input": jump, "alone": alone}, child)
    assert results["translated"].error < 0.8 * results["input"].error
    assert results["translated"].error < 0.5 * results["alone"].error
    assert results["translated"].error < 1.35 * results["statsmap"].error


def test_threads_sharing_one_model_each_get_their_own_novelty(planted_translator):
    """translate answers with a value: four threads on one model, inputs of differing
    novelty, and every answer carries its own input's novelty and frame count."""
    from concurrent.futures import ThreadPoolExecutor

    jump = jump_motion(ADULT_BODY, ADULT_TIMING, ADULT_STYLE, fps=FPS, name="jump").to_motion()
    inputs = [
        _walk(WalkStyle(period=1.0, stride=1.2), 2.5, "new walk"),
        jump,
        _walk(WalkStyle(period=1.3, stride=0.9, lift=0.25, arm_swing=0.6), 2, "march"),
        jump.frames(0, jump.n_frames // 2),
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        alone = [planted_translator.translate(m) for m in inputs]
        with ThreadPoolExecutor(max_workers=4) as pool:
            shared = list(pool.map(planted_translator.translate, inputs * 3))
    scores = [t.novelty.score for t in alone]
    assert len(set(np.round(scores, 6))) == len(inputs)  # the inputs differ in novelty
    for k, translation in enumerate(shared):
        expected = alone[k % len(inputs)]
        assert translation.novelty.score == pytest.approx(expected.novelty.score)
        assert translation.motion.n_frames == expected.motion.n_frames
        np.testing.assert_allclose(translation.motion.positions, expected.motion.positions)
    assert not any(name.startswith("last_") for name in vars(planted_translator))


def test_novelty_ranks_a_new_performance_below_a_new_action(shared_data):
    from explorer.evaluate.datasets import xia_pairs

    pairs = xia_pairs(shared_data)
    walk_a, walk_c = pairs["walk"]
    ka, kc = int(0.6 * walk_a.n_frames), int(0.6 * walk_c.n_frames)
    train = [(walk_a.frames(0, ka), walk_c.frames(0, kc)), pairs["run"], pairs["jump"]]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        translator = Translator(progress=False).fit(train)
    familiar = translator.novelty(walk_a.frames(ka))
    new = translator.novelty(pairs["punch"][0])
    assert familiar.score < new.score
    assert np.mean(familiar.distance) < np.mean(new.distance)


def test_contacts_found_on_a_generated_walk_match_the_planted_ones():
    motion, truth = walk_motion(cycles=3, fps=60.0)
    found = detect_contacts(motion)
    assert found.mask.shape == truth.shape
    assert (found.mask == truth).mean() > 0.93
    assert foot_skate(motion, found) < 0.02


def test_two_bone_ik_reaches_the_target_and_keeps_bone_lengths():
    hip = np.zeros((3, 3))
    target = np.array([[0.0, -1.5, 0.2], [0.3, -1.2, 0.1], [0.0, -3.0, 0.0]])
    knee_hint = np.array([[0.0, -1.0, 0.5]] * 3)
    knee, ankle = two_bone_ik(hip, target, knee_hint, 1.0, 1.0)
    np.testing.assert_allclose(np.linalg.norm(knee - hip, axis=1), 1.0)
    np.testing.assert_allclose(np.linalg.norm(ankle - knee, axis=1), 1.0)
    np.testing.assert_allclose(ankle[:2], target[:2], atol=1e-9)
    assert np.linalg.norm(ankle[2]) == pytest.approx(2.0, rel=1e-6)  # out of reach: straight leg


def test_clean_up_removes_planted_foot_sliding():
    motion, _ = walk_motion(cycles=3, fps=60.0)
    contacts = detect_contacts(motion)
    pos = np.array(motion.positions)
    legs = [motion.skeleton.index(n) for n in ("LeftFoot", "LeftToeBase", "RightFoot", "RightToeBase")]
    pos[:, legs, 2] += 0.02 * motion.height * np.sin(np.arange(motion.n_frames) / 5.0)[:, None]
    sliding = motion.with_positions(pos)
    cleaned = clean_feet(sliding, contacts)
    assert foot_skate(cleaned, contacts) < 0.2 * foot_skate(sliding, contacts)
    np.testing.assert_array_equal(sliding.positions, pos)  # input not modified


def test_translated_walk_keeps_its_feet_planted(planted_translator):
    new = _walk(WalkStyle(period=1.0, stride=1.2), 2.5, "new walk")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = planted_translator.translate(new).motion
        raw = planted_translator.translate(new, foot_cleanup=False).motion
    assert foot_skate(out) <= foot_skate(new)
    assert foot_skate(out) <= foot_skate(raw)


def test_save_and_load_keep_the_guard(planted_translator, tmp_path):
    path = tmp_path / "model.npz"
    planted_translator.save(path)
    loaded = Translator.load(path)
    new = _walk(WalkStyle(period=1.0, stride=1.2), 2.5, "new walk")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        np.testing.assert_allclose(
            loaded.translate(new).motion.positions,
            planted_translator.translate(new).motion.positions,
            atol=1e-9,
        )
    assert loaded.rate_ == planted_translator.rate_


def test_one_training_pair_gives_no_uncalibrated_novelty_warning(planted_pairs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        translator = Translator(progress=False).fit(planted_pairs[:1])
    jump = jump_motion(ADULT_BODY, ADULT_TIMING, ADULT_STYLE, fps=FPS, name="jump").to_motion()
    novelty = translator.novelty(jump)
    assert not novelty.calibrated and not novelty.is_novel
    assert novelty.score > 0.5  # far from the training frames all the same
    assert "not calibrated" in novelty.describe()
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        translator.translate(jump)
    assert not any("unlike the training pairs" in str(w.message) for w in seen)
    # the KD-trees of the training frames are built once, not on every assessment
    from explorer.style.guard import novelty as novelty_module

    reference = translator.guard_.reference
    reference.assess(np.zeros((3, reference.frames.shape[1])))  # built by now
    built = []
    real = novelty_module._trees
    try:
        novelty_module._trees = lambda *a: built.append(1) or real(*a)
        first, second = translator.novelty(jump), translator.novelty(jump)
    finally:
        novelty_module._trees = real
    assert built == [] and first.score == second.score


def test_a_standing_input_gives_standing_feet():
    """A still input's contacts hold however far the output drifts: still feet."""
    motion, _ = walk_motion(cycles=1, fps=30.0)
    still = Motion(motion.skeleton, np.repeat(motion.positions[:1], 60, axis=0), motion.fps)
    pos = np.array(still.positions)
    t = np.arange(60)[:, None]
    pos[..., 0] += 0.004 * motion.height * t  # the whole body drifts sideways ...
    legs = [motion.skeleton.index(n) for n in ("LeftFoot", "LeftToeBase", "RightFoot", "RightToeBase")]
    pos[:, legs, 2] += 0.01 * motion.height * np.sin(t / 4.0)  # ... and the feet shuffle
    drifting = still.with_positions(pos)
    assert foot_skate(drifting) > 0.05
    out = keep_contacts(still, drifting, np.arange(60, dtype=float))
    assert foot_skate(out) < 1e-9
    flat = out.positions[:, legs][..., [0, 2]]
    np.testing.assert_allclose(flat, np.broadcast_to(flat[:1], flat.shape), atol=1e-9)


def test_skate_is_the_horizontal_speed_of_planted_feet_over_the_height():
    """Known answer: a standing figure sliding (feet and all) at 0.2 heights/s along the ground."""
    motion, _ = walk_motion(cycles=1, fps=30.0)
    still = np.repeat(motion.positions[:1], 40, axis=0)
    pos = still.copy()
    pos[..., 0] += 0.2 * motion.height / motion.fps * np.arange(40)[:, None]
    assert foot_skate(Motion(motion.skeleton, pos, motion.fps)) == pytest.approx(0.2, rel=1e-9)
    assert foot_skate(Motion(motion.skeleton, still, motion.fps)) == 0.0


def test_travel_correction_takes_back_a_spin_and_drift_on_planted_feet():
    """Known answer: a standing pose turned and moved rigidly over time (both feet down) is
    brought back to its first frame exactly."""
    motion, _ = walk_motion(cycles=1, fps=30.0)
    n = 50
    still = np.repeat(motion.positions[:1], n, axis=0)
    angle = np.linspace(0.0, 0.6, n)  # about the vertical (Y)
    c, s_ = np.cos(angle)[:, None], np.sin(angle)[:, None]
    moved = still.copy()
    moved[..., 0] = c * still[..., 0] + s_ * still[..., 2] + 0.3 * np.arange(n)[:, None]
    moved[..., 2] = -s_ * still[..., 0] + c * still[..., 2]
    joints = np.array(
        [motion.skeleton.index(k) for k in ("LeftFoot", "LeftToeBase", "RightFoot", "RightToeBase")]
    )
    mask = np.ones((n, 4), bool)
    turn, shift = travel_correction(moved, joints, mask, [0, 2], motion.fps, motion.height)
    cos, sin = np.cos(turn)[:, None], np.sin(turn)[:, None]
    back_x = cos * moved[..., 0] - sin * moved[..., 2] + shift[:, :1]
    back_z = sin * moved[..., 0] + cos * moved[..., 2] + shift[:, 1:]
    np.testing.assert_allclose(back_x, still[..., 0], atol=1e-4 * motion.height)
    np.testing.assert_allclose(back_z, still[..., 2], atol=1e-4 * motion.height)


def test_pins_fade_in_and_out_without_adding_jitter():
    """The clean-up's blends into and out of contact keep the evaluation's jitter of a
    sliding walk (against the clean walk) within 20 % of the walk's own (measured 1.14;
    with the toe's pin applied on the wrong leg it was tens of times the child's)."""
    motion, _ = walk_motion(cycles=3, fps=60.0)
    contacts = detect_contacts(motion)
    pos = np.array(motion.positions)
    legs = [motion.skeleton.index(n) for n in ("LeftFoot", "LeftToeBase", "RightFoot", "RightToeBase")]
    pos[:, legs, 2] += 0.02 * motion.height * np.sin(np.arange(motion.n_frames) / 5.0)[:, None]
    cleaned = clean_feet(motion.with_positions(pos), contacts)
    assert foot_skate(cleaned, contacts) < 0.01
    assert evaluate(cleaned, motion).jitter < 1.2


@pytest.fixture(scope="module")
def real_walk(shared_data):
    """A translator of the first 60 % of the Xia childlike walk, the held-out adult and child."""
    from explorer.evaluate.datasets import xia_pairs

    adult, child = xia_pairs(shared_data)["walk"]
    ka, kc = int(0.6 * adult.n_frames), int(0.6 * child.n_frames)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        translator = Translator(progress=False).fit([(adult.frames(0, ka), child.frames(0, kc))])
    return translator, adult.frames(ka), child.frames(kc)


def test_default_translation_of_a_real_walk_skates_no_more_than_its_input(real_walk):
    translator, held, _ = real_walk
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = translator.translate(held).motion
        raw = translator.translate(held, foot_cleanup=False).motion
    assert foot_skate(out) <= foot_skate(held)
    assert foot_skate(out) < 0.5 * foot_skate(raw)


def test_the_written_bvh_of_a_real_walk_keeps_its_feet_planted(real_walk, tmp_path):
    """The file the user gets: the export's fixed bone lengths move the cleaned feet again
    (on this walk plain export skates at about twice the input's speed); the writer puts the
    exported feet back where the clean-up planted them and exports that, without making the
    motion much jerkier than the plain export (pinning the exported feet afresh, as it did
    before, swung the knees: written jitter up to 2.1 times the child's across actions)."""
    from explorer.evaluate.fairness import through_export
    from explorer.evaluate.metrics import evaluate
    from explorer.export.write import write_motion
    from explorer.formats.bvh import read_bvh

    translator, held, held_child = real_walk
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        translation = translator.translate(held)
    out, contacts = translation.motion, translation.contacts
    assert contacts is not None and contacts.source is held
    assert foot_skate(through_export(out)) > 1.5 * foot_skate(held)  # plain export slides
    write_motion(out, tmp_path / "walk.bvh", feet=contacts)
    written = read_bvh(tmp_path / "walk.bvh").to_motion()
    assert written.n_frames == out.n_frames
    assert foot_skate(written) <= foot_skate(held)
    # the second clean-up moves feet, not the body: the error against the child is unchanged
    scored, plain = evaluate(written, held_child), evaluate(through_export(out), held_child)
    assert scored.error == pytest.approx(evaluate(out, held_child).error, rel=0.05)
    assert scored.jitter <= 1.1 * plain.jitter  # measured: see the FOLLOW_FADE docstring
    assert translator.translate(held, foot_cleanup=False).contacts is None


def test_a_pinned_ankle_near_full_reach_does_not_make_the_knee_pop():
    """The knee solved by two-bone IK moves much faster than the hip-ankle distance near full
    extension: a target that sweeps smoothly through full reach made the hard-clamped knee
    snap straight (the translated walks' knees, issue 25); the eased reach keeps it smooth, and
    a bent leg whose target is its own ankle keeps its pose."""
    from explorer.ik.footik import LEG_SOFTNESS
    from explorer.ik.two_bone import leg_lengths, place_leg
    from explorer.motion.contacts import legs

    motion, _ = walk_motion(cycles=1, fps=120.0)
    leg = legs(motion.skeleton)[0]
    pos = np.array(motion.positions)
    upper, lower = leg_lengths(pos, leg)
    pos[:, leg.hip] = pos[0, leg.hip]  # a still hip, the knee bent forward: one bend plane
    pos[:, leg.knee] = pos[:, leg.hip] + upper * np.array([0.0, -0.96, 0.28])
    full = (upper + lower)[:, 0]
    t = np.linspace(0.0, 1.0, motion.n_frames)
    reach = 0.95 + 0.08 * np.sin(np.pi * t) ** 2  # 0.95 -> 1.03 -> 0.95 of the leg's length
    down = np.array([0.0, -1.0, 0.0])
    target = pos[:, leg.hip] + (reach * full)[:, None] * down
    knees = {}
    for softness in (0.0, LEG_SOFTNESS):
        moved = pos.copy()
        flat = [0, 2]
        place_leg(
            moved,
            motion.skeleton,
            leg,
            target,
            None,
            (upper, lower),
            moved[:, leg.toe],
            np.zeros(len(t)),
            flat,
            softness,
        )
        knees[softness] = moved[:, leg.knee]
        np.testing.assert_allclose(
            np.linalg.norm(moved[:, leg.knee] - moved[:, leg.hip], axis=1), upper[:, 0]
        )
    jerk = {s: np.abs(np.diff(k, n=3, axis=0)).max() for s, k in knees.items()}
    assert jerk[LEG_SOFTNESS] < 0.2 * jerk[0.0]
    bent = reach < 1.0 - 4 * LEG_SOFTNESS
    np.testing.assert_allclose(knees[LEG_SOFTNESS][bent], knees[0.0][bent], atol=1e-6 * motion.height)
    own = pos.copy()
    place_leg(
        own,
        motion.skeleton,
        leg,
        pos[:, leg.ankle],
        None,
        leg_lengths(pos, leg),
        own[:, leg.toe],
        np.zeros(len(t)),
        [0, 2],
        LEG_SOFTNESS,
    )
    own_full = np.sum(leg_lengths(pos, leg), axis=0)[:, 0]
    straight = (
        np.linalg.norm(pos[:, leg.ankle] - pos[:, leg.hip], axis=1) > (1.0 - 4 * LEG_SOFTNESS) * own_full
    )
    np.testing.assert_allclose(own[~straight], pos[~straight], atol=1e-9 * motion.height)
