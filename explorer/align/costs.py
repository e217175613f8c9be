"""Frame costs of groups of channels, in the DP's window layout, into one reused buffer.

For group g with columns c, ``cost[g, i', k] = |v[i', c] - w[lo[i'] + k, c]|^2`` where
w is the warped adult ``a u + b``. It is computed as ``(|v|^2 + |w|^2) - 2 v.w`` with
one batched matrix product per run of equal-sized groups, written into a buffer that
:class:`GroupCosts` allocates once and every IMW round reuses (``matmul(out=)`` and
in-place additions, no temporary of the matrix's size). Without a band the product is
the whole T' x T matrix (bit-identical to computing it in fresh arrays). With a band,
groups narrower than :data:`DIRECT_CHANNELS` sum the squared differences directly
(compiled, :mod:`explorer.align.costs_numba`, or numpy row blocks: the same sums);
wider groups multiply blocks of child frames against the adult frames their windows
span and gather the band from the block. Memory and time are O(T' W) either way (no
loop over diagonals or cells).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from explorer.align.dtw import Window, use_numba
from explorer.errors import AlignmentError

__all__ = ["GroupCosts", "SCRATCH_ELEMENTS", "DIRECT_CHANNELS"]

DIRECT_CHANNELS = 8
"""Banded costs of groups narrower than this are summed from the differences directly
(compiled with numba when installed, else numpy blocks; the same sums, in channel
order, either way); wider groups use blocked matrix products."""
SCRATCH_ELEMENTS = 4_000_000
"""Size (float64 elements, 32 MB) of the scratch blocks of the banded product."""
CACHE_ELEMENTS = 2**18
"""Size (float64 elements, 2 MB) of the row blocks the norms are added to in place."""


class GroupCosts:
    """Cost tables of column groups for repeated time warps.

    Parameters
    ----------
    v
        Child channels, shape (T', C).
    members
        Columns of each group.
    win
        The DP window (:func:`explorer.align.dtw.window`).
    capacity
        Most groups computed at once (the buffer holds this many tables).
    banded
        True when ``win`` is a band (cells outside it get an infinite cost); False
        for the whole matrix.

    Raises
    ------
    AlignmentError
        When the buffer cannot be allocated (the message gives its size).
    """

    def __init__(
        self, v: np.ndarray, members: Sequence[np.ndarray], win: Window, capacity: int, banded: bool
    ) -> None:
        self.v = v
        self.members = [np.asarray(m, dtype=np.intp) for m in members]
        self.win = win
        self.full = not banded
        if banded:
            valid = win.valid
            self.first = valid.argmax(axis=1)
            self.last = win.width - 1 - valid[:, ::-1].argmax(axis=1)
        n_child = v.shape[0]
        try:
            self.buffer = np.empty((capacity, n_child, win.width))
        except MemoryError:
            size = capacity * n_child * win.width * 8 / 2**30
            raise AlignmentError(
                f"not enough memory for the time warp's cost tables ({capacity} x {n_child} x {win.width} "
                f"float64 = {size:.1f} GiB); use a band (band='auto' or a half-width) or a smaller "
                "memory budget"
            ) from None

    def compute(self, warped: np.ndarray, groups: Sequence[int]) -> np.ndarray:
        """The cost tables of ``groups``, shape (len(groups), T', W), a view of the buffer.

        Parameters
        ----------
        warped
            Warped adult channels ``a u + b``, shape (T, C).
        groups
            Group indices, at most ``capacity``; equal-sized groups next to each other
            share one batched product.
        """
        out = self.buffer[: len(groups)]
        start = 0
        while start < len(groups):
            size = self.members[groups[start]].size
            stop = start + 1
            while stop < len(groups) and self.members[groups[stop]].size == size:
                stop += 1
            cols = np.stack([self.members[g] for g in groups[start:stop]])  # (n, c)
            x = self.v[:, cols].transpose(1, 0, 2)  # (n, T', c)
            w = warped[:, cols].transpose(1, 0, 2)  # (n, T, c)
            if self.full:
                _full(x, w, out[start:stop])
            elif size < DIRECT_CHANNELS:
                self._direct(x, w, out[start:stop])
            else:
                _banded(x, w, self.win, out[start:stop])
            start = stop
        return out

    def _direct(self, x: np.ndarray, w: np.ndarray, out: np.ndarray) -> None:
        """Banded costs as sums of squared differences, channel by channel."""
        win = self.win
        if use_numba(None, out.size):
            from explorer.align.costs_numba import band_costs

            band_costs(x, w, win.lo, self.first, self.last, out)
            return
        n, n_child, width = out.shape
        rows = max(1, CACHE_ELEMENTS // (n * width))
        cell = np.arange(width)
        for i0 in range(0, n_child, rows):
            i1 = min(i0 + rows, n_child)
            cols = win.lo[i0:i1, None] + cell
            dst = out[:, i0:i1]
            for c in range(x.shape[2]):
                d = w[:, :, c][:, cols] - x[:, i0:i1, c][:, :, None]
                d *= d
                if c == 0:
                    dst[...] = d
                else:
                    dst += d
            np.copyto(dst, np.inf, where=~win.valid[i0:i1])


def _full(x: np.ndarray, w: np.ndarray, out: np.ndarray) -> None:
    """``max((|x|^2 + |w|^2) - 2 x w', 0)`` into ``out`` (n, T', T), in place.

    ``(-2 x) w'`` is exactly ``-(2 x w')`` (a power of two), and one product over the
    whole matrix (not row blocks, whose BLAS rounding can differ in the last bit) gives
    the same costs, bit for bit, as the expression above; the norms are then added and
    the clip applied in cache-sized row blocks.
    """
    xn = (x * x).sum(axis=2)
    wn = (w * w).sum(axis=2)
    np.matmul(x * -2.0, w.transpose(0, 2, 1), out=out)
    n, n_child, n_adult = out.shape
    rows = max(1, CACHE_ELEMENTS // max(n * n_adult, 1))
    for i0 in range(0, n_child, rows):
        block = out[:, i0 : i0 + rows]
        block += xn[:, i0 : i0 + rows, None] + wn[:, None, :]
        np.maximum(block, 0.0, out=block)


def _banded(x: np.ndarray, w: np.ndarray, win: Window, out: np.ndarray) -> None:
    """The band of ``max((|x|^2 + |w|^2) - 2 x w', 0)`` into ``out`` (n, T', W), inf outside it."""
    n, n_child, _ = x.shape
    width, lo = win.width, win.lo
    xn = (x * x).sum(axis=2)
    wn = (w * w).sum(axis=2)
    slope = max((lo[-1] - lo[0]) / max(n_child - 1, 1), 0.5)
    # blocks of child frames whose adult span is about 1.25 W (the product's overhead
    # over the band), within the scratch size
    rows = max(32, int(width / (4 * slope)))
    rows = int(max(1, min(n_child, rows, SCRATCH_ELEMENTS // (n * (slope * rows + width + 2)))))
    starts = np.arange(0, n_child, rows)
    ends = np.minimum(starts + rows, n_child)
    spans = lo[ends - 1] - lo[starts] + width
    scratch = np.empty(n * rows * int(spans.max()))
    wt = w.transpose(0, 2, 1)
    x2 = x * -2.0
    ar = np.arange(width)
    for i0, i1, span in zip(starts, ends, spans):
        a0 = lo[i0]
        block = scratch[: n * (i1 - i0) * span].reshape(n, i1 - i0, span)
        np.matmul(x2[:, i0:i1], wt[:, :, a0 : a0 + span], out=block)
        cols = lo[i0:i1, None] + ar  # adult frames of the block's windows
        flat = (cols - a0) + span * np.arange(i1 - i0)[:, None]
        dst = out[:, i0:i1]
        np.take(block.reshape(n, -1), flat, axis=1, out=dst, mode="clip")
        dst += xn[:, i0:i1, None] + wn[:, cols]
        np.maximum(dst, 0.0, out=dst)
        np.copyto(dst, np.inf, where=~win.valid[i0:i1])
