"""The sample generator and the committed data_samples/ it wrote."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import shared_file

from explorer.formats.bvh import read_bvh
from explorer.formats.kinect import KINECT_JOINTS, load_kinect_motion, read_kinect_csv
from explorer.samples import (
    ADULT_TIMING,
    CHILD_BODY,
    CHILD_STYLE,
    CHILD_TIMING,
    JumpTiming,
    build_skeleton,
    generate_samples,
    jump_motion,
    true_warp,
)
from explorer.samples.__main__ import main
from explorer.samples.keyposes import GRAVITY

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "data_samples"
STEMS = ("adult_jump", "child_jump", "adult2_jump")
CSV = {
    "adult_jump": "POSE-901_01-Jump as high as you can-1500000000000.csv",
    "child_jump": "POSE-902_01-Jump as high as you can-1500000100000.csv",
    "adult2_jump": "POSE-903_01-Jump as high as you can-1500000200000.csv",
}


@pytest.fixture(scope="module")
def motions():
    return {stem: read_bvh(SAMPLES / f"{stem}.bvh").to_motion() for stem in STEMS}


@pytest.fixture(scope="module")
def warp_record():
    return json.loads((SAMPLES / "true_warp.json").read_text())


def _toes(motion):
    sk = motion.skeleton
    return motion.positions[:, [sk.index("LeftToeBase"), sk.index("RightToeBase")]]


def _airborne(motion, clearance=0.5):
    """Frames with both toes (the lowest joints) above the ground."""
    return np.all(_toes(motion)[..., 1] > clearance, axis=1)


def _arm_elevation(motion):
    """Angle of the shoulder-to-wrist vector from hanging down, in the sagittal plane (deg)."""
    sk = motion.skeleton
    arm = motion.positions[:, sk.index("LeftHand")] - motion.positions[:, sk.index("LeftArm")]
    return np.unwrap(np.degrees(np.arctan2(arm[:, 2], -arm[:, 1])), period=360)


# ---------------------------------------------------------------- reproducibility
def test_generator_reproduces_committed_files_byte_for_byte(tmp_path):
    paths = generate_samples(tmp_path)
    committed = sorted(p.name for p in SAMPLES.iterdir() if p.name != "README.md")
    assert sorted(p.name for p in paths.values()) == committed
    for path in paths.values():
        assert path.read_bytes() == (SAMPLES / path.name).read_bytes(), path.name


def test_command_line_writes_the_bvh_files(tmp_path, capsys):
    assert main(["--out", str(tmp_path / "out"), "--no-kinect"]) == 0
    written = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert written == ["adult2_jump.bvh", "adult_jump.bvh", "child_jump.bvh", "true_warp.json"]
    assert "true_warp" in capsys.readouterr().out


def test_jump_motion_is_deterministic_and_pure():
    first = jump_motion(CHILD_BODY, CHILD_TIMING, CHILD_STYLE)
    second = jump_motion(CHILD_BODY, CHILD_TIMING, CHILD_STYLE)
    np.testing.assert_array_equal(first.values, second.values)
    assert first.n_frames == CHILD_TIMING.boundaries(60)[-1] + 1


# ---------------------------------------------------------------- skeleton
def test_skeleton_has_the_xia_cmu_topology(shared_data):
    xia = read_bvh(shared_file(shared_data, "xia/rest.bvh")).skeleton
    ours = read_bvh(SAMPLES / "adult_jump.bvh").skeleton
    assert ours.names == xia.names
    np.testing.assert_array_equal(ours.parents, xia.parents)
    assert ours.channels == xia.channels
    assert [s.parent for s in ours.end_sites] == [s.parent for s in xia.end_sites]
    zero = [n for n, o in zip(xia.names, xia.offsets) if np.allclose(o, 0)]
    assert [n for n, o in zip(ours.names, ours.offsets) if np.allclose(o, 0)] == zero


def test_skeleton_is_y_up_facing_z_left_positive_x():
    sk = build_skeleton(CHILD_BODY)
    rest = sk.rest_positions()
    assert rest[sk.index("Head"), 1] > 0 > rest[sk.index("LeftFoot"), 1]
    assert rest[sk.index("LeftUpLeg"), 0] > 0 > rest[sk.index("RightUpLeg"), 0]
    assert rest[sk.index("LeftToeBase"), 2] > rest[sk.index("LeftFoot"), 2]


# ---------------------------------------------------------------- child versus adult
def test_child_is_about_two_thirds_of_the_adult(motions):
    ratio = motions["child_jump"].height / motions["adult_jump"].height
    assert 0.62 <= ratio <= 0.72


def test_adult2_is_a_second_take_of_the_same_adult(motions):
    first, second = motions["adult_jump"], motions["adult2_jump"]
    np.testing.assert_array_equal(second.skeleton.offsets, first.skeleton.offsets)
    assert second.n_frames != first.n_frames
    # a higher jump: longer in the air, the hips' apex higher above standing
    assert _airborne(second).sum() > _airborne(first).sum()

    def rise(motion):
        return motion.positions[:, 0, 1].max() - motion.positions[0, 0, 1]

    assert rise(second) > 1.1 * rise(first)


def test_child_head_is_relatively_larger_and_legs_shorter(motions):
    def parts(motion):
        sk, pos = motion.skeleton, motion.positions[0]
        head = pos[sk.index("Head"), 1] - pos[sk.index("Neck1"), 1]
        legs = pos[sk.index("LeftUpLeg"), 1] - pos[sk.index("LeftFoot"), 1]
        return head / motion.height, legs / motion.height

    child_head, child_legs = parts(motions["child_jump"])
    adult_head, adult_legs = parts(motions["adult_jump"])
    assert child_head > 1.2 * adult_head
    assert child_legs < adult_legs


def test_flight_is_shorter_for_the_child(motions, warp_record):
    flights = {stem: int(_airborne(m).sum()) for stem, m in motions.items()}
    assert flights["child_jump"] < flights["adult_jump"] - 5
    # airborne exactly strictly between take-off and touch-down frames
    cb = warp_record["child_phase_boundaries"]
    air = np.flatnonzero(_airborne(motions["child_jump"]))
    assert (air[0], air[-1]) == (cb[3] + 1, cb[4] - 1)


def test_anticipation_is_longer_for_the_child(motions):
    def anticipation_seconds(motion):
        hip = motion.positions[:, 0, 1]
        start = int(np.argmax(hip < hip[0] - 1.0))
        takeoff = int(np.argmax(_airborne(motion)))
        return (takeoff - start) / motion.fps

    assert anticipation_seconds(motions["child_jump"]) > 1.4 * anticipation_seconds(motions["adult_jump"])


def test_landing_crouch_is_deeper_for_the_child(motions):
    def lowest(motion):
        return motion.positions[:, 0, 1].min() / motion.height

    assert lowest(motions["child_jump"]) < lowest(motions["adult_jump"]) - 0.08


def test_arm_swing_is_larger_for_the_child(motions):
    child = np.ptp(_arm_elevation(motions["child_jump"]))
    adult = np.ptp(_arm_elevation(motions["adult_jump"]))
    assert child > adult + 20


# ---------------------------------------------------------------- physics
@pytest.mark.parametrize("stem", STEMS)
def test_feet_stay_planted_in_stance_and_never_go_below_ground(motions, warp_record, stem):
    motion = motions[stem]
    toes = _toes(motion)
    assert toes[..., 1].min() > -1e-5
    n = motion.n_frames
    airborne = _airborne(motion, clearance=1e-3)
    takeoff, touchdown = int(np.argmax(airborne)), n - 1 - int(np.argmax(airborne[::-1]))
    for stance in (slice(0, takeoff), slice(touchdown + 1, n)):
        np.testing.assert_allclose(toes[stance, :, 1], 0.0, atol=1e-5)
        planted = toes[stance, :, 2]
        assert np.abs(planted - planted[0]).max() < 1e-5
    assert toes[-1, 0, 2] - toes[0, 0, 2] > 30  # a forward jump


@pytest.mark.parametrize("stem", STEMS)
def test_flight_is_ballistic_and_root_height_has_no_velocity_jump(motions, stem):
    motion = motions[stem]
    hip = motion.positions[:, 0, 1]
    acceleration = np.diff(hip, 2) * motion.fps**2
    air = np.flatnonzero(_airborne(motion))
    np.testing.assert_allclose(acceleration[air[1:-2]], -GRAVITY, rtol=1e-4)
    # a velocity jump of ~2 m/s at take-off would show as ~12000 cm/s^2 in one frame
    assert np.abs(acceleration).max() < 6 * GRAVITY


# ---------------------------------------------------------------- true warp
def test_true_warp_is_admissible_for_dtw(warp_record, motions):
    frac = np.array(warp_record["child_to_adult_frame"])
    rounded = np.array(warp_record["child_to_adult_frame_rounded"])
    n_child, n_adult = motions["child_jump"].n_frames, motions["adult_jump"].n_frames
    assert len(frac) == len(rounded) == n_child
    assert (frac[0], frac[-1]) == (0.0, n_adult - 1)
    assert (rounded[0], rounded[-1]) == (0, n_adult - 1)
    steps = np.diff(frac)
    assert steps.min() >= 0 and steps.max() <= 2
    assert set(np.diff(rounded)) <= {0, 1, 2}
    assert warp_record["child_file"] == "child_jump.bvh"
    assert warp_record["adult_file"] == "adult_jump.bvh"
    np.testing.assert_array_equal(
        np.interp(warp_record["child_phase_boundaries"], np.arange(n_child), frac),
        warp_record["adult_phase_boundaries"],
    )


def test_true_warp_maps_child_events_onto_adult_events(warp_record, motions):
    child, adult = motions["child_jump"], motions["adult_jump"]
    frac = np.array(warp_record["child_to_adult_frame"])
    assert abs(frac[child.positions[:, 0, 1].argmin()] - adult.positions[:, 0, 1].argmin()) <= 1
    assert abs(frac[np.argmax(_airborne(child))] - np.argmax(_airborne(adult))) <= 1
    # the child's arms swing CHILD_STYLE.arm_shift ahead of the phase the warp gives
    ca, aa = _arm_elevation(child), _arm_elevation(adult)
    lead = -CHILD_STYLE.arm_shift * child.fps
    assert abs(np.interp(ca.argmin() + lead, np.arange(child.n_frames), frac) - aa.argmin()) <= 2
    assert abs(frac[ca.argmin()] - aa.argmin()) > 2
    # hip height relative to stature, adult sampled along the warp, follows the child
    rounded = np.array(warp_record["child_to_adult_frame_rounded"])
    child_hip = child.positions[:, 0, 1] / child.height
    adult_hip = adult.positions[rounded, 0, 1] / adult.height
    assert np.corrcoef(child_hip, adult_hip)[0, 1] > 0.95
    # while the adult sampled uniformly (no warp) does not
    uniform = np.rint(np.linspace(0, adult.n_frames - 1, child.n_frames)).astype(int)
    assert np.corrcoef(child_hip, adult.positions[uniform, 0, 1])[0, 1] < 0.9


def test_true_warp_refuses_an_inadmissible_pair():
    fast_child = JumpTiming(flight=0.1)
    with pytest.raises(ValueError, match="phase flight.*at most 2"):
        true_warp(fast_child, ADULT_TIMING)


# ---------------------------------------------------------------- Kinect CSV
@pytest.mark.parametrize("stem", STEMS)
def test_kinect_csv_reads_back_as_the_same_jump(motions, stem):
    path = SAMPLES / CSV[stem]
    recording = read_kinect_csv(path)
    assert recording.info is not None and recording.info.motion_name == "Jump as high as you can"
    kinect = load_kinect_motion(path)
    assert kinect.skeleton.n_joints == len(KINECT_JOINTS) == 20
    bvh = motions[stem]
    assert kinect.height == pytest.approx(bvh.height / 100, rel=0.1)
    hip = kinect.positions[:, KINECT_JOINTS.index("HipCenter"), 1]
    assert hip[0] == pytest.approx(bvh.positions[0, 0, 1] / 100, abs=1e-6)
    assert hip.min() == pytest.approx(bvh.positions[:, 0, 1].min() / 100, abs=0.02)
    assert kinect.duration == pytest.approx(bvh.duration, abs=0.1)
    steps = np.diff(recording.timestamps)
    assert np.ptp(steps) > 0.001 and abs(np.median(steps) - 1 / 30) < 0.002  # irregular ~30 Hz
    assert recording.dropped_rows == 0 and sum(recording.dropouts_per_joint.values()) == 0


# ---------------------------------------------------------------- dynamics
def test_shifted_moves_a_curve_by_whole_and_fractional_frames():
    from explorer.samples.dynamics import shifted

    ramp = np.arange(100.0)
    np.testing.assert_allclose(shifted(ramp, 60.0, -0.05)[10:90], ramp[10:90] + 3.0)
    np.testing.assert_allclose(shifted(ramp, 60.0, 0.025)[10:90], ramp[10:90] - 1.5)
    np.testing.assert_array_equal(shifted(ramp, 60.0, 0.0), ramp)


def test_styles_without_dynamics_keep_their_curves():
    from dataclasses import replace

    from explorer.motion.kinematics import channel_slices

    base = jump_motion(CHILD_BODY, CHILD_TIMING, CHILD_STYLE).values
    off = jump_motion(CHILD_BODY, CHILD_TIMING, replace(CHILD_STYLE, arm_shift=0.0)).values
    # the arms' lead moves the shoulder and elbow channels only
    skeleton = build_skeleton(CHILD_BODY)
    cols = channel_slices(skeleton)
    arms = np.zeros(skeleton.n_channels, bool)
    for joint in ("LeftArm", "RightArm", "LeftForeArm", "RightForeArm"):
        arms[cols[skeleton.index(joint)]] = True
    np.testing.assert_array_equal(base[:, ~arms], off[:, ~arms])
    assert np.abs(base[:, arms] - off[:, arms]).max() > 10.0
