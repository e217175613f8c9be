"""Triangular factor of the stacked Hankel matrix, chunk by chunk (step 2 of the identification).

CholeskyQR2 for well-conditioned (noisy) data, with a chunked Householder QR as
the fallback for (nearly) rank-deficient Hankel matrices; the full Hankel matrix
is never held in memory (the chunks come from
:func:`explorer.style.subspace_data._hankel_chunks`).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from explorer.style.subspace_data import _hankel_chunks


def _triangular_factor(pairs: list[tuple[np.ndarray, np.ndarray]], k: int) -> np.ndarray:
    """Lower triangular L (c, c) with ``H = L Q`` for ``H = [U_f; U_p; Y_p; Y_f]`` of all experiments.

    ``c = 2 k (m + p)``. Tries :func:`_cholesky_qr` (two passes over the data in
    time chunks, exact when H is well conditioned, which noisy data are) and falls
    back to :func:`_householder_qr` when H is (nearly) rank deficient, as noiseless
    data of a low-order system are. L is unique up to the signs of its columns, which
    the SVD of ``L32`` does not see.
    """
    R = _cholesky_qr(pairs, k)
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


def _cholesky_qr(
    pairs: list[tuple[np.ndarray, np.ndarray]], k: int, min_rcond: float = 1e-7
) -> np.ndarray | None:
    """R of ``H^T = Q R`` by CholeskyQR2, or None when H is too ill-conditioned for it.

    First pass: ``G = H H^T`` accumulated over time chunks (a symmetric BLAS update
    per chunk) and ``R1 = chol(G)``. Second pass: ``Q1 = H^T R1^-1`` chunk by chunk,
    ``R2 = chol(Q1^T Q1)``, ``R = R2 R1``. The second pass removes the error the
    Gram matrix adds (its condition is the square of H's), which leaves R as accurate
    as Householder QR when ``cond(H) < 1 / min_rcond`` (``Q1`` is formed with the
    explicit inverse of the small triangle, whose error is of the same order as a
    triangular solve's, ``eps cond(R1)``). The estimated reciprocal condition of R1
    (LAPACK ``trcon``) is checked against ``min_rcond``: None below it, or when
    Cholesky meets a non-positive pivot.
    """
    c = 2 * k * (pairs[0][0].shape[1] + pairs[0][1].shape[1])
    G = np.zeros((c, c))
    for chunk in _hankel_chunks(pairs, k):
        G += chunk.T @ chunk
    try:
        R1 = scipy.linalg.cholesky(G, lower=False, check_finite=False)
    except np.linalg.LinAlgError:
        return None
    (trcon,) = scipy.linalg.get_lapack_funcs(("trcon",), (R1,))
    rcond, info = trcon(R1, norm="1", uplo="U")
    if info != 0 or not rcond >= min_rcond:
        return None
    R1_inv = scipy.linalg.solve_triangular(R1, np.eye(c), check_finite=False)
    (trmm,) = scipy.linalg.get_blas_funcs(("trmm",), (R1_inv,))
    G2 = np.zeros((c, c))
    for chunk in _hankel_chunks(pairs, k):
        # Q1^T = R1^-T H: a triangular product (measured 3x faster than a triangular solve per chunk)
        Q1t = trmm(1.0, R1_inv, chunk.T, side=0, lower=0, trans_a=1)
        G2 += Q1t @ Q1t.T
    try:
        R2 = scipy.linalg.cholesky(G2, lower=False, check_finite=False)
    except np.linalg.LinAlgError:
        return None
    return R2 @ R1
