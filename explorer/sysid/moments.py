"""Window moments of an experiment: its Hankel Gram matrix, to sum and to map to new coordinates.

The Gram matrix ``H H^T`` of stacked experiments is a sum over the experiments, and an
experiment whose channels are an affine map ``z' = W z + b`` of another's has window
moments that follow from the other's (each window ``h' = (I ⊗ W) h + 1 ⊗ b``). So fits
that leave experiments out, each with its own normalization, need no new pass over the
data: :meth:`WindowMoments.of` each experiment once, :meth:`WindowMoments.mapped` into
each fit's coordinates, and :func:`summed_gram` to give the fit
(:meth:`~explorer.sysid.subspace.SubspaceIdentification.fit`'s ``gram``) its ``H H^T``.
The translator's guard uses this for its left-out fits (docs/notes/identification.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from explorer.sysid.hankel import _hankel_order, _symmetric_window_gram, _upper_window_blocks

__all__ = ["WindowMoments", "summed_gram"]


@dataclass(frozen=True, eq=False)
class WindowMoments:
    """Sums over the length-``2k`` windows ``h_t`` of one experiment's ``z = [u, y]``.

    Attributes
    ----------
    gram
        ``sum_t h_t h_t^T``, (2k q, 2k q), windows flattened offset-major, channel-minor.
    sums
        ``sum_t h_t``, (2k q,).
    count
        Number of windows N.
    n_inputs
        m (the first m of the q channels).
    block_rows
        k.
    """

    gram: np.ndarray
    sums: np.ndarray
    count: int
    n_inputs: int
    block_rows: int

    @classmethod
    def of(cls, u: np.ndarray, y: np.ndarray, block_rows: int) -> WindowMoments:
        """The moments of experiment ``(u (T, m), y (T, p))`` for ``block_rows`` k (needs T >= 2k)."""
        z = np.hstack([np.asarray(u, float), np.asarray(y, float)])
        w = 2 * int(block_rows)
        N = z.shape[0] - w + 1
        totals = np.concatenate([np.zeros((1, z.shape[1])), np.cumsum(z, axis=0)])
        sums = (totals[N : N + w] - totals[:w]).reshape(-1)  # window offset i sums z[i], ..., z[i + N - 1]
        return cls(_symmetric_window_gram(_upper_window_blocks(z, w)), sums, N, u.shape[1], int(block_rows))

    def mapped(self, W: np.ndarray, b: np.ndarray) -> WindowMoments:
        """The moments of the experiment with every frame mapped to ``W z + b`` (W (q, q), b (q,)):
        ``sum h' h'^T = K G K^T + K s b~^T + b~ s^T K^T + N b~ b~^T`` with ``K = I ⊗ W`` and
        ``b~ = 1 ⊗ b`` (no pass over the frames)."""
        q, w = W.shape[0], 2 * self.block_rows
        wq = w * q
        # (I ⊗ W) G: W on the channel index of the rows, as one product over every offset and column
        rows = self.gram.reshape(w, q, wq).transpose(1, 0, 2).reshape(q, -1)
        left = (W @ rows).reshape(q, w, wq).transpose(1, 0, 2).reshape(wq, wq)
        G = (left.reshape(-1, q) @ W.T).reshape(wq, wq)  # ... (I ⊗ W)^T on the columns
        Ks = self.sums.reshape(w, q) @ W.T
        tiled = np.tile(b, w)
        cross = np.outer(Ks.reshape(-1), tiled)
        gram = G + cross + cross.T + self.count * np.outer(tiled, tiled)
        sums = Ks.reshape(-1) + self.count * tiled
        return WindowMoments(gram, sums, self.count, self.n_inputs, self.block_rows)

    @classmethod
    def total(cls, moments: Sequence[WindowMoments]) -> WindowMoments:
        """The moments of the experiments together (one block rows k and input count m): the
        sums of theirs. The total of experiments in one set of coordinates maps as one
        (:meth:`mapped`)."""
        k, m = moments[0].block_rows, moments[0].n_inputs
        if any(item.block_rows != k or item.n_inputs != m for item in moments):
            raise ValueError("the moments are for different block rows or inputs")
        gram = np.sum([item.gram for item in moments], axis=0)
        sums = np.sum([item.sums for item in moments], axis=0)
        return cls(gram, sums, sum(item.count for item in moments), m, k)


def summed_gram(moments: Sequence[WindowMoments]) -> np.ndarray:
    """``H H^T`` of the stacked experiments with these moments (one block rows k), rows in the
    ``[U_f; U_p; Y_p; Y_f]`` order of :meth:`~explorer.sysid.subspace.SubspaceIdentification.fit`."""
    total = WindowMoments.total(moments)
    k, m = total.block_rows, total.n_inputs
    order = _hankel_order(k, m, total.gram.shape[0] // (2 * k) - m)
    return total.gram[np.ix_(order, order)]
