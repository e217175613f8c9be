"""Triangular factor of the stacked Hankel matrix, chunk by chunk (step 2 of the identification).

The Hankel matrix is streamed in time chunks (:func:`explorer.sysid.hankel._hankel_chunks`),
never held in memory, and factored by the first of these that succeeds: CholeskyQR2 from the
structured Gram matrix (:func:`_cholesky_qr`, well-conditioned H), shifted CholeskyQR3
(:func:`_shifted_cholesky_qr3`, ill-conditioned H), a chunked Householder QR
(:func:`_householder_qr`, rank-deficient H). A refining pass is skipped when the estimated
loss of orthogonality is below the data's own sampling variation (``max_loss``,
:func:`_loss`, :func:`_sampled_loss`). Repeated pairs are factored from their distinct
windows (:func:`_periodic_householder_qr`).

Design notes: docs/notes/identification.md.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import scipy.linalg

from explorer.sysid.hankel import (
    _hankel_chunks,
    _hankel_order,
    _symmetric_window_gram,
    _upper_window_blocks,
)

_EPS = float(np.finfo(float).eps) / 2
"""Unit roundoff u of float64."""

_STATISTICAL_FRACTION = 1e-3
"""A factor is accepted when its estimated relative error is below this fraction of the
``sqrt(c / N)`` sampling variation of the Gram matrix (docs/notes/identification.md)."""

_CHECK_WORK = 5e7
"""``N c^2`` below which every pass runs and no factor is checked: the checks (:func:`_loss`,
:func:`_sampled_loss`) cost 0.5-2 ms, a pass over a Hankel matrix of ``N c^2 = 2.7e7`` took 2 ms
(``2.7e8``: 19 ms against 5 ms for the checks); the translator's short pairs stay on the old path."""


def _triangular_factor(pairs: list[tuple[np.ndarray, np.ndarray]], k: int, repeat: int = 1) -> np.ndarray:
    """Lower triangular L (c, c) with ``H = L Q`` for ``H = [U_f; U_p; Y_p; Y_f]`` of all experiments.

    ``c = 2 k (m + p)``. Tries :func:`_cholesky_qr`, then :func:`_shifted_cholesky_qr3`
    (both share the Gram matrix of the first pass over the data), then
    :func:`_householder_qr`. When every experiment is ``repeat`` copies of a pair
    (``repeat > 1``), :func:`_periodic_householder_qr` factors each pair's distinct
    windows instead. L is unique up to the signs of its columns, which the SVD of
    ``L32`` does not see.
    """
    columns = sum(u.shape[0] - 2 * k + 1 for u, _ in pairs)
    if repeat > 1:
        R = _periodic_householder_qr(pairs, k, repeat)
        if R is not None:
            return R.T
        if _distinct_windows(pairs, k, repeat) < 2 * k * (pairs[0][0].shape[1] + pairs[0][1].shape[1]):
            return _householder_qr(pairs, k).T  # fewer distinct columns than rows: rank deficient for sure
    G = _structured_gram(pairs, k)
    c = G.shape[0]
    max_loss = _STATISTICAL_FRACTION * np.sqrt(c / columns) if columns * c * c >= _CHECK_WORK else 0.0
    R = _cholesky_qr(pairs, k, gram=G, max_loss=max_loss)
    if R is None:
        R = _shifted_cholesky_qr3(pairs, k, gram=G, max_loss=max_loss)
    if R is None:
        R = _householder_qr(pairs, k)
    return R.T


def _householder_qr(pairs: list[tuple[np.ndarray, np.ndarray]], k: int) -> np.ndarray:
    """Upper triangular R (c, c) of ``H^T = Q R`` by Householder QR, one time chunk after another.

    ``R`` is carried on top of the next chunk (``qr([R; chunk])``): the same
    factorization as one QR of the whole matrix, in bounded memory.
    """
    R = None
    for chunk in _hankel_chunks(pairs, k):
        R = np.linalg.qr(chunk if R is None else np.vstack([R, chunk]), mode="r")
    return R


