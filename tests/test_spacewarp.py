"""Space warp: banded normal equations against a dense solve, planted scale and offset."""

from __future__ import annotations

import numpy as np
import pytest

from explorer.align.spacewarp import apply_warp, space_warp, warp_energy
from explorer.errors import AlignmentError


def dense_solution(u, v, path, s_a, s_b, ridge=0.0):
    """a, b of one channel from the dense normal equations of Hsu's energy."""
    n_adult, n_child = u.shape[0], v.shape[0]
    W = np.zeros((n_child, n_adult))
    W[np.arange(n_child), path] = 1.0
    U = np.diag(u)
    D = np.diff(np.eye(n_adult), axis=0)
    F, G = np.sqrt(s_a) * D, np.sqrt(s_b) * D
    top = np.hstack([U @ W.T @ W @ U + F.T @ F, U @ W.T @ W])
    bottom = np.hstack([W.T @ W @ U, W.T @ W + G.T @ G])
    M = np.vstack([top, bottom]) + ridge * np.eye(2 * n_adult)
    rhs = np.concatenate([U @ W.T @ v + ridge, W.T @ v])
    x = np.linalg.solve(M, rhs)
    return x[:n_adult], x[n_adult:]


PATH = np.array([0, 0, 1, 3, 4, 4, 4, 5, 7, 8, 9, 9, 11, 12, 13, 13, 14])  # repeats and deletions


def test_banded_solve_equals_dense_solve():
    rng = np.random.default_rng(0)
    u = rng.normal(size=(15, 3))
    v = rng.normal(size=(PATH.size, 3))
    for ridge in (0.0, 0.1):
        sw = space_warp(u, v, PATH, scale_smoothness=2.0, offset_smoothness=0.5, ridge=ridge)
        for c in range(3):
            a, b = dense_solution(u[:, c], v[:, c], PATH, 2.0, 0.5, ridge)
            np.testing.assert_allclose(sw.scale[:, c], a, rtol=1e-9, atol=1e-9 * np.abs(a).max())
            np.testing.assert_allclose(sw.offset[:, c], b, rtol=1e-9, atol=1e-9 * np.abs(b).max())


def test_per_channel_paths_equal_separate_solves():
    rng = np.random.default_rng(1)
    u = rng.normal(size=(15, 2))
    v = rng.normal(size=(PATH.size, 2))
    other = np.minimum(np.arange(PATH.size), 14)
    both = space_warp(u, v, np.stack([PATH, other]), scale_smoothness=3.0, offset_smoothness=3.0)
    for c, path in enumerate((PATH, other)):
        a, b = dense_solution(u[:, c], v[:, c], path, 3.0, 3.0)
        np.testing.assert_allclose(both.scale[:, c], a, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(both.offset[:, c], b, rtol=1e-9, atol=1e-12)


def test_solution_minimizes_the_energy():
    rng = np.random.default_rng(2)
    u = rng.normal(size=(15, 2))
    v = rng.normal(size=(PATH.size, 2))
    weights = {"scale_smoothness": 1.5, "offset_smoothness": 4.0}
    sw = space_warp(u, v, PATH, **weights)
    best = warp_energy(u, v, PATH, sw.scale, sw.offset, **weights)
    for _ in range(10):
        da, db = 1e-3 * rng.normal(size=(2, 15, 2))
        moved = warp_energy(u, v, PATH, sw.scale + da, sw.offset + db, **weights)
        assert np.all(moved > best)


def test_recovers_planted_smooth_scale_and_offset():
    n_adult = 400
    t = np.linspace(0.0, 1.0, n_adult)
    u = np.stack([np.sin(2 * np.pi * 7 * t), np.cos(2 * np.pi * 5 * t + 0.3)], axis=1)
    a_true = np.stack([1.5 + 0.4 * np.sin(2 * np.pi * t), 0.8 + 0.2 * t], axis=1)
    b_true = np.stack([0.3 * np.cos(2 * np.pi * t), -0.5 + 0.5 * t**2], axis=1)
    steps = np.tile([1, 0, 1, 2, 1], 100)[: n_adult - 1]
    path = np.concatenate([[0], np.cumsum(steps)])
    path = path[path < n_adult - 1]
    path = np.concatenate([path, [n_adult - 1]])
    v = a_true[path] * u[path] + b_true[path]
    sw = space_warp(u, v, path, scale_smoothness=1.0, offset_smoothness=1.0)
    # Every (a + d, b - d u) fits v exactly; the solve picks the smoothest, which is
    # close to (not equal to) the planted pair: errors stay well below the planted
    # variation of a (0.8) and b (0.6).
    inner = slice(10, -10)  # the ends have one-sided smoothing
    assert np.abs(sw.scale - a_true)[inner].max() < 0.06
    assert np.abs(sw.offset - b_true)[inner].max() < 0.06
    assert np.abs(apply_warp(u, path, sw.scale, sw.offset) - v).max() < 0.02
    deleted = np.setdiff1d(np.arange(n_adult), path)
    assert deleted.size > 50  # deleted frames got their values from smoothness alone
    assert np.abs(sw.scale - a_true)[deleted[(deleted > 10) & (deleted < n_adult - 10)]].max() < 0.06


def test_exact_fit_when_the_child_is_a_scaled_copy():
    u = np.linspace(-1.0, 1.0, 30)[:, None] ** 3
    v = 2.0 * u - 0.5
    sw = space_warp(u, v, np.arange(30), scale_smoothness=1.0, offset_smoothness=1.0)
    np.testing.assert_allclose(sw.scale, 2.0, atol=1e-9)
    np.testing.assert_allclose(sw.offset, -0.5, atol=1e-9)


def test_constant_channel_raises_and_ridge_resolves_it():
    u = np.stack([np.linspace(0, 1, 15), np.full(15, 0.7)], axis=1)
    v = np.ones((PATH.size, 2))
    names = ["knee.x", "knee.y"]
    with pytest.raises(AlignmentError, match="channel knee.y .*constant.*ridge"):
        space_warp(u, v, PATH, scale_smoothness=1.0, offset_smoothness=1.0, channel_names=names)
    sw = space_warp(u, v, PATH, scale_smoothness=1.0, offset_smoothness=1.0, ridge=1e-3)
    assert np.all(np.isfinite(sw.scale)) and np.all(np.isfinite(sw.offset))
    np.testing.assert_allclose(apply_warp(u, PATH, sw.scale, sw.offset)[:, 1], 1.0, atol=1e-2)


def test_constant_only_on_used_frames_raises():
    u = np.full((15, 1), 2.0)
    u[2, 0] = 5.0  # frame 2 is deleted by PATH, so the used frames are constant
    with pytest.raises(AlignmentError, match="channel 0 .*constant over the frames the warp uses"):
        space_warp(u, np.ones((PATH.size, 1)), PATH, scale_smoothness=1.0, offset_smoothness=1.0)


def test_bad_weights_raise():
    with pytest.raises(AlignmentError, match="must be > 0"):
        space_warp(np.ones((3, 1)), np.ones((3, 1)), np.arange(3), scale_smoothness=0, offset_smoothness=1)


def test_inputs_are_not_modified():
    rng = np.random.default_rng(3)
    u, v = rng.normal(size=(15, 2)), rng.normal(size=(PATH.size, 2))
    u0, v0, p0 = u.copy(), v.copy(), PATH.copy()
    space_warp(u, v, PATH, scale_smoothness=1.0, offset_smoothness=1.0)
    np.testing.assert_array_equal(u, u0)
    np.testing.assert_array_equal(v, v0)
    np.testing.assert_array_equal(PATH, p0)
