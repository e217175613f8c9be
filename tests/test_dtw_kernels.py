"""The compiled (numba) and numpy DP kernels: same paths and bit-identical costs; the
fallback when numba is missing; the kernel choice."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from explorer.align import dtw
from explorer.align.dtw import frame_costs, time_warp, warp_paths, window
from explorer.errors import AlignmentError

numba = pytest.importorskip("numba", reason="numba not installed: the compiled kernel is not tested")

RULES = [
    {},
    {"deletions": False},
    {"max_repeats": 0},
    {"max_repeats": 1},
    {"max_repeats": 3, "deletions": False},
    {"max_repeats": 4},
]


def _windowed(cost, band):
    win = window(cost.shape[0], cost.shape[1], band)
    if band is None:
        return cost, win
    cols = win.lo[:, None] + np.arange(win.width)
    return np.where(win.valid, np.take_along_axis(cost, cols, axis=1), np.inf), win


@pytest.mark.parametrize("rules", RULES)
@pytest.mark.parametrize("band", [None, 3, 12])
def test_kernels_agree_on_random_batches(rules, band):
    rng = np.random.default_rng(7 + (band or 0))
    for _ in range(6):
        n_adult = int(rng.integers(20, 90))
        n_child = int(rng.integers(max(n_adult // 2 + 1, 4), 2 * n_adult))
        if rules.get("deletions") is False:
            n_child = max(n_child, n_adult)
        k = rules.get("max_repeats")
        if k is not None and n_child > (k + 1) * n_adult:
            n_child = (k + 1) * n_adult
        # integer costs: many exact ties, where the tie-breaking rules must agree
        batch = [rng.integers(0, 4, size=(n_child, n_adult)).astype(float) for _ in range(3)]
        batch.append(frame_costs(rng.normal(size=(n_adult, 2)), rng.normal(size=(n_child, 2))))
        tables, win = zip(*(_windowed(c, band) for c in batch))
        costs = np.stack(tables)
        try:
            expected = warp_paths(costs, win[0].lo, n_adult, kernel="numpy", **rules)
        except AlignmentError:
            with pytest.raises(AlignmentError, match="band"):
                warp_paths(costs, win[0].lo, n_adult, kernel="numba", **rules)
            continue
        paths, totals = warp_paths(costs, win[0].lo, n_adult, kernel="numba", **rules)
        np.testing.assert_array_equal(paths, expected[0])
        np.testing.assert_array_equal(totals, expected[1])  # bit for bit
        one = time_warp(batch[-1], band=band, kernel="numba", **rules)
        np.testing.assert_array_equal(one.path, expected[0][-1])
        assert one.cost == expected[1][-1]


def test_kernels_agree_on_a_long_pair():
    rng = np.random.default_rng(11)
    u, v = rng.normal(size=(1200, 3)), rng.normal(size=(1300, 3))
    cost = frame_costs(u, v)
    for rules in ({}, {"max_repeats": 2}, {"band": 80}):
        fast, slow = time_warp(cost, kernel="numba", **rules), time_warp(cost, kernel="numpy", **rules)
        np.testing.assert_array_equal(fast.path, slow.path)
        assert fast.cost == slow.cost


FRESH = """
import sys
from explorer.align import dtw
small = dtw._kernel_module("auto", dtw.SMALL_PROBLEM - 1).__name__
print(small, "numba" in sys.modules)
print(dtw._kernel_module("auto", dtw.SMALL_PROBLEM).__name__, "numba" in sys.modules)
print(dtw._kernel_module("auto", 10).__name__)
"""


def test_auto_kernel_keeps_small_problems_of_a_fresh_process_on_numpy(monkeypatch):
    env = {k: v for k, v in os.environ.items() if k != dtw.KERNEL_ENV}
    done = subprocess.run([sys.executable, "-c", FRESH], capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 0, done.stderr[-1000:]
    assert done.stdout.split() == [
        "explorer.align.dp_numpy", "False",  # a short run never imports numba
        "explorer.align.dp_numba", "True",
        "explorer.align.dp_numba",  # once numba is loaded, small problems use it too
    ]  # fmt: skip
    monkeypatch.setenv(dtw.KERNEL_ENV, "numpy")
    assert dtw._kernel_module(None, 10**9).__name__.endswith("dp_numpy")
    monkeypatch.setenv(dtw.KERNEL_ENV, "cuda")
    with pytest.raises(AlignmentError, match="kernel must be one of 'auto', 'numba', 'numpy'; got 'cuda'"):
        time_warp(np.ones((5, 5)))


def test_without_numba_the_numpy_kernel_gives_the_same_result(monkeypatch):
    rng = np.random.default_rng(3)
    cost = frame_costs(rng.normal(size=(40, 2)), rng.normal(size=(45, 2)))
    compiled = time_warp(cost, kernel="numba", max_repeats=2)
    monkeypatch.setitem(sys.modules, "numba", None)  # import numba now raises ImportError
    monkeypatch.delitem(sys.modules, "explorer.align.dp_numba")
    monkeypatch.setattr(dtw, "_numba_failed", [])  # restored after the test
    assert not dtw.numba_available()
    assert dtw._numba_failed == [True]  # remembered: the next call does not search again
    monkeypatch.delitem(sys.modules, "numba")  # even where numba could import now
    assert not dtw.numba_available()
    assert dtw._kernel_module("auto", 10**9).__name__.endswith("dp_numpy")
    assert not dtw.use_numba("auto", 10**9)
    fallback = time_warp(cost, max_repeats=2, kernel="auto")
    np.testing.assert_array_equal(fallback.path, compiled.path)
    assert fallback.cost == compiled.cost
    with pytest.raises(AlignmentError, match=r"needs numba: pip install 'explorer\[fast\]'"):
        time_warp(cost, kernel="numba")


@pytest.mark.parametrize("rules", [{}, {"deletions": False}, {"max_repeats": 2}])
def test_kernels_agree_with_window_starts_that_jump_back_and_forth(rules):
    """The compiled kernels reset only the stale part of a row buffer: a prefix of the old
    window when the starts grow, a suffix when they fall, all of it for disjoint windows."""
    from explorer.align import dp_numba, dp_numpy

    rng = np.random.default_rng(5)
    n_child, n_adult, width = 40, 30, 9
    centre = np.arange(n_child) * (n_adult - 1) / (n_child - 1) - width // 2
    for trial in range(8):
        jitter = rng.integers(-3, 4, size=n_child) if trial < 6 else 12 * (np.arange(n_child) % 2)
        lo = np.clip(np.round(centre).astype(np.intp) + jitter, 0, n_adult - width)
        lo[0], lo[-1] = 0, n_adult - width
        assert (np.diff(lo) < 0).any()
        costs = rng.integers(0, 3, size=(2, n_child, width)).astype(float)
        k = rules.get("max_repeats")
        deletions = rules.get("deletions", True)
        if k is None:
            expected = dp_numpy.dp_free(costs, lo, n_adult, deletions)
            got = dp_numba.dp_free(costs, lo, n_adult, deletions)
        else:
            expected = dp_numpy.dp_limited(costs, lo, n_adult, deletions, k)
            got = dp_numba.dp_limited(costs, lo, n_adult, deletions, k)
        np.testing.assert_array_equal(got[1], expected[1])
        finite = np.isfinite(expected[1])
        np.testing.assert_array_equal(got[0][finite], expected[0][finite])
