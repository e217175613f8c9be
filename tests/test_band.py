"""Alignment in memory linear in the clip length: the automatic band, batching to the
memory budget, banded against full alignment on planted warps, a 20,000-frame pair
under an address-space cap."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from explorer.align.band import (
    MEMORY_ENV,
    bytes_per_cell,
    memory_budget,
    plan_warp,
)
from explorer.align.costs import GroupCosts
from explorer.align.dtw import frame_costs, time_warp, window
from explorer.align.imw import WarpParams, imw, imw_groups
from explorer.errors import AlignmentError


def planted_pair(n_child, n_channels, seed, cycles=3.0):
    """Adult channels and a child made from them by a planted path, scale and offset."""
    rng = np.random.default_rng(seed)
    steps = []
    while len(steps) < n_child - 1:
        steps += {0: [1, 0, 1, 0, 1], 1: [1] * 6, 2: [2, 1, 2, 2, 1]}[int(rng.integers(3))]
    path = np.concatenate([[0], np.cumsum(steps[: n_child - 1])])
    n_adult = int(path[-1]) + 1
    t = np.linspace(0.0, 1.0, n_adult)[:, None]
    freq = rng.uniform(cycles, 3 * cycles, size=(3, n_channels))
    phase = rng.uniform(0, 2 * np.pi, size=(3, n_channels))
    u = sum(np.sin(2 * np.pi * freq[k] * t + phase[k]) / (k + 1) for k in range(3))
    return u, 1.3 * u[path] + 0.4, path


def test_plan_keeps_the_full_matrix_where_it_fits():
    plan = plan_warp(327, 230, 28)
    assert plan.band is None and plan.width == 230 and plan.chunk == 28 and not plan.automatic
    plan = plan_warp(3000, 3000, 28)  # 28 full matrices do not fit 512 MiB: batches do
    assert plan.band is None and 1 < plan.chunk < 28
    assert plan.batch_bytes <= plan.budget


@pytest.mark.parametrize(
    ("n", "band"),
    # 512 MiB at 10 bytes a cell: the drift (5 % of n) where one band fits, else the widest
    # that does, (536870912 // (10 n) - 1) // 2
    [(8_000, 400), (20_000, 1_000), (50_000, 536), (200_000, 133)],
)
def test_plan_band_is_within_budget_and_linear(n, band, monkeypatch):
    monkeypatch.delenv(MEMORY_ENV, raising=False)
    plan = plan_warp(n, n, 28)
    assert plan.automatic and plan.band == band and plan.width == 2 * band + 1
    assert bytes_per_cell(None) == 10
    assert plan.batch_bytes == plan.chunk * n * plan.width * 10 <= plan.budget


def test_memory_budget_from_environment(monkeypatch):
    monkeypatch.setenv(MEMORY_ENV, "64")
    assert memory_budget() == 64 * 2**20
    assert plan_warp(3000, 3000, 1).automatic  # 90 MB > 64 MiB
    monkeypatch.setenv(MEMORY_ENV, "lots")
    with pytest.raises(AlignmentError, match="EXPLORER_ALIGN_MEMORY_MB must be a number"):
        memory_budget()


def test_banded_costs_equal_the_full_matrix_inside_the_band():
    rng = np.random.default_rng(1)
    u, v = rng.normal(size=(300, 16)), rng.normal(size=(280, 16))
    members = [np.arange(3), np.arange(3, 6), np.arange(6, 16)]  # direct and blocked-product paths
    win = window(280, 300, 25)
    banded = GroupCosts(v, members, win, 3, banded=True).compute(u, [0, 1, 2])
    full = GroupCosts(v, members, window(280, 300), 3, banded=False).compute(u, [0, 1, 2])
    cols = np.broadcast_to(win.lo[:, None] + np.arange(win.width), banded.shape)
    inside = np.broadcast_to(win.valid, banded.shape)
    np.testing.assert_allclose(banded[inside], np.take_along_axis(full, cols, axis=2)[inside], atol=1e-12)
    assert np.isinf(banded[~inside]).all()
    for g, cols_g in enumerate(members):  # and the full matrix is the squared distance
        d = ((v[:, None, cols_g] - u[None, :, cols_g]) ** 2).sum(axis=2)
        np.testing.assert_allclose(full[g], d, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1])
def test_banded_and_full_alignment_agree_on_a_planted_warp(seed):
    u, v, path = planted_pair(400, 3, seed)
    params = {"scale_smoothness": 1e4, "offset_smoothness": 1e4}
    full = imw(u, v, WarpParams(band=None, **params))
    assert full.band is None
    assert (np.abs(full.path - path) <= 1).mean() >= 0.95
    diagonal = np.arange(v.shape[0]) * (u.shape[0] - 1) / (v.shape[0] - 1)
    first = time_warp(frame_costs(u, v)).path  # the first round's path (a = 1, b = 0)
    band = int(max(np.abs(p - diagonal).max() for p in (first, full.path))) + 3  # contains the paths
    banded = imw(u, v, WarpParams(band=band, **params))
    assert banded.band == band
    np.testing.assert_array_equal(banded.path, full.path)
    np.testing.assert_allclose(banded.scale, full.scale, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(
        banded.cost_history, full.cost_history, rtol=1e-9, atol=1e-9 * full.cost_history[0]
    )
    # an automatic band (a budget below the full matrix) finds the same warp
    small = 400 * u.shape[0] * bytes_per_cell(None) // 2
    auto = imw(u, v, WarpParams(memory_budget=small, drift=0.25, **params))
    assert auto.band is not None and auto.band >= band
    np.testing.assert_array_equal(auto.path, full.path)


def test_batches_that_fit_the_budget_give_the_same_warps():
    u, v, _ = planted_pair(200, 12, 3)
    groups = [[0, 1, 2], [3, 4, 5], [6, 7, 8], [9, 10], [11, 0, 4]]
    one_batch = imw_groups(u, v, groups, WarpParams(band=None))
    per_group = v.shape[0] * u.shape[0] * bytes_per_cell(None)
    assert plan_warp(v.shape[0], u.shape[0], 5, band=None, budget=per_group).chunk == 1
    batched = imw_groups(u, v, groups, WarpParams(band=None, memory_budget=per_group))
    for a, b in zip(one_batch, batched):
        np.testing.assert_array_equal(a.path, b.path)
        np.testing.assert_array_equal(a.cost_history, b.cost_history)
    with_repeats = WarpParams(band=20, max_repeats=2, memory_budget=per_group)
    for result in imw_groups(u, v, groups, with_repeats):
        steps = np.diff(result.path)
        run = longest = 0
        for s in steps:
            run = run + 1 if s == 0 else 0
            longest = max(longest, run)
        assert longest <= 2 and result.band == 20


def test_bad_band_settings_raise():
    for settings, match in [
        ({"band": "wide"}, "band must be None, 'auto'"),
        ({"memory_budget": 0}, "memory_budget must be"),
        ({"drift": 0.0}, "drift must be"),
        ({"drift": "5%"}, "drift must be"),
    ]:
        with pytest.raises(AlignmentError, match=match):
            WarpParams(**settings)


CAPPED = textwrap.dedent(
    """
    import json, resource, sys
    cap = int(sys.argv[1])
    resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
    import numpy as np
    sys.path.insert(0, sys.argv[2])
    from test_band import planted_pair
    from explorer.align.imw import WarpParams, imw
    u, v, path = planted_pair(20_000, 4, 5, cycles=60.0)
    result = imw(u, v, WarpParams(scale_smoothness=1e4, offset_smoothness=1e4, max_iter=8))
    print(json.dumps({
        "band": result.band,
        "n_adult": u.shape[0],
        "close": float((np.abs(result.path - path) <= 1).mean()),
        "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }))
    """
)


def test_twenty_thousand_frames_align_under_an_address_space_cap(tmp_path):
    """The full matrix of this pair alone is 3.4 GB; the process may map 1.5 GiB in all
    (numba and llvmlite included: measured 0.6 GB resident, about 1 GiB mapped)."""
    cap = int(1.5 * 2**30)
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "EXPLORER_DTW_KERNEL": "auto"}
    env.pop(MEMORY_ENV, None)
    done = subprocess.run(
        [sys.executable, "-c", CAPPED, str(cap), os.path.dirname(__file__)],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["band"] is not None  # chosen automatically
    assert 20_000 * report["n_adult"] * 8 > cap  # the full cost matrix cannot fit
    assert report["close"] >= 0.99  # the planted warp is recovered
    assert report["rss_mb"] < 1024