def _periodic_householder_qr(
    pairs: list[tuple[np.ndarray, np.ndarray]], k: int, repeat: int
) -> np.ndarray | None:
    """R of ``H^T = Q R`` for experiments made of ``repeat`` copies of a pair, from its distinct windows.

    An experiment that repeats a T0-frame pair has only T0 distinct Hankel columns:
    the window starting at t equals the one at ``t + T0``. ``H H^T`` is then the sum
    of each distinct window's outer product times its multiplicity ``w_t = ceil((N -
    t) / T0)``, so the R of the T0 windows scaled by ``sqrt(w_t)`` is H's (Householder
    QR of a matrix ``repeat`` times shorter, as accurate). None when an experiment is
    not exactly periodic with that period or too short for it to pay, and when there
    are fewer distinct windows than rows c: H is then rank deficient, and the exact
    zeros of this factor (where a QR of H has rounding noise) would leave the null
    directions of the SVD to LAPACK's choice, which makes the state matrix of an order
    above the rank defective; the full Householder QR runs instead.
    """
    c = 2 * k * (pairs[0][0].shape[1] + pairs[0][1].shape[1])
    if _distinct_windows(pairs, k, repeat) < c:
        return None
    R = None
    for u, y in pairs:
        T0, rest = divmod(u.shape[0], repeat)
        N = u.shape[0] - 2 * k + 1
        if rest or N < T0 + 2 * k:
            return None
        if not (np.array_equal(u[T0:], u[:-T0]) and np.array_equal(y[T0:], y[:-T0])):
            return None
        segment = [(u[: T0 + 2 * k - 1], y[: T0 + 2 * k - 1])]  # windows starting at 0 ... T0 - 1
        weights = np.sqrt(np.ceil((N - np.arange(T0)) / T0))
        start = 0
        for chunk in _hankel_chunks(segment, k):
            chunk *= weights[start : start + chunk.shape[0], None]
            start += chunk.shape[0]
            R = np.linalg.qr(chunk if R is None else np.vstack([R, chunk]), mode="r")
    return R


