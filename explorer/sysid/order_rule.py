"""The order rule and the block rows: which model orders the data allow and support.

With ``N`` Hankel columns in all, ``k`` block rows, ``E`` experiments of ``T_i`` frames,
``m`` inputs and ``p`` outputs, frames counted *without* the poster's repetition:

* the hard limit ``n_max`` is the largest n with ``n <= (k - 1) p`` (shift invariance
  needs a taller observability matrix than the order) and at least as many output
  samples as unknowns in the least squares (``sum T_i p >= n m + p m + n E``);
* the data support the order ``n_data``: the same rule evaluated for the block rows
  and frames the unrepeated data allow (repeating a pair lets the factorization run
  but adds no information);
* the suggested order is the largest ``n <= min(n_max, n_data)`` with
  ``sigma_n / sigma_1 > order_tol`` (default ``1e-6``) and ``sigma_n`` above three
  times the noise floor, the median of the lower half of the singular values.

The block rows default to :func:`default_block_rows` of the order asked for (or of
:data:`DEFAULT_MAX_ORDER`), or to :func:`cap_block_rows` of a cap on a data-chosen
order, clipped to what the data allow.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from explorer.errors import IdentificationError

__all__ = ["DEFAULT_MAX_ORDER", "cap_block_rows", "choose_block_rows", "default_block_rows"]

DEFAULT_MAX_ORDER = 40
"""Order the default block rows are sized for (the poster's order)."""


def _columns(lengths: Sequence[int], k: int) -> int:
    """Number of Hankel columns for block rows k."""
    return sum(T - 2 * k + 1 for T in lengths)


def _max_block_rows(lengths: Sequence[int], m: int, p: int) -> int:
    """Largest k with every experiment >= 2k frames and columns >= rows 2k(m+p)."""
    E = len(lengths)
    # sum(T_i) - E (2k - 1) >= 2k (m + p)  <=>  k <= (sum(T_i) + E) / (2 (m + p) + 2 E)
    return max(0, min(min(lengths) // 2, (sum(lengths) + E) // (2 * (m + p) + 2 * E)))


def _order_limit(lengths: Sequence[int], k: int, m: int, p: int) -> int:
    """Hard order limit for block rows k: shift invariance and a determined least squares."""
    by_shift = (k - 1) * p
    by_samples = (sum(lengths) * p - p * m) // (m + len(lengths))
    return max(0, min(by_shift, by_samples))


def _needed(order: int, lengths: Sequence[int], m: int, p: int) -> tuple[int, int, int]:
    """(block rows, frames in all, repeat) that an order needs."""
    k = math.ceil(order / p) + 1
    E = len(lengths)
    frames = 2 * k * (m + p) + E * (2 * k - 1)
    repeat = max(math.ceil(frames / sum(lengths)), math.ceil(2 * k / min(lengths)))
    return k, frames, repeat


def _suggest_order(s: np.ndarray, limit: int, tol: float) -> int:
    """The order rule: largest n <= limit with sigma_n above both thresholds (at least 1).

    ``sigma_n > tol * sigma_1`` and ``sigma_n > 3 * floor``, with ``floor`` the median
    of the lower half of the singular values (the noise level when the true order is
    below half of ``k p``; zero-ish for noiseless data).
    """
    if limit < 1 or s.size == 0 or s[0] <= 0:
        return 1
    floor = float(np.median(s[s.size // 2 :]))
    above = np.flatnonzero(s[:limit] > max(tol * s[0], 3.0 * floor))
    return int(above[-1] + 1) if above.size else 1


def default_block_rows(order: int, n_outputs: int) -> int:
    """Default block rows for an order: ``ceil(1.5 n / p) + 1`` (at least 2).

    The observability matrix then has half again as many rows as the order, which
    keeps the shift-invariance estimate of A well conditioned without making the
    Hankel matrices needlessly tall.
    """
    return max(2, math.ceil(1.5 * order / n_outputs) + 1)


def cap_block_rows(order_cap: int, n_outputs: int) -> int:
    """Block rows for a data-chosen order of at most ``order_cap``: ``max(default, ceil(1.75 n))``.

    :func:`default_block_rows` of the cap, raised to a horizon of ``1.75 n`` frames
    whatever the number of outputs. Chosen on the quality benchmark
    (``benchmarks/bench_quality.py``, the translator's cap 8, cross-action protocol,
    geometric mean of the error against the input's): block rows sized for order 40
    (21 per joint, 13 for the root) 1.057; 14 for every group 1.058; 5, 7 and 10 for
    every group 1.082, 1.082 and 1.069; 15 per joint and 9 for the root (``k p >= 5
    n``) 1.105 with two cases whose learned timing failed. The order rule reads k: the
    noise floor is the median of the lower half of the ``k p`` singular values.

    Examples
    --------
    >>> cap_block_rows(8, 3), cap_block_rows(8, 5), default_block_rows(40, 3)
    (14, 14, 21)
    """
    order_cap = max(1, int(order_cap))
    return max(default_block_rows(order_cap, n_outputs), math.ceil(1.75 * order_cap))


def _check_order_supported(
    order: int, lengths: Sequence[int], unique_lengths: Sequence[int], m: int, p: int, repeat: int
) -> None:
    """IdentificationError, saying how many frames or which ``repeat`` would do, when the
    (tiled) experiments of ``lengths`` frames cannot give a model of ``order``."""
    if order < 1:
        raise IdentificationError(f"the model order must be at least 1, got {order}")
    k_data = _max_block_rows(lengths, m, p)
    k_need, frames, rep = _needed(order, unique_lengths, m, p)
    if k_data < k_need or _order_limit(lengths, k_data, m, p) < order:
        raise IdentificationError(
            f"order {order} with {m} inputs and {p} outputs needs at least {k_need} block rows, "
            f"hence at least {frames} frames over {len(lengths)} experiment(s) (each at least "
            f"{2 * k_need} frames); the data have {sum(lengths)} frames (shortest {min(lengths)}). "
            f"Add experiments, lower the order, or repeat each pair (repeat={rep * repeat})"
        )


def choose_block_rows(
    lengths: Sequence[int],
    m: int,
    p: int,
    *,
    block_rows: int | None = None,
    max_order: int | None = None,
    order_cap: int | None = None,
) -> int:
    """The block rows k :meth:`~explorer.sysid.subspace.SubspaceIdentification.fit` chooses for
    experiments of these (tiled) ``lengths`` with ``m`` inputs and ``p`` outputs, and its
    ``block_rows``, ``max_order`` and ``order_cap``: ``block_rows`` checked against the data, or
    the default (module notes) clipped to what the data allow; IdentificationError when the
    data are too short."""
    k_data = _max_block_rows(lengths, m, p)
    if block_rows is None:
        if max_order is not None:
            target = default_block_rows(max_order, p)
        elif order_cap is not None:
            target = cap_block_rows(int(order_cap), p)
        else:
            target = default_block_rows(DEFAULT_MAX_ORDER, p)
        k = min(target, k_data)
        if k < 2:
            raise IdentificationError(
                f"too little data: {sum(lengths)} frames (shortest experiment {min(lengths)}) with "
                f"{m} inputs and {p} outputs do not fill even 2 block rows; give at least "
                f"{4 * (m + p) + 3 * len(lengths)} frames or repeat each pair (repeat=K)"
            )
        return k
    k = int(block_rows)
    if k < 2:
        raise IdentificationError(f"block_rows must be at least 2, got {block_rows}")
    for i, T in enumerate(lengths):
        if T < 2 * k:
            raise IdentificationError(
                f"experiment {i} has {T} frames, fewer than 2 * block_rows = {2 * k}; "
                f"lower block_rows or drop/repeat that experiment"
            )
    if _columns(lengths, k) < 2 * k * (m + p):
        raise IdentificationError(
            f"block_rows={k} needs at least {2 * k * (m + p)} Hankel columns, the data give "
            f"{_columns(lengths, k)}; lower block_rows (at most {k_data} here) or add data"
        )
    return k


def _order_limits(
    s: np.ndarray, lengths: Sequence[int], unique_lengths: Sequence[int], k: int, m: int, p: int, tol: float
) -> tuple[int, int]:
    """``(n_max, suggested order)`` for block rows k and the singular values s (module notes)."""
    n_max = min(_order_limit(lengths, k, m, p), s.size)
    k_unique = min(_max_block_rows(unique_lengths, m, p), k)
    n_data = min(n_max, _order_limit(unique_lengths, k_unique, m, p)) if k_unique >= 2 else 0
    return n_max, _suggest_order(s, n_data, tol)
