"""The anchor of the DTW benchmark: the textbook time-warp recursion, compiled with numba.

Not part of the package: the simplest compiled dynamic program with the package's step
pattern and tie preference, against which ``bench_align_scale.py`` measures the kernel of
:mod:`explorer.align.dp_numba`. A dense cost matrix (T', T), C order, child frame ``i``
against adult frame ``j``; a full matrix ``D`` of accumulated costs, one int8 step per
cell and a back-tracking pass, written the obvious way:

``D[i, j] = cost[i, j] + min(D[i-1, j-1], D[i-1, j], D[i-1, j-2])`` (steps 1, 0 and 2,
the first of equal minima in that order; step 2 only with ``deletions``),
``D[0, 0] = cost[0, 0]`` and inf elsewhere on the first row. With ``max_repeats = k`` a
cell has k + 1 states (repetitions so far), ``D[i, j, 0]`` from the best state of frames
``j - 1`` (or ``j - 2``) and ``D[i, j, r] = cost[i, j] + D[i-1, j, r-1]``.

:func:`plain_free_rows` is the same loop with two rolling rows instead of the full ``D``
(the step matrix stays): the recursion without writing T' T accumulated costs.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["plain_free", "plain_free_rows", "plain_limited"]


@numba.njit(cache=True, inline="always")
def _backtrack(step):  # pragma: no cover - compiled
    """The adult frame of every child frame, from the last cell back along the steps taken."""
    n, m = step.shape
    path = np.empty(n, dtype=np.intp)
    j = m - 1
    path[n - 1] = j
    for i in range(n - 1, 0, -1):
        j -= step[i, j]
        path[i - 1] = j
    return path


@numba.njit(cache=True)
def plain_free(cost, deletions):  # pragma: no cover - compiled
    """Total cost and path (adult frame of every child frame) of the free recursion."""
    n, m = cost.shape
    acc = np.empty((n, m))
    step = np.empty((n, m), dtype=np.int8)
    acc[0, :] = np.inf
    acc[0, 0] = cost[0, 0]
    for i in range(1, n):
        for j in range(m):
            best = acc[i - 1, j - 1] if j >= 1 else np.inf
            s = 1
            if acc[i - 1, j] < best:
                best = acc[i - 1, j]
                s = 0
            if deletions and j >= 2 and acc[i - 1, j - 2] < best:
                best = acc[i - 1, j - 2]
                s = 2
            acc[i, j] = cost[i, j] + best
            step[i, j] = s
    return acc[n - 1, m - 1], _backtrack(step)


@numba.njit(cache=True)
def plain_free_rows(cost, deletions):  # pragma: no cover - compiled
    """:func:`plain_free` with two rows of accumulated costs (``prev``, ``cur``)."""
    n, m = cost.shape
    prev = np.full(m, np.inf)
    cur = np.empty(m)
    step = np.empty((n, m), dtype=np.int8)
    prev[0] = cost[0, 0]
    for i in range(1, n):
        for j in range(m):
            best = prev[j - 1] if j >= 1 else np.inf
            s = 1
            if prev[j] < best:
                best = prev[j]
                s = 0
            if deletions and j >= 2 and prev[j - 2] < best:
                best = prev[j - 2]
                s = 2
            cur[j] = cost[i, j] + best
            step[i, j] = s
        prev, cur = cur, prev
    return prev[m - 1], _backtrack(step)


@numba.njit(cache=True)
def plain_limited(cost, deletions, k):  # pragma: no cover - compiled
    """Total cost and path of the recursion with at most ``k`` consecutive repetitions."""
    n, m = cost.shape
    acc = np.empty((n, m, k + 1))
    step = np.empty((n, m), dtype=np.int8)  # step into state 0
    state = np.empty((n, m), dtype=np.int16)  # the state it comes from
    acc[0] = np.inf
    acc[0, 0, 0] = cost[0, 0]
    for i in range(1, n):
        for j in range(m):
            best, s, r_best = np.inf, 1, 0
            if j >= 1:
                for r in range(k + 1):
                    if acc[i - 1, j - 1, r] < best or r == 0:
                        best, r_best = acc[i - 1, j - 1, r], r
            if deletions and j >= 2:
                m0, r0 = acc[i - 1, j - 2, 0], 0
                for r in range(1, k + 1):
                    if acc[i - 1, j - 2, r] < m0:
                        m0, r0 = acc[i - 1, j - 2, r], r
                if m0 < best:
                    best, s, r_best = m0, 2, r0
            acc[i, j, 0] = cost[i, j] + best
            step[i, j] = s
            state[i, j] = r_best
            for r in range(1, k + 1):
                acc[i, j, r] = cost[i, j] + acc[i - 1, j, r - 1]
    r = 0
    total = acc[n - 1, m - 1, 0]
    for q in range(1, k + 1):
        if acc[n - 1, m - 1, q] < total:
            total, r = acc[n - 1, m - 1, q], q
    path = np.empty(n, dtype=np.intp)
    j = m - 1
    path[n - 1] = j
    for i in range(n - 1, 0, -1):
        if r == 0:
            s = step[i, j]
            r = state[i, j]
        else:
            s = 0
            r -= 1
        j -= s
        path[i - 1] = j
    return total, path
