"""Time warp: the row-vectorized DP against a plain enumeration of every path."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from explorer.align.dtw import frame_costs, time_warp, window
from explorer.errors import AlignmentError


def brute_force(cost, deletions=True, max_repeats=None, band=None):
    """Least-cost admissible path by enumerating every step sequence."""
    n_child, n_adult = cost.shape
    steps = (0, 1, 2) if deletions else (0, 1)
    best, best_path = np.inf, None
    for seq in itertools.product(steps, repeat=n_child - 1):
        path = np.concatenate([[0], np.cumsum(seq)])
        if path[-1] != n_adult - 1:
            continue
        if max_repeats is not None:
            run = longest = 0
            for s in seq:
                run = run + 1 if s == 0 else 0
                longest = max(longest, run)
            if longest > max_repeats:
                continue
        if band is not None:
            centre = np.arange(n_child) * (n_adult - 1) / (n_child - 1)
            if np.any(np.abs(path - centre) > band + 1e-9):
                continue
        total = cost[np.arange(n_child), path].sum()
        if total < best:
            best, best_path = total, path
    return best, best_path


CASES = [
    (6, 6, {}),
    (7, 5, {}),
    (5, 9, {}),
    (7, 4, {"deletions": False}),
    (7, 7, {"deletions": False}),
    (8, 5, {"max_repeats": 1}),
    (8, 6, {"max_repeats": 2}),
    (7, 7, {"max_repeats": 0}),
    (8, 8, {"band": 1}),
    (8, 6, {"band": 2}),
    (7, 10, {"band": 2, "max_repeats": 1}),
    (8, 5, {"band": 2, "deletions": False, "max_repeats": 2}),
]


@pytest.mark.parametrize(("n_child", "n_adult", "rules"), CASES)
def test_time_warp_equals_brute_force(n_child, n_adult, rules):
    rng = np.random.default_rng(n_child * 100 + n_adult)
    for _ in range(5):
        cost = rng.random((n_child, n_adult))
        expected_cost, expected_path = brute_force(cost, **rules)
        result = time_warp(cost, **rules)
        assert result.cost == pytest.approx(expected_cost, rel=1e-12)
        np.testing.assert_array_equal(result.path, expected_path)


def test_frame_costs_are_squared_distances():
    rng = np.random.default_rng(1)
    u, v = rng.normal(size=(6, 3)), rng.normal(size=(4, 3))
    expected = ((v[:, None, :] - u[None, :, :]) ** 2).sum(axis=2)
    np.testing.assert_allclose(frame_costs(u, v), expected, rtol=1e-12, atol=1e-12)


def test_no_step_of_two_without_deletions():
    rng = np.random.default_rng(2)
    cost = rng.random((60, 50))
    cost[:, 1::2] += 5.0  # odd adult frames are expensive: deletions would skip them
    assert 2 in np.diff(time_warp(cost).path)
    steps = np.diff(time_warp(cost, deletions=False).path)
    assert set(np.unique(steps)) <= {0, 1}


def test_repetition_limit_holds():
    rng = np.random.default_rng(3)
    cost = rng.random((100, 60))
    cost[:, 10] -= 0.9  # frame 10 is cheap: an unlimited warp dwells on it
    free = np.diff(time_warp(cost).path)
    assert _longest_run_of_zeros(free) > 3
    for k in (1, 2, 3):
        path = time_warp(cost, max_repeats=k).path
        assert _longest_run_of_zeros(np.diff(path)) <= k
        assert path[0] == 0 and path[-1] == 59


def _longest_run_of_zeros(steps):
    run = longest = 0
    for s in steps:
        run = run + 1 if s == 0 else 0
        longest = max(longest, run)
    return longest


def test_band_keeps_path_near_diagonal():
    rng = np.random.default_rng(4)
    cost = rng.random((100, 120))
    path = time_warp(cost, band=5).path
    centre = np.arange(100) * 119 / 99
    assert np.abs(path - centre).max() <= 5


def test_window_covers_band_exactly():
    win = window(50, 80, band=3)
    cols = win.lo[:, None] + np.arange(win.width)
    centre = np.arange(50) * 79 / 49
    np.testing.assert_array_equal(win.valid, np.abs(cols - centre[:, None]) <= 3 + 1e-9)
    assert win.lo[0] == 0 and win.lo[-1] + win.width == 80


@pytest.mark.parametrize(
    ("shape", "rules", "match"),
    [
        ((1, 5), {}, "child clip has 1 frame"),
        ((5, 1), {}, "adult clip has 1 frame"),
        ((4, 8), {}, "trim the adult clip"),
        ((5, 6), {"deletions": False}, "allow deletions"),
        ((13, 4), {"max_repeats": 2}, "raise max_repeats"),
    ],
)
def test_impossible_lengths_raise(shape, rules, match):
    with pytest.raises(AlignmentError, match=match):
        time_warp(np.ones(shape), **rules)


def test_lengths_at_the_limit_work():
    assert np.all(np.diff(time_warp(np.ones((4, 7))).path) == 2)
    assert np.all(np.diff(time_warp(np.ones((12, 4)), max_repeats=2).path) <= 1)


def test_non_finite_cost_names_the_cell():
    cost = np.ones((5, 5))
    cost[2, 3] = np.nan
    with pytest.raises(AlignmentError, match="child frame 2 against adult frame 3"):
        time_warp(cost)