def _distinct_windows(pairs: list[tuple[np.ndarray, np.ndarray]], k: int, repeat: int) -> int:
    """Upper bound of the distinct Hankel columns of experiments that repeat a pair ``repeat`` times."""
    return sum(min(u.shape[0] // repeat, u.shape[0] - 2 * k + 1) for u, _ in pairs)


def _hankel_gram(
    pairs: list[tuple[np.ndarray, np.ndarray]], k: int, right_inverse: np.ndarray | None = None
) -> np.ndarray:
    """``Q^T Q`` for ``Q = H^T M`` (or ``H H^T`` without M), accumulated over time chunks.

    ``M`` (``right_inverse``) is the explicit inverse of an upper triangular matrix;
    ``chunk @ M`` is a triangular product (BLAS ``trmm``, measured 3x faster than a
    triangular solve per chunk) and the Gram a symmetric update per chunk.
    """
    c = 2 * k * (pairs[0][0].shape[1] + pairs[0][1].shape[1])
    G = np.zeros((c, c))
    if right_inverse is None:
        for chunk in _hankel_chunks(pairs, k, reuse=True):
            G += chunk.T @ chunk
        return G
    (trmm,) = scipy.linalg.get_blas_funcs(("trmm",), (right_inverse,))
    for chunk in _hankel_chunks(pairs, k, reuse=True):
        # (chunk M)^T = M^T chunk^T, written over the chunk's buffer (chunk.T is Fortran-ordered)
        Qt = trmm(1.0, right_inverse, chunk.T, side=0, lower=0, trans_a=1, overwrite_b=True)
        G += Qt @ Qt.T
    return G


def _structured_gram(pairs: list[tuple[np.ndarray, np.ndarray]], k: int) -> np.ndarray:
    """``H H^T`` from the block-Hankel structure, without forming H (equal to :func:`_hankel_gram`):
    the summed Gram matrices of the experiments' length-``2k`` windows
    (:func:`~explorer.sysid.hankel._upper_window_blocks`), whose blocks come from lagged
    products and cumulative sums, ``O(N k q^2)`` work instead of the ``O(N k^2 q^2)`` of the
    product of the chunks, with a rounding error of the same order (a sum of N products per
    entry), permuted to the ``[U_f; U_p; Y_p; Y_f]`` order of H.
    """
    m, p = pairs[0][0].shape[1], pairs[0][1].shape[1]
    windows = [_symmetric_window_gram(_upper_window_blocks(np.hstack([u, y]), 2 * k)) for u, y in pairs]
    order = _hankel_order(k, m, p)
    return np.sum(windows, axis=0)[np.ix_(order, order)]


def _windows_by_offset(z: np.ndarray, w: int) -> Iterator[np.ndarray]:
    """The length-w windows of ``z`` (T, q) as C-contiguous views (n_s, w q), one per start ``s < w``.

    The windows starting at ``s, s + w, s + 2 w, ...`` lie end to end in memory (z is
    C-contiguous, a window is ``w q`` consecutive entries), so each such class is a reshape of
    ``z`` without a copy; together the classes hold every row of ``H^T``, in a different order.
    """
    N = z.shape[0] - w + 1
    flat = z.reshape(-1)
    for start in range(min(w, N)):
        count = (N - 1 - start) // w + 1
        yield flat[start * z.shape[1] : (start + count * w) * z.shape[1]].reshape(count, -1)


def _hankel_products(pairs: list[tuple[np.ndarray, np.ndarray]], k: int, X: np.ndarray) -> np.ndarray:
    """``H H^T X`` (c, r) for a few columns X (c, r), from the signals (no Hankel matrix is formed).

    ``H H^T X = sum_t h_t (h_t^T X)`` over the windows ``h_t`` of ``z = [u, y]``; the windows
    are taken in the 2k classes of :func:`_windows_by_offset`, each a matrix that shares the
    signal's memory, so the work is two (n_s, c) x (c, r) products per class (``O(N c r)``,
    against the ``O(N c^2)`` of a pass over H) on data that stays in cache.
    """
    m, p = pairs[0][0].shape[1], pairs[0][1].shape[1]
    q, w = m + p, 2 * k
    order = _hankel_order(k, m, p)
    spread = np.zeros((w * q, X.shape[1]))
    spread[order] = X
    out = np.zeros((w * q, X.shape[1]))
    for u, y in pairs:
        for windows in _windows_by_offset(np.hstack([u, y]), w):  # a loop over 2k classes, not time
            out += windows.T @ (windows @ spread)
    return out[order]


def _sampled_loss(
    pairs: list[tuple[np.ndarray, np.ndarray]], k: int, R: np.ndarray, samples: int = 5
) -> float:
    """Probabilistic upper bound of ``|Q^T Q - I|_2`` for ``Q = H^T R^-1``, from ``samples`` random vectors.

    For ``F = Q^T Q - I`` and standard Gaussian vectors ``w_i``, ``|F|_2 <= 10
    sqrt(2 / pi) max_i |F w_i|`` with probability at least ``1 - 10^-samples`` (Halko,
    Martinsson and Tropp, "Finding structure with randomness", SIAM Review 2011,
    eq. 4.3). ``F w = R^-T (H H^T) R^-1 w - w`` takes two triangular solves and
    :func:`_hankel_products`; its rounding, about ``u cond(R) sqrt(c)`` relative to
    ``|w|``, is added. The vectors come from a fixed seed (the result is reproducible).
    """
    c = R.shape[0]
    omega = np.random.default_rng(0).standard_normal((c, samples))
    X = scipy.linalg.solve_triangular(R, omega, check_finite=False)
    HHX = _hankel_products(pairs, k, X)
    F_omega = scipy.linalg.solve_triangular(R, HHX, trans=1, check_finite=False) - omega
    sampled = 10.0 * np.sqrt(2.0 / np.pi) * float(np.max(np.linalg.norm(F_omega, axis=0)))
    return sampled + _EPS * _condition(R) * np.sqrt(c) * float(np.max(np.linalg.norm(omega, axis=0)))


def _checked_cholesky(G: np.ndarray, min_rcond: float) -> np.ndarray | None:
    """Upper R with ``R^T R = G``, or None when Cholesky fails or R's estimated rcond is below min_rcond."""
    try:
        R = scipy.linalg.cholesky(G, lower=False, check_finite=False)
    except np.linalg.LinAlgError:
        return None
    return R if min_rcond <= 0 or _rcond(R) >= min_rcond else None


def _rcond(R: np.ndarray) -> float:
    """Estimated reciprocal 1-norm condition of an upper triangular R (LAPACK ``trcon``), 0 when it fails."""
    (trcon,) = scipy.linalg.get_lapack_funcs(("trcon",), (R,))
    rcond, info = trcon(R, norm="1", uplo="U")
    return float(rcond) if info == 0 else 0.0


def _condition(R: np.ndarray, iterations: int = 12) -> float:
    """2-norm condition number of an upper triangular R, by power and inverse iteration on ``R^T R``.

    Both iterations start from the same fixed vector and give lower bounds that
    converge to the extreme singular values (to a few percent in 12 steps when they
    are separated from the next ones); ``O(iterations c^2)`` work, against ``O(c^3)``
    for the singular values.
    """
    (trmv, trsv) = scipy.linalg.get_blas_funcs(("trmv", "trsv"), (R,))
    start = np.cos(np.arange(R.shape[0]) + 1.0)  # fixed, with a part along every singular vector
    big, small = start / np.linalg.norm(start), start / np.linalg.norm(start)
    top = bottom = 0.0
    for _ in range(iterations):
        big = trmv(R, trmv(R, big), trans=1)  # R^T R x
        top = np.linalg.norm(big)
        big /= top
        small = trsv(R, trsv(R, small, trans=1))  # (R^T R)^-1 x
        bottom = np.linalg.norm(small)
        if not np.isfinite(bottom) or bottom == 0.0:
            return np.inf
        small /= bottom
    return float(np.sqrt(top * bottom))


def _loss(R: np.ndarray, columns: int) -> float:
    """Estimated ``|F|_2`` of a Cholesky factor R of a Gram matrix of ``columns`` columns
    (docs/notes/identification.md)."""
    c = R.shape[0]
    return float(np.sqrt(columns + c) * _EPS * _condition(R) ** 2)


def _upper_inverse(R: np.ndarray) -> np.ndarray:
    """Explicit inverse of an upper triangular matrix (upper triangular)."""
    return scipy.linalg.solve_triangular(R, np.eye(R.shape[0]), check_finite=False)


def _cholesky_qr(
    pairs: list[tuple[np.ndarray, np.ndarray]],
    k: int,
    min_rcond: float = 1e-7,
    gram: np.ndarray | None = None,
    max_loss: float = 0.0,
) -> np.ndarray | None:
    """R of ``H^T = Q R`` by CholeskyQR2, or None when H is too ill-conditioned for it.

    First pass: ``G = H H^T`` accumulated over time chunks (a symmetric BLAS update
    per chunk; ``gram`` when given) and ``R1 = chol(G)``. Second pass: ``Q1 = H^T
    R1^-1`` chunk by chunk, ``R2 = chol(Q1^T Q1)``, ``R = R2 R1``. The second pass
    removes the error the Gram matrix adds (its condition is the square of H's), which
    leaves R as accurate as Householder QR when ``cond(H) < 1 / min_rcond`` (``Q1`` is
    formed with the explicit inverse of the small triangle, whose error is of the same
    order as a triangular solve's, ``eps cond(R1)``). The estimated reciprocal
    condition of R1 (LAPACK ``trcon``) is checked against ``min_rcond`` before that
    pass: None below it, or when Cholesky meets a non-positive pivot. R1 is returned
    without the second pass when its relative error is at most ``max_loss`` (0:
    always two passes), by the a priori :func:`_loss` or else the measured
    :func:`_sampled_loss` (which needs no ``min_rcond``: no explicit inverse is used).
    """
    G = _hankel_gram(pairs, k) if gram is None else gram
    R1 = _checked_cholesky(G, 0.0)
    if R1 is None:
        return None
    if max_loss > 0:
        columns = sum(u.shape[0] - 2 * k + 1 for u, _ in pairs)
        if _loss(R1, columns) <= max_loss or _sampled_loss(pairs, k, R1) <= max_loss:
            return R1
    if not _rcond(R1) >= min_rcond:
        return None
    R2 = _checked_cholesky(_hankel_gram(pairs, k, _upper_inverse(R1)), 0.0)
    return None if R2 is None else R2 @ R1


def _shifted_cholesky_qr3(
    pairs: list[tuple[np.ndarray, np.ndarray]],
    k: int,
    min_rcond: float = 1e-7,
    gram: np.ndarray | None = None,
    max_loss: float = 0.0,
) -> np.ndarray | None:
    """R of ``H^T = Q R`` by shifted CholeskyQR3, or None when H is (numerically) rank deficient.

    The algorithm of Fukaya et al. (2020, arXiv:1809.11085), streamed over time chunks:

    1. ``R1 = chol(G + s I)`` with ``G = H H^T`` (``gram`` when given) and the shift
       ``s = 11 (N c + c (c + 1)) u |H|_F^2`` (N Hankel columns, c rows, u the unit
       roundoff), their shift with the Frobenius norm as the bound of the 2-norm:
       Cholesky cannot break down, and ``cond(R1) <= sqrt(1 + |H|^2 / (s - |dG|))``,
       about ``1 / sqrt(11 N c u)`` (1e4 for 42,000 samples of 252 rows), however
       ill-conditioned H is. ``Q1 = H^T R1^-1`` then has ``cond(Q1) <= sqrt(3 s) cond(H)
       / |H|`` (their bound, up to a modest factor), so Q1 is well conditioned for ``cond(H)`` up to
       about ``1 / u``.
    2. CholeskyQR2 of Q1 (two more passes): ``R2 = chol(Q1^T Q1)`` (its estimated
       rcond checked against ``min_rcond``, as for :func:`_cholesky_qr`), ``Q2 = Q1
       R2^-1``, ``R3 = chol(Q2^T Q2)``; ``R = R3 R2 R1``.

    Q1 and Q2 are products with explicit inverses: ``H^T (R1^-1 R2^-1)`` in one
    triangular product per chunk, whose error is that of applying the two inverses in
    turn; the shift keeps ``cond(R1)`` (the factor the explicit inverse adds to a
    triangular solve's error) below the ``1 / min_rcond`` that :func:`_cholesky_qr`
    accepts. The guarantee is checked a posteriori: the last step is a CholeskyQR of
    Q2, exact to O(u) when ``|Q2^T Q2 - I|_2 <= 1/2``; a larger deviation (bounded by
    the Frobenius norm) returns None, and so does a failed Cholesky or an ill-conditioned
    R2 (numerically rank-deficient H, for which only Householder QR is accurate).

    ``R2 R1`` is returned without the third pass (shifted CholeskyQR2) when the
    estimated relative error :func:`_loss` of R2 is at most ``max_loss`` (0: always
    three passes); ``cond(R2) = cond(Q1)`` is bounded by the shift.
    """
    G = _hankel_gram(pairs, k) if gram is None else gram
    c = G.shape[0]
    N = sum(u.shape[0] - 2 * k + 1 for u, _ in pairs)
    shift = 11.0 * (N * c + c * (c + 1)) * _EPS * float(np.trace(G))
    R1 = _checked_cholesky(G + shift * np.eye(c), 0.0)
    if R1 is None:
        return None
    R1_inv = _upper_inverse(R1)
    R2 = _checked_cholesky(_hankel_gram(pairs, k, R1_inv), min_rcond)
    if R2 is None:
        return None
    if max_loss > 0 and _loss(R2, N) <= max_loss:
        return R2 @ R1
    G3 = _hankel_gram(pairs, k, R1_inv @ _upper_inverse(R2))
    if not np.linalg.norm(G3 - np.eye(c)) <= 0.5:
        return None
    R3 = _checked_cholesky(G3, 0.0)
    if R3 is None:
        return None
    return R3 @ (R2 @ R1)
