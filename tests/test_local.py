"""Local coordinates, root channels, normalization and their inverses."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import shared_file

from explorer.errors import MotionDataError
from explorer.formats.bvh import read_bvh
from explorer.motion.local import ChannelStats, detect_up_axis, to_local, to_world
from explorer.motion.rotations import axis_rotation

CLIPS = [
    ("xia/neutral_16_000.bvh", 1),
    ("xia/childlike_01_000.bvh", 1),
    ("bandai/dataset-1_walk-left_normal_001.bvh", 1),
    ("bandai/dataset-1_dash_normal_001.bvh", 1),
    ("cmu/01_01_v01_mblab.bvh", 2),
]


@pytest.mark.parametrize("relative, up", CLIPS)
def test_local_to_world_round_trip_on_real_clips(shared_data, relative, up):
    motion = read_bvh(shared_file(shared_data, relative)).to_motion()
    assert detect_up_axis(motion) == up
    local = to_local(motion)
    assert local.up_axis == up
    back = to_world(local)
    np.testing.assert_allclose(back.positions, motion.positions, atol=1e-10 * motion.height, rtol=0)
    # the hip centre is the origin of local coordinates
    np.testing.assert_allclose(local.joints[:, motion.skeleton.hip_index], 0.0, atol=1e-12)
    # the root height channel is the hip height
    np.testing.assert_allclose(local.root[:, 0], motion.positions[:, motion.skeleton.hip_index, up])


def test_local_joints_do_not_depend_on_heading_or_place(shared_data):
    motion = read_bvh(shared_file(shared_data, "xia/neutral_16_000.bvh")).to_motion()
    turned = axis_rotation(1, 1.1) @ np.eye(3)
    moved = motion.with_positions(motion.positions @ turned.T + np.array([50.0, 0.0, -20.0]))
    a, b = to_local(motion), to_local(moved)
    np.testing.assert_allclose(a.joints, b.joints, atol=1e-9)
    np.testing.assert_allclose(a.root, b.root, atol=1e-9)
    assert b.start_yaw == pytest.approx(a.start_yaw + 1.1)


def test_jump_moves_forward_in_the_heading_frame(shared_data):
    motion = read_bvh(shared_file(shared_data, "xia/neutral_16_000.bvh")).to_motion()
    local = to_local(motion)
    travelled = local.root[1:, 1].sum() / local.fps
    hip = motion.positions[:, 0]
    horizontal = np.hypot(*(hip[-1] - hip[0])[[0, 2]])
    # a forward jump: the forward channel carries (nearly) all of the horizontal travel
    assert travelled == pytest.approx(horizontal, rel=0.15)
    assert abs(local.root[1:, 2].sum() / local.fps) < 0.3 * horizontal


def test_planted_trajectory_is_reproduced():
    # a two-joint "body": walking in a circle while turning, Y up
    from explorer.motion.motion import Motion
    from explorer.motion.skeleton import Skeleton

    names = ("hip", "hip_l", "hip_r", "spine")
    offsets = np.array([[0, 0, 0], [1.0, 0, 0], [-1.0, 0, 0], [0, 3.0, 0]])
    sk = Skeleton(names, np.array([-1, 0, 0, 0]), offsets)
    t = np.linspace(0, 2 * np.pi, 200)
    yaw = t
    centre = np.stack([10 * np.sin(t), 9 + 0.5 * np.sin(5 * t), 10 * np.cos(t)], axis=1)
    rot = axis_rotation(1, yaw)
    positions = centre[:, None, :] + np.einsum("tij,kj->tki", rot, offsets)
    motion = Motion(sk, positions, fps=50)
    local = to_local(motion, heading_smoothing=0.0)
    # the body frame is constant in local coordinates
    np.testing.assert_allclose(local.joints, np.broadcast_to(offsets, local.joints.shape), atol=1e-9)
    np.testing.assert_allclose(local.root[1:, 3], np.diff(yaw) * 50, atol=1e-9)
    np.testing.assert_allclose(to_world(local).positions, positions, atol=1e-9)


def test_normalization_round_trip_and_floor(shared_data):
    motion = read_bvh(shared_file(shared_data, "bandai/dataset-1_bye_normal_001.bvh")).to_motion()
    local = to_local(motion)
    channels = local.channels
    floors = local.channel_floors(0.01)
    stats = ChannelStats.fit(channels, floors)
    z = stats.normalize(channels)
    moving = ~stats.constant
    np.testing.assert_allclose(z[:, moving].mean(axis=0), 0.0, atol=1e-9)
    np.testing.assert_allclose(z[:, moving].std(axis=0), 1.0, atol=1e-9)
    # constant channels (the hip, at the origin by construction) stay finite and small
    assert np.all(np.isfinite(z))
    assert np.all(z[:, stats.constant].std(axis=0) < 1.0)
    assert stats.constant[3 * motion.skeleton.hip_index : 3 * motion.skeleton.hip_index + 3].all()
    np.testing.assert_allclose(stats.denormalize(z), channels, atol=1e-9)
    round_tripped = ChannelStats.from_dict(stats.to_dict())
    np.testing.assert_array_equal(round_tripped.std, stats.std)


def test_with_channels_rebuilds_the_motion(shared_data):
    motion = read_bvh(shared_file(shared_data, "xia/childlike_16_000.bvh")).to_motion()
    local = to_local(motion)
    rebuilt = to_world(local.with_channels(local.channels))
    np.testing.assert_allclose(rebuilt.positions, motion.positions, atol=1e-9)
    with pytest.raises(MotionDataError, match=r"channels must have shape \(T, 97\)"):
        local.with_channels(np.zeros((4, 5)))


def test_nan_frames_are_refused_with_the_frame(shared_data):
    motion = read_bvh(shared_file(shared_data, "xia/childlike_16_000.bvh")).to_motion()
    positions = motion.positions.copy()
    positions[17, 4] = np.nan
    with pytest.raises(MotionDataError, match=r"first at frame 17, joint LeftFoot"):
        to_local(motion.with_positions(positions))
