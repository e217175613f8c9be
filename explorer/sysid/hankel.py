"""Experiment data for the subspace identification: checks, tiling, Hankel matrices.

Validates the (u, y) experiments, tiles a pair into one long experiment (the
poster's trick) and builds the transposed block Hankel matrices in time chunks (step 1
of the identification). The block rows and order limits are in
:mod:`explorer.sysid.order_rule`.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from explorer.errors import IdentificationError

__all__ = ["Experiments", "tile_experiment"]

Experiments = Sequence[tuple[np.ndarray, np.ndarray]]
"""A list of ``(u (T_i, m), y (T_i, p))`` pairs, one per experiment."""


def tile_experiment(u: np.ndarray, y: np.ndarray, repeat: int) -> tuple[np.ndarray, np.ndarray]:
    """One experiment made of a pair repeated ``repeat`` times end to end (the poster's trick).

    Parameters
    ----------
    u, y
        Input (T, m) and output (T, p).
    repeat
        Number of copies K >= 1.

    Returns
    -------
    tuple of numpy.ndarray
        ``(u_tiled (K T, m), y_tiled (K T, p))``, new arrays.

    Examples
    --------
    >>> import numpy as np
    >>> u, y = tile_experiment(np.arange(2.0)[:, None], np.zeros((2, 1)), 3)
    >>> u[:, 0].tolist()
    [0.0, 1.0, 0.0, 1.0, 0.0, 1.0]
    """
    repeat = int(repeat)
    if repeat < 1:
        raise IdentificationError(f"repeat must be at least 1, got {repeat}")
    return np.tile(np.asarray(u, dtype=float), (repeat, 1)), np.tile(np.asarray(y, dtype=float), (repeat, 1))


# ---------------------------------------------------------------------- validation
def _check_experiments(experiments: Experiments) -> list[tuple[np.ndarray, np.ndarray]]:
    """Float copies of the (u, y) pairs; IdentificationError naming the bad experiment."""
    if isinstance(experiments, tuple) and len(experiments) == 2 and np.ndim(experiments[0]) == 2:
        raise IdentificationError(
            "experiments must be a list of (u, y) pairs; wrap a single pair as [(u, y)]"
        )
    pairs = list(experiments)
    if not pairs:
        raise IdentificationError("no experiments: give at least one (u (T, m), y (T, p)) pair")
    out = []
    for i, pair in enumerate(pairs):
        try:
            u, y = pair
        except (TypeError, ValueError):
            raise IdentificationError(f"experiment {i} is not a (u, y) pair") from None
        u = np.array(u, dtype=float)
        y = np.array(y, dtype=float)
        for name, a in (("u", u), ("y", y)):
            if a.ndim != 2:
                raise IdentificationError(
                    f"experiment {i}: {name} must be 2-D (T, channels), got shape {a.shape}; "
                    f"reshape a single channel to (T, 1)"
                )
            if not np.all(np.isfinite(a)):
                frame, channel = (int(v) for v in np.argwhere(~np.isfinite(a))[0])
                raise IdentificationError(
                    f"experiment {i}: {name} is not finite (NaN or inf) at frame {frame}, channel {channel}; "
                    f"fill or cut the gap first"
                )
        if u.shape[0] != y.shape[0]:
            raise IdentificationError(
                f"experiment {i}: u has {u.shape[0]} frames but y has {y.shape[0]}; "
                f"align the pair (time warp) so both have the same length"
            )
        if out and (u.shape[1], y.shape[1]) != (out[0][0].shape[1], out[0][1].shape[1]):
            raise IdentificationError(
                f"experiment {i}: has {u.shape[1]} inputs and {y.shape[1]} outputs, experiment 0 has "
                f"{out[0][0].shape[1]} and {out[0][1].shape[1]}"
            )
        out.append((u, y))
    return out


def _paired(u: object, y: object) -> list[tuple[object, object]]:
    """The experiments of ``identify(u, y)``: one pair for two arrays, one pair per item for
    two lists (or tuples) of 2-D arrays; IdentificationError when they do not match."""
    several_u, several_y = (
        isinstance(a, (list, tuple)) and len(a) > 0 and all(np.ndim(item) == 2 for item in a) for a in (u, y)
    )
    if several_u != several_y:
        raise IdentificationError(
            "u and y must both be arrays (one experiment) or both lists of 2-D arrays (one per experiment)"
        )
    if not several_u:
        return [(u, y)]
    if len(u) != len(y):
        raise IdentificationError(
            f"u has {len(u)} experiments and y {len(y)}; give one input and one output array per experiment"
        )
    return list(zip(u, y))


# ---------------------------------------------------------------------- hankel
def _hankel_transposed(a: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Past and future block Hankel matrices, transposed: two (T - 2k + 1, k c) arrays.

    Row j of the past matrix is ``a[j], a[j+1], ..., a[j+k-1]`` flattened (time
    major, channel minor); the future matrix starts at ``a[j+k]``.
    """
    T, c = a.shape
    windows = sliding_window_view(a, 2 * k, axis=0)  # (N, c, 2k)
    rows = windows.transpose(0, 2, 1).reshape(T - 2 * k + 1, 2 * k * c)
    return rows[:, : k * c], rows[:, k * c :]


_CHUNK_ENTRIES = 1 << 19
"""Entries of one time chunk of the stacked Hankel matrix (4 MB), see :func:`_hankel_chunks`. A chunk
and its triangular product then stay in cache for the Gram update: a pass over 42,000 samples of 252
rows took 0.21-0.33 s against 0.26-0.55 s with 16 MB chunks (and 0.33-0.54 s with 1-2 MB ones)."""


def _upper_window_blocks(z: np.ndarray, w: int) -> np.ndarray:
    """The Gram blocks of the length-``w`` windows of ``z`` (T, q), for offsets ``i <= j``.

    Block ``(i, j = i + d)`` is ``S_d(i) = sum_{t<N} z[t+i] z[t+j]^T`` (N windows);
    ``S_d(0)`` is one (q, N) x (N, q) product per lag d, and ``S_d(i)`` follows by adding
    the outer product that enters the window and removing the one that leaves it
    (cumulative sums over i, vectorized over i and d): ``O(N w q^2)`` work instead of the
    ``O(N w^2 q^2)`` of a product of Hankel chunks. Returns (w, w, q, q), zero below the
    block diagonal.
    """
    q = z.shape[1]
    blocks = np.zeros((w, w, q, q))  # (offset i, offset j, channel a, channel b)
    i, d = np.nonzero(np.add.outer(np.arange(w), np.arange(w)) < w)  # every block i <= j = i + d
    N = z.shape[0] - w + 1
    lagged = np.stack([z[:N].T @ z[lag : lag + N] for lag in range(w)])  # S_d(0): a loop over lags
    r = np.arange(1, w)[:, None]
    lag = np.arange(w)[None, :]
    last = z.shape[0] - 1
    # outer products entering (row N - 1 + r) and leaving (row r - 1) window r, lag d; indices
    # past the end only reach blocks with i + d >= w, which are not used
    enter = z[N - 1 + r][:, :, :, None] * z[np.minimum(N - 1 + r + lag, last)][:, :, None, :]
    leave = z[r - 1][:, :, :, None] * z[np.minimum(r - 1 + lag, last)][:, :, None, :]
    shift = np.zeros((w, w, q, q))
    np.cumsum(enter - leave, axis=0, out=shift[1:])
    blocks[i, i + d] += lagged[d] + shift[i, d]
    return blocks


def _symmetric_window_gram(blocks: np.ndarray) -> np.ndarray:
    """The full window Gram matrix (w q, w q), rows and columns (offset, channel), of the upper
    blocks of :func:`_upper_window_blocks` (or their sum over experiments)."""
    w, q = blocks.shape[0], blocks.shape[2]
    i, j = np.nonzero(np.subtract.outer(np.arange(w), np.arange(w)) < 0)  # i < j
    blocks[j, i] = blocks[i, j].transpose(0, 2, 1)
    return blocks.transpose(0, 2, 1, 3).reshape(w * q, w * q)


def _hankel_order(k: int, m: int, p: int) -> np.ndarray:
    """Row i of ``H = [U_f; U_p; Y_p; Y_f]`` is entry ``order[i]`` of a window of ``z = [u, y]``.

    A window is flattened offset-major, channel-minor (``offset * (m + p) + channel``).
    """
    q = m + p
    offsets = np.arange(k)
    col = lambda first, channels: ((first + offsets)[:, None] * q + channels[None, :]).reshape(-1)  # noqa: E731
    return np.concatenate(
        [col(k, np.arange(m)), col(0, np.arange(m)), col(0, m + np.arange(p)), col(k, m + np.arange(p))]
    )


def _hankel_chunks(
    pairs: list[tuple[np.ndarray, np.ndarray]], k: int, reuse: bool = False
) -> Iterator[np.ndarray]:
    """Row blocks of ``H^T = [U_f | U_p | Y_p | Y_f]`` over all experiments, each C-contiguous.

    Each block has at most ``_CHUNK_ENTRIES / c`` rows (at least c), so the full
    Hankel matrix, ``2 k`` times the data, is never held in memory. With ``reuse``
    every block is written into one buffer (valid until the next block is asked for,
    and free to be overwritten): no fresh array, and no page faults, per block.
    """
    m, p = pairs[0][0].shape[1], pairs[0][1].shape[1]
    c = 2 * k * (m + p)
    rows = max(c, _CHUNK_ENTRIES // c)
    buffer = np.empty((min(rows, max(u.shape[0] - 2 * k + 1 for u, _ in pairs)), c)) if reuse else None
    km, kp = k * m, k * p
    for u, y in pairs:
        N = u.shape[0] - 2 * k + 1
        for start in range(0, N, rows):  # a loop over chunks of time, each vectorized
            stop = min(N, start + rows)
            up, uf = _hankel_transposed(u[start : stop + 2 * k - 1], k)
            yp, yf = _hankel_transposed(y[start : stop + 2 * k - 1], k)
            if buffer is None:
                yield np.hstack([uf, up, yp, yf])
                continue
            out = buffer[: stop - start]
            out[:, :km], out[:, km : 2 * km] = uf, up
            out[:, 2 * km : 2 * km + kp], out[:, 2 * km + kp :] = yp, yf
            yield out
