"""The time-warp dynamic program compiled with numba (optional dependency).

The same recursion, comparisons and additions as :mod:`explorer.align.dp_numpy`, so
the same paths and the same (bit-identical) costs, one problem at a time with the
back pointers of that problem only: a step code of 1 byte per cell (2 for the step,
1 for the repetition state with ``max_repeats``). Importing this module imports
numba; :mod:`explorer.align.dtw` does that only when the compiled kernel is used.
Compiled functions are cached on disk (``cache=True``), so only the first run after
an install compiles (see benchmarks/README.md for the times).

The two padded row buffers hold inf outside the window last written to them: after each
row only the part of a window that the next window written to the same buffer does not
cover is reset (nothing without a band).
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["dp_free", "dp_limited", "relax_row"]


@numba.njit(cache=True, nogil=True, inline="always")
def relax_row(near, row, out, back, n, deletions):  # pragma: no cover - compiled
    """One child frame of the free recursion: ``out[k] = row[k] + min`` of the previous row's
    ``near[k + 1]`` (step 1: a new adult frame), ``near[k + 2]`` (0: a repetition) and, with
    ``deletions``, ``near[k]`` (2: an adult frame skipped), in that order of preference; the
    step taken goes to ``back[k]``. The loop body is written as selects, without branches."""
    if deletions:
        for k in range(n):
            diag = near[k + 1]
            rep = near[k + 2]
            skip = near[k]
            repeated = rep < diag
            best = rep if repeated else diag
            skipped = skip < best
            best = skip if skipped else best
            out[k] = row[k] + best
            back[k] = 2 if skipped else (0 if repeated else 1)
    else:
        for k in range(n):
            diag = near[k + 1]
            rep = near[k + 2]
            repeated = rep < diag
            best = rep if repeated else diag
            out[k] = row[k] + best
            back[k] = 0 if repeated else 1


@numba.njit(cache=True, nogil=True, inline="always")
def _reset_stale(old, lo, i, width):  # pragma: no cover - compiled
    """Reset to inf the cells of row ``i - 1``'s window (in buffer ``old``, adult frame p at
    index p + 2) that row ``i + 1``'s window, written into the same buffer next, does not
    cover: a prefix for non-decreasing window starts (nothing without a band), a suffix
    otherwise; nothing after the last row (the buffer is not read again)."""
    start, end = lo[i - 1], lo[i - 1] + width
    if i + 1 < lo.shape[0]:
        keep, keep_end = lo[i + 1], lo[i + 1] + width
    else:
        keep, keep_end = start, end
    stop = min(keep, end)
    if stop > start:  # tested first: an empty slice assignment costs more than the branch
        old[start + 2 : stop + 2] = np.inf
    resume = max(keep_end, start)
    if end > resume:
        old[resume + 2 : end + 2] = np.inf


@numba.njit(cache=True, nogil=True)
def _free(costs, lo, n_adult, deletions, paths, totals):  # pragma: no cover - compiled
    n_groups, n_child, width = costs.shape
    even = np.empty(n_adult + 2)  # padded rows: adult frame p at index p + 2
    odd = np.empty(n_adult + 2)
    step = np.empty((n_child, width), dtype=np.int8)
    for g in range(n_groups):
        even[:] = np.inf
        odd[:] = np.inf
        even[2] = costs[g, 0, 0]
        for i in range(1, n_child):
            old, new = (even, odd) if i % 2 == 1 else (odd, even)
            l = lo[i]
            near = old[l : l + width + 2]  # adult frames l - 2 .. l + width - 1
            out = new[l + 2 : l + 2 + width]
            row = costs[g, i]
            back = step[i]
            relax_row(near, row, out, back, width, deletions)
            _reset_stale(old, lo, i, width)
        last = even if (n_child - 1) % 2 == 0 else odd
        total = last[n_adult + 1]
        totals[g] = total
        p = n_adult - 1
        paths[g, n_child - 1] = p
        if total < np.inf:
            for i in range(n_child - 1, 0, -1):
                p -= step[i, p - lo[i]]
                paths[g, i - 1] = p


@numba.njit(cache=True, nogil=True)
def _limited(costs, lo, n_adult, deletions, k_max, paths, totals):  # pragma: no cover - compiled
    n_groups, n_child, width = costs.shape
    n_states = k_max + 1
    even = np.empty((n_adult + 2, n_states))  # padded rows of states (repetitions so far)
    odd = np.empty((n_adult + 2, n_states))
    back_step = np.empty((n_child, width), dtype=np.int8)
    back_r = np.empty((n_child, width), dtype=np.int16)
    for g in range(n_groups):
        even[:] = np.inf
        odd[:] = np.inf
        even[2, 0] = costs[g, 0, 0]
        for i in range(1, n_child):
            old, new = (even, odd) if i % 2 == 1 else (odd, even)
            l = lo[i]
            near = old[l : l + width + 2]  # adult frames l - 2 .. l + width - 1
            out = new[l + 2 : l + 2 + width]
            row = costs[g, i]
            steps = back_step[i]
            states = back_r[i]
            # best state (first minimum) of frames p - 2 (m0, a0) and p - 1 (m1, a1)
            m0, a0 = near[0, 0], 0
            for r in range(1, n_states):
                if near[0, r] < m0:
                    m0, a0 = near[0, r], r
            m1, a1 = near[1, 0], 0
            for r in range(1, n_states):
                if near[1, r] < m1:
                    m1, a1 = near[1, r], r
            for k in range(width):
                here = near[k + 2]  # frame p itself in the previous row
                c = row[k]
                best, s, state = m1, 1, a1
                if deletions and m0 < best:
                    best, s, state = m0, 2, a0
                steps[k] = s
                states[k] = state
                cell = out[k]
                cell[0] = c + best
                m2, a2 = here[0], 0
                for r in range(1, n_states):
                    cell[r] = c + here[r - 1]
                    if here[r] < m2:
                        m2, a2 = here[r], r
                m0, a0, m1, a1 = m1, a1, m2, a2
            _reset_stale(old, lo, i, width)
        last = even if (n_child - 1) % 2 == 0 else odd
        total = last[n_adult + 1, 0]
        r = 0
        for s in range(1, n_states):
            if last[n_adult + 1, s] < total:
                total = last[n_adult + 1, s]
                r = s
        totals[g] = total
        p = n_adult - 1
        paths[g, n_child - 1] = p
        if total < np.inf:
            for i in range(n_child - 1, 0, -1):
                cell_index = p - lo[i]
                if r == 0:
                    step = back_step[i, cell_index]
                    r = back_r[i, cell_index]
                else:
                    step = 0
                    r -= 1
                p -= step
                paths[g, i - 1] = p


def dp_free(
    costs: np.ndarray, lo: np.ndarray, n_adult: int, deletions: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Compiled :func:`explorer.align.dp_numpy.dp_free` (same arguments and results)."""
    costs = np.ascontiguousarray(costs, dtype=np.float64)
    paths = np.empty((costs.shape[0], costs.shape[1]), dtype=np.intp)
    totals = np.empty(costs.shape[0])
    _free(costs, np.ascontiguousarray(lo, dtype=np.intp), int(n_adult), bool(deletions), paths, totals)
    return paths, totals


def dp_limited(
    costs: np.ndarray, lo: np.ndarray, n_adult: int, deletions: bool, k: int
) -> tuple[np.ndarray, np.ndarray]:
    """Compiled :func:`explorer.align.dp_numpy.dp_limited` (same arguments and results)."""
    costs = np.ascontiguousarray(costs, dtype=np.float64)
    paths = np.empty((costs.shape[0], costs.shape[1]), dtype=np.intp)
    totals = np.empty(costs.shape[0])
    _limited(
        costs, np.ascontiguousarray(lo, dtype=np.intp), int(n_adult), bool(deletions), int(k), paths, totals
    )
    return paths, totals
