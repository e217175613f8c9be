"""Iterative motion warping: planted warps, monotone cost, groups, real data, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import shared_file

from explorer.align.imw import WarpParams, imw, imw_groups
from explorer.errors import AlignmentError
from explorer.formats.bvh import read_bvh


def smooth_signal(n_frames, n_channels, seed):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, n_frames)[:, None]
    freq = rng.uniform(1.0, 4.0, size=(3, n_channels))
    phase = rng.uniform(0, 2 * np.pi, size=(3, n_channels))
    return sum(np.sin(2 * np.pi * freq[k] * t + phase[k]) / (k + 1) for k in range(3))


def planted_path(n_child, seed):
    """A monotone path with runs of repetitions and of deletions."""
    rng = np.random.default_rng(seed)
    steps = []
    while len(steps) < n_child - 1:
        kind = rng.choice([0, 1, 2])
        steps += {0: [1, 0, 1, 0, 1], 1: [1] * 6, 2: [2, 1, 2, 2, 1]}[int(kind)]
    path = np.concatenate([[0], np.cumsum(steps[: n_child - 1])])
    return path


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_planted_time_warp_is_recovered(seed):
    n_child = 150
    true_path = planted_path(n_child, seed)
    n_adult = int(true_path[-1]) + 1
    u = smooth_signal(n_adult, 4, seed)
    v = 1.3 * u[true_path] + 0.4  # uniform scale and offset
    steps = np.diff(true_path)
    assert (steps == 0).sum() > 5 and (steps == 2).sum() > 5
    result = imw(u, v, WarpParams(scale_smoothness=1e4, offset_smoothness=1e4))
    close = np.abs(result.path - true_path) <= 1
    assert close.mean() >= 0.95
    assert np.abs(result.warped - v).mean() < 0.05


def test_cost_history_never_rises():
    u = smooth_signal(120, 3, 5)
    v = 0.7 * smooth_signal(140, 3, 6) + 0.2 * u[np.linspace(0, 119, 140).astype(int)]
    result = imw(u, v, WarpParams(scale_smoothness=50.0, offset_smoothness=50.0, tol=0.0, max_iter=15))
    history = result.cost_history
    assert history.size == result.iterations + 1 >= 3
    assert np.all(np.diff(history) <= 1e-9 * history[0])
    assert history[-1] < history[0]
    assert result.cost == history[-1]


def test_result_fields_and_consistency():
    u = smooth_signal(80, 2, 7)
    v = smooth_signal(90, 2, 8)
    params = WarpParams(max_repeats=3, band=30)
    result = imw(u, v, params)
    assert result.params is params
    assert result.path.shape == (90,) and result.path[0] == 0 and result.path[-1] == 79
    assert set(np.unique(np.diff(result.path))) <= {0, 1, 2}
    assert result.scale.shape == result.offset.shape == (80, 2)
    p = result.path
    np.testing.assert_allclose(result.warped, result.scale[p] * u[p] + result.offset[p])
    assert np.abs(p - np.arange(90) * 79 / 89).max() <= 30


def test_groups_equal_separate_runs():
    u = smooth_signal(70, 6, 9)
    v = smooth_signal(75, 6, 10)
    groups = [[0, 1, 2], [3, 4, 5], [5, 0]]
    together = imw_groups(u, v, groups)
    for cols, result in zip(groups, together):
        alone = imw(u[:, cols], v[:, cols])
        np.testing.assert_array_equal(result.path, alone.path)
        np.testing.assert_allclose(result.scale, alone.scale, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(result.cost_history, alone.cost_history, rtol=1e-10)
        assert result.iterations == alone.iterations and result.converged == alone.converged


def test_converges_on_an_easy_pair():
    u = smooth_signal(100, 3, 11)
    result = imw(u, 2.0 * u - 1.0)
    assert result.converged and result.iterations < 20
    np.testing.assert_array_equal(result.path, np.arange(100))


def _channels(path):
    motion = read_bvh(path).to_motion()
    pos = motion.positions - motion.positions[:, :1]
    x = pos[:, 2:].reshape(motion.n_frames, -1)  # drop Hips and LHipJoint (at the root)
    keep = x.std(axis=0) > 1e-6 * motion.height
    return (x[:, keep] - x[:, keep].mean(0)) / x[:, keep].std(0)


def test_xia_jump_shared_and_per_joint(shared_data):
    u = _channels(shared_file(shared_data, "xia/neutral_16_000.bvh"))
    v = _channels(shared_file(shared_data, "xia/childlike_16_000.bvh"))
    assert u.shape[1] == v.shape[1]
    shared = imw(u, v)
    assert shared.path[0] == 0 and shared.path[-1] == u.shape[0] - 1
    assert np.all(np.diff(shared.cost_history) <= 1e-9 * shared.cost_history[0])
    residual = np.sqrt(np.mean((shared.warped - v) ** 2))
    unwarped = np.sqrt(np.mean((u[np.linspace(0, u.shape[0] - 1, v.shape[0]).astype(int)] - v) ** 2))
    assert residual < 0.5 * unwarped
    groups = [list(range(c, min(c + 3, u.shape[1]))) for c in range(0, u.shape[1], 3)]
    per_joint = imw_groups(u, v, groups)
    assert len(per_joint) == len(groups)
    for result in per_joint:
        assert np.all(np.diff(result.cost_history) <= 1e-9 * result.cost_history[0])


# ------------------------------------------------------------------ bad input
def test_length_one_raises():
    with pytest.raises(AlignmentError, match="child clip has 1 frame"):
        imw(np.ones((5, 2)), np.ones((1, 2)))


def test_constant_channel_names_the_channel():
    u = smooth_signal(40, 2, 12)
    u[:, 1] = 3.0
    with pytest.raises(AlignmentError, match=r"channel 'LeftKnee\.y' \(column 1\).*ridge"):
        imw(u, smooth_signal(40, 2, 13), channel_names=["LeftKnee.x", "LeftKnee.y"])
    assert np.isfinite(imw(u, smooth_signal(40, 2, 13), WarpParams(ridge=1e-3)).cost)


def test_nan_frame_is_named():
    u = smooth_signal(40, 2, 14)
    u[17, 1] = np.nan
    with pytest.raises(AlignmentError, match="adult frame 17 .*fill or trim"):
        imw(u, smooth_signal(40, 2, 15))


@pytest.mark.parametrize(
    ("n_adult", "n_child", "params", "match"),
    [
        (60, 29, WarpParams(), "trim the adult clip"),
        (31, 30, WarpParams(deletions=False), "allow deletions"),
        (20, 61, WarpParams(max_repeats=2), "raise max_repeats"),
    ],
)
def test_impossible_lengths_raise(n_adult, n_child, params, match):
    with pytest.raises(AlignmentError, match=match):
        imw(smooth_signal(n_adult, 2, 16), smooth_signal(n_child, 2, 17), params)


def test_mismatched_channels_raise():
    with pytest.raises(AlignmentError, match="3 channels and the child clip 2"):
        imw(np.ones((5, 3)), np.ones((5, 2)))


@pytest.mark.parametrize(
    ("settings", "match"),
    [
        ({"scale_smoothness": 0.0}, "scale_smoothness must be"),
        ({"offset_smoothness": -1.0}, "offset_smoothness must be"),
        ({"max_repeats": -1}, "max_repeats must be"),
        ({"band": 0}, "band must be"),
        ({"max_iter": 0}, "max_iter must be"),
        ({"tol": float("nan")}, "tol must be"),
        ({"ridge": -1.0}, "ridge must be"),
    ],
)
def test_params_are_validated(settings, match):
    with pytest.raises(AlignmentError, match=match):
        WarpParams(**settings)


def test_for_frame_rate_keeps_the_length_in_seconds():
    assert WarpParams.for_frame_rate(30, 0.5).scale_smoothness == pytest.approx(225.0)
    assert WarpParams.for_frame_rate(120, 0.5, deletions=False).deletions is False
