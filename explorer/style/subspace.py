"""Subspace identification (PO-MOESP) of ``x[t+1] = A x + B u``, ``y = C x + D u``.

The steps, for block rows ``k`` (the past and future horizons):

1. Each experiment (u (T_i, m), y (T_i, p)) gives block Hankel matrices of its own,
   built with ``sliding_window_view`` (no loop over samples) in chunks of time; the
   experiments' Hankel columns are stacked, never glued end to end, so many short
   pairs can be used together, and the whole Hankel matrix is never held in memory.
2. The triangular factor of the stacked, transposed matrix ``H^T = [U_f | U_p | Y_p |
   Y_f]`` gives the lower triangular ``L`` of the LQ decomposition. For noisy data
   it comes from CholeskyQR2 (two passes of Gram products, as accurate as a QR when
   ``H`` is well conditioned, several times faster on long data); when ``H`` is
   (nearly) rank deficient, as noiseless data of a low-order system make it, from a
   Householder QR carried chunk by chunk.
3. The SVD of ``L32`` (future outputs against past inputs and outputs, with the
   future inputs projected out) gives the extended observability matrix; its
   singular values are kept, for the choice of order.
4. For an order n: ``C`` is the first block row of the observability basis, ``A``
   comes from its shift invariance; unstable poles are reflected into the unit
   circle (``1 / conj(lambda)``) and the user is warned.
5. ``B``, ``D`` and every experiment's initial state come from one linear least
   squares over all experiments (the output is linear in them given ``A, C``); the
   initial states are eliminated per experiment, so the problem grows only with
   ``n m + p m``. In the modal basis of A every regressor column is a fixed mix of
   ``n + n m`` real first-order filter signals, so the normal equations are formed
   from the Gram matrix of those signals with u and y (T rows, not the regressor's
   T p), and responses that decay below 1e-150 are set to zero (subnormal numbers
   would slow every product down a hundredfold).

Steps 1 to 3 are done once by :meth:`SubspaceIdentification.fit`; steps 4 and 5 by
:meth:`SubspaceIdentification.model` for any order, cheaply.

Order rule (documented default). With ``N`` Hankel columns in all, ``k`` block rows,
and frames counted *without* the poster's repetition:

* the hard limit ``n_max`` is the largest n with ``n <= (k - 1) p`` (shift invariance
  needs a taller observability matrix than the order) and at least as many output
  samples as unknowns in the least squares (``sum T_i p >= n m + p m + n E``);
* the data support the order ``n_data``: the same rule evaluated for the block rows
  and frames the unrepeated data allow (repeating a pair lets the factorization run
  but adds no information);
* the suggested order is the largest ``n <= min(n_max, n_data)`` with
  ``sigma_n / sigma_1 > order_tol`` (default ``1e-6``) and ``sigma_n`` above three
  times the noise floor, the median of the lower half of the singular values.

Asking for an order above ``n_max`` raises :class:`~explorer.errors.IdentificationError`
(the message says how many frames are needed, or which ``repeat``); asking for one
above the suggested order runs and warns with :class:`OrderWarning`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.signal
from numpy.lib.stride_tricks import sliding_window_view

from explorer.errors import IdentificationError
from explorer.style.statespace import StateSpace

__all__ = [
    "DEFAULT_MAX_ORDER",
    "POSTER_PRESET",
    "OrderWarning",
    "StabilizationWarning",
    "SubspacePreset",
    "SubspaceEstimate",
    "SubspaceIdentification",
    "identify",
    "tile_experiment",
    "reflect_unstable_poles",
    "estimate_initial_state",
    "nrmse_fit",
]

DEFAULT_MAX_ORDER = 40
"""Order the default block rows are sized for (the poster's order)."""

Experiments = Sequence[tuple[np.ndarray, np.ndarray]]


class OrderWarning(UserWarning):
    """A forced model order is higher than the data support."""


class StabilizationWarning(UserWarning):
    """Unstable poles of an identified A were reflected into the unit circle."""


@dataclass(frozen=True)
class SubspacePreset:
    """A named identification setting.

    Parameters
    ----------
    order
        Model order n (None: chosen from the data).
    repeat
        How many times each training pair is tiled into one experiment.
    block_rows
        Block rows of the Hankel matrices (None: the default for ``order``).
    feedthrough
        Estimate D (True) or keep it zero.
    """

    order: int | None = None
    repeat: int = 1
    block_rows: int | None = None
    feedthrough: bool = True


POSTER_PRESET = SubspacePreset(order=40, repeat=28)
"""The Eurographics 2018 poster: order 40, each pair repeated 28 times (used per joint)."""


# ---------------------------------------------------------------------------- helpers
def nrmse_fit(y: np.ndarray, y_hat: np.ndarray) -> np.ndarray:
    """Normalized root-mean-square fit per channel, ``1 - |y - y_hat| / |y - mean(y)|``.

    Parameters
    ----------
    y, y_hat
        Measured and predicted outputs, shape (T, p).

    Returns
    -------
    numpy.ndarray
        Shape (p,); 1 is a perfect fit, 0 is no better than the mean. A constant
        channel (zero deviation) is measured against a deviation of 1e-12.

    Examples
    --------
    >>> import numpy as np
    >>> y = np.array([[0.0], [1.0], [2.0]])
    >>> nrmse_fit(y, y).tolist()
    [1.0]
    """
    y = np.asarray(y, dtype=float)
    y_hat = np.asarray(y_hat, dtype=float)
    if y.shape != y_hat.shape or y.ndim != 2:
        raise IdentificationError(
            f"nrmse_fit needs two (T, p) arrays of one shape, got {y.shape} and {y_hat.shape}"
        )
    error = np.linalg.norm(y - y_hat, axis=0)
    spread = np.maximum(np.linalg.norm(y - y.mean(axis=0), axis=0), 1e-12)
    return 1.0 - error / spread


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


def reflect_unstable_poles(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Reflect every pole outside the unit circle to ``1 / conj(lambda)``.

    Poles on the circle (``|lambda|`` within 1e-9 of 1) are pulled in to radius
    ``1 - 1e-9``. Eigenvectors are kept, so a stable A comes back unchanged.

    Parameters
    ----------
    A
        State matrix (n, n), real.

    Returns
    -------
    tuple of numpy.ndarray
        The stabilized real matrix (n, n) (a copy) and the original poles that were
        moved (complex, possibly empty).

    Examples
    --------
    >>> import numpy as np
    >>> A, moved = reflect_unstable_poles(np.diag([2.0, 0.5]))
    >>> np.round(np.diag(A), 6).tolist(), moved.real.tolist()
    ([0.5, 0.5], [2.0])
    """
    A = np.array(A, dtype=float)
    poles, vectors = np.linalg.eig(A)
    radius = np.abs(poles)
    moved = radius >= 1.0 - 1e-9
    if not np.any(moved):
        return A, np.empty(0, dtype=complex)
    new = poles.copy()
    outside = radius > 1.0 + 1e-9
    new[outside] = 1.0 / np.conj(poles[outside])
    on_circle = moved & ~outside
    new[on_circle] = poles[on_circle] / radius[on_circle] * (1.0 - 1e-9)
    stabilized = np.linalg.solve(vectors.T, (vectors * new).T).T  # V diag(new) V^-1
    return np.ascontiguousarray(stabilized.real), poles[moved].astype(complex)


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


# ----------------------------------------------------------------- factorization
def _hankel_transposed(a: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Past and future block Hankel matrices, transposed: two (T - 2k + 1, k c) arrays.

    Row j of the past matrix is ``a[j], a[j+1], ..., a[j+k-1]`` flattened (time
    major, channel minor); the future matrix starts at ``a[j+k]``.
    """
    T, c = a.shape
    windows = sliding_window_view(a, 2 * k, axis=0)  # (N, c, 2k)
    rows = windows.transpose(0, 2, 1).reshape(T - 2 * k + 1, 2 * k * c)
    return rows[:, : k * c], rows[:, k * c :]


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


_CHUNK_ENTRIES = 1 << 21
"""Entries of one time chunk of the stacked Hankel matrix (16 MB), see :func:`_hankel_chunks`."""


def _hankel_chunks(pairs: list[tuple[np.ndarray, np.ndarray]], k: int) -> Iterator[np.ndarray]:
    """Row blocks of ``H^T = [U_f | U_p | Y_p | Y_f]`` over all experiments, each C-contiguous.

    Each block has at most ``_CHUNK_ENTRIES / c`` rows (at least c), so the full
    Hankel matrix, ``2 k`` times the data, is never held in memory.
    """
    m, p = pairs[0][0].shape[1], pairs[0][1].shape[1]
    rows = max(2 * k * (m + p), _CHUNK_ENTRIES // (2 * k * (m + p)))
    for u, y in pairs:
        N = u.shape[0] - 2 * k + 1
        for start in range(0, N, rows):  # a loop over chunks of time, each vectorized
            stop = min(N, start + rows)
            up, uf = _hankel_transposed(u[start : stop + 2 * k - 1], k)
            yp, yf = _hankel_transposed(y[start : stop + 2 * k - 1], k)
            yield np.hstack([uf, up, yp, yf])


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


# ------------------------------------------------------------ B, D, x0 regression
_TINY = 1e-150
"""Regressor entries below this magnitude are set to zero. A decaying response (``lam ** t``
over tens of thousands of samples) otherwise ends in subnormal numbers, which make every BLAS
product that touches them about a hundred times slower; the square of ``_TINY`` is still a
normal number, and such entries are far below the rounding of any column they sit in."""


def _flush_tiny(a: np.ndarray) -> np.ndarray:
    """``a`` with entries of magnitude below :data:`_TINY` set to zero (in place, returned)."""
    a[np.abs(a) < _TINY] = 0.0
    return a


@dataclass(frozen=True, eq=False)
class _ModalBasis:
    """Real modal coordinates ``x = M xi`` of A, in which the regressors are first-order filters.

    One real parameter per state: a real pole's mode, or the real and imaginary
    parts of a complex pair's mode (the conjugate partner is implied, because B and
    x0 are real).
    """

    poles: np.ndarray  # (r,) kept poles: real ones and one of each conjugate pair
    CV: np.ndarray  # (p, r) complex: C times the kept eigenvectors
    mode: np.ndarray  # (n,) index into the kept poles of each real parameter
    imag: np.ndarray  # (n,) bool: the parameter is an imaginary part
    factor: np.ndarray  # (n,) 1 for a real pole, 2 or -2 for a pair
    M: np.ndarray  # (n, n) real: original coordinates of the parameters


def _modal_basis(A: np.ndarray, C: np.ndarray, max_condition: float = 1e8) -> _ModalBasis | None:
    """The modal basis of A, or None when A is (nearly) defective."""
    poles, V = np.linalg.eig(A)
    if np.linalg.cond(V) > max_condition:
        return None
    keep = np.flatnonzero(poles.imag >= 0)  # LAPACK returns real poles with exactly zero imaginary part
    if np.count_nonzero(poles.imag > 0) != np.count_nonzero(poles.imag < 0):
        return None
    is_pair = poles[keep].imag > 0
    mode = np.repeat(np.arange(keep.size), np.where(is_pair, 2, 1))
    second = np.zeros(mode.size, dtype=bool)
    second[1:] = mode[1:] == mode[:-1]
    factor = np.where(is_pair[mode], np.where(second, -2.0, 2.0), 1.0)
    Vk = V[:, keep]
    M = np.where(second, Vk[:, mode].imag, Vk[:, mode].real) * factor
    return _ModalBasis(poles[keep], C @ Vk, mode, second, factor, M)


def _modal_signals(basis: _ModalBasis, u: np.ndarray, y: np.ndarray) -> np.ndarray:
    """W (T, n + n m + m + p) = ``[P, S, u, y]``: the real signals every modal regressor combines.

    ``P[t, i]`` is the real or imaginary part (as parameter i is) of ``lam ** t`` for
    the parameter's pole, ``S[t, i m + l]`` the same part of the first-order filter
    ``z[t] = lam z[t-1] + u[t-1, l]``. The regressor row of output q at time t is
    ``W[t] @ K[q]`` with K from :func:`_modal_mixing`.
    """
    T, m = u.shape
    n, r = basis.mode.size, basis.poles.size
    W = np.empty((T, n + n * m + m + y.shape[1]))
    z = np.empty((T, r, m), dtype=complex)
    for j, lam in enumerate(basis.poles):  # one first-order filter per mode (a loop over modes, not time)
        z[:, j, :] = scipy.signal.lfilter([0.0, 1.0], [1.0, -lam], u, axis=0)
    part = basis.imag.astype(int)
    columns = (basis.mode * 2 * m + part)[:, None] + 2 * np.arange(m)  # (i, l) in z viewed as floats
    W[:, n : n + n * m] = z.view(float).reshape(T, 2 * r * m)[:, columns.reshape(-1)]
    # poles ** t by a running product (complex ** int is slow), only while above _TINY
    largest = float(np.abs(basis.poles).max()) if r else 0.0
    stop = T if largest >= 1.0 - 1e-12 else min(T, 2 + int(np.log(_TINY) / np.log(max(largest, _TINY))))
    powers = np.empty((stop, r), dtype=complex)
    powers[0] = 1.0
    if stop > 1:
        np.cumprod(np.broadcast_to(basis.poles, (stop - 1, r)), axis=0, out=powers[1:])
    W[:stop, :n] = powers.view(float)[:, 2 * basis.mode + part]
    W[stop:, :n] = 0.0
    _flush_tiny(W[:, : n + n * m])
    W[:, n + n * m : n + n * m + m] = u
    W[:, n + n * m + m :] = y
    return W


def _modal_mixing(basis: _ModalBasis, m: int, feedthrough: bool) -> np.ndarray:
    """K (p, n + n m + m + p, n + n m [+ p m] + 1): regressor row (t, q) = ``[signals, u, y][t] @ K[q]``.

    Columns: x0 (n), vec B (n m, index ``i m + l``), vec D (p m, index ``q m + l``) and
    the target y[t, q]. For parameter i of a complex pair with ``c = CV[q, mode_i]``:
    ``Re(c w) = c.real w.real - c.imag w.imag`` and ``Im(c w) = c.real w.imag +
    c.imag w.real``, so each column mixes the parameter's own signal and its partner's.
    """
    p = basis.CV.shape[0]
    n = basis.mode.size
    cv = basis.CV[:, basis.mode] * basis.factor  # (p, n)
    Kx = np.zeros((p, n, n))
    i = np.arange(n)
    Kx[:, i, i] = cv.real
    re = np.flatnonzero(~basis.imag[:-1] & basis.imag[1:])  # the real part of a pair, its partner is re + 1
    Kx[:, re + 1, re] = -cv.imag[:, re]
    Kx[:, re, re + 1] = cv.imag[:, re + 1]
    n_theta = n * m + (p * m if feedthrough else 0)
    width = n + n * m + m + p
    K = np.zeros((p, width, n + n_theta + 1))
    K[:, :n, :n] = Kx
    K[:, n : n + n * m, n : n + n * m] = np.einsum("qai,lk->qalik", Kx, np.eye(m)).reshape(p, n * m, n * m)
    q = np.arange(p)
    if feedthrough:
        for l in range(m):  # D[q, l] multiplies u[t, l] in output q only
            K[q, n + n * m + l, n + n * m + q * m + l] = 1.0
    K[q, n + n * m + m + q, -1] = 1.0
    return K


def _sequential_responses(A: np.ndarray, C: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Regressors of x0 (T, p, n) and B (T, p, n, m) by a loop over time steps (any A)."""
    T, m = u.shape
    n = A.shape[0]
    phi_x = np.empty((T, C.shape[0], n))
    phi_b = np.empty((T, C.shape[0], n, m))
    X = np.zeros((n, n, m))
    CAt = C.copy()
    eye = np.eye(n)
    for t in range(T):
        phi_x[t] = CAt
        phi_b[t] = np.einsum("pi,ijl->pjl", C, X)
        X = _flush_tiny(np.einsum("ab,bjl->ajl", A, X) + eye[:, :, None] * u[t][None, None, :])
        CAt = _flush_tiny(CAt @ A)
    return phi_x, phi_b


def _experiment_regressors(
    A: np.ndarray, C: np.ndarray, u: np.ndarray, y: np.ndarray, basis: _ModalBasis | None, feedthrough: bool
) -> np.ndarray:
    """The explicit regressor of one experiment: ``[Phi_x0 (T p, n), Phi_theta (T p, n m [+ p m]), y]``."""
    T, m = u.shape
    p, n = C.shape
    if basis is not None:
        K = _modal_mixing(basis, m, feedthrough)
        return np.einsum("tw,qwc->tqc", _modal_signals(basis, u, y), K).reshape(T * p, -1)
    phi_x, phi_b = _sequential_responses(A, C, u)
    parts = [phi_x.reshape(T * p, n), phi_b.reshape(T * p, n * m)]
    if feedthrough:
        parts.append(np.einsum("tl,pq->tpql", u, np.eye(p)).reshape(T * p, p * m))  # y[t,q] += D[q,l] u[t,l]
    parts.append(y.reshape(-1, 1))
    return np.hstack(parts)


def _gram(X: np.ndarray) -> np.ndarray:
    """X^T X of a tall matrix as one product (numpy sends it to a symmetric BLAS update)."""
    Xc = np.ascontiguousarray(X)
    return Xc.T @ Xc


def _experiment_gram(
    A: np.ndarray, C: np.ndarray, u: np.ndarray, y: np.ndarray, basis: _ModalBasis | None, feedthrough: bool
) -> tuple[np.ndarray, np.ndarray | None]:
    """Gram matrix of :func:`_experiment_regressors` (every block of the normal equations).

    In the modal basis it is ``sum_q K[q]^T (W^T W) K[q]`` with W from
    :func:`_modal_signals`: the Gram of a matrix p times shorter than the regressor,
    which is never formed. Returns ``(Gram, W)``; W is None without a modal basis.
    """
    if basis is None:
        return _gram(_experiment_regressors(A, C, u, y, basis, feedthrough)), None
    K = _modal_mixing(basis, u.shape[1], feedthrough)
    W = _modal_signals(basis, u, y)
    return np.einsum("qwa,wv,qvb->ab", K, _gram(W), K, optimize=True), W


def _pinv_psd(G: np.ndarray) -> np.ndarray:
    """Pseudo-inverse of a small symmetric positive semi-definite matrix."""
    return scipy.linalg.pinvh(G, atol=0.0, rtol=1e-12 * G.shape[0], check_finite=False)


def _solve_normal(grams: list[np.ndarray], n: int) -> tuple[np.ndarray, list] | None:
    """theta from the Schur-complemented normal equations; None when they are too ill-conditioned.

    Each Gram is ``[Phi_x0, Phi_theta, y]^T [Phi_x0, Phi_theta, y]`` of one experiment
    (n initial-state columns first).
    """
    q = grams[0].shape[0] - n - 1
    S = np.zeros((q, q))
    rhs = np.zeros(q)
    eliminated = []
    for G in grams:
        Gxx_inv = _pinv_psd(G[:n, :n])
        Gxt = G[:n, n:-1]
        gx = G[:n, -1]
        S += G[n:-1, n:-1] - Gxt.T @ Gxx_inv @ Gxt
        rhs += G[n:-1, -1] - Gxt.T @ (Gxx_inv @ gx)
        eliminated.append((Gxx_inv, Gxt, gx))
    scale = np.sqrt(np.maximum(np.diag(S), 1e-300))
    try:
        factor = scipy.linalg.cho_factor(S / np.outer(scale, scale), check_finite=False)
    except np.linalg.LinAlgError:
        return None
    diag = np.abs(np.diag(factor[0]))
    if diag.min() < 1e-6 * diag.max():  # condition above ~1e12: use the orthogonal factorization
        return None
    theta = scipy.linalg.cho_solve(factor, rhs / scale, check_finite=False) / scale
    x0 = [Gxx_inv @ (gx - Gxt @ theta) for Gxx_inv, Gxt, gx in eliminated]
    return theta, x0


def _solve_orthogonal(regressors: list[np.ndarray], n: int) -> tuple[np.ndarray, list]:
    """theta by QR-based least squares after projecting out each experiment's x0 columns."""
    reduced_phi, reduced_y = [], []
    for X in regressors:
        Q, _ = np.linalg.qr(X[:, :n])
        reduced_phi.append(X[:, n:-1] - Q @ (Q.T @ X[:, n:-1]))
        reduced_y.append(X[:, -1] - Q @ (Q.T @ X[:, -1]))
    theta, *_ = scipy.linalg.lstsq(
        np.vstack(reduced_phi), np.concatenate(reduced_y), check_finite=False, lapack_driver="gelsy"
    )
    x0 = [
        scipy.linalg.lstsq(
            X[:, :n], X[:, -1] - X[:, n:-1] @ theta, check_finite=False, lapack_driver="gelsy"
        )[0]
        for X in regressors
    ]
    return theta, x0


def _least_squares_bd(
    A: np.ndarray, C: np.ndarray, pairs: list[tuple[np.ndarray, np.ndarray]], feedthrough: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[np.ndarray]]:
    """B (n, m), D (p, m), initial states (E, n) and the fitted outputs, by least squares.

    The unknowns are ``theta = [vec B, vec D]`` (shared) and one x0 per experiment.
    The x0 blocks are eliminated per experiment (Schur complement of the normal
    equations, equilibrated and solved by Cholesky), so the coupled problem has only
    ``n m + p m`` unknowns however many experiments there are. The normal equations
    come from :func:`_experiment_gram` (no T p-row regressor is formed). When they are
    too ill-conditioned (Cholesky pivot ratio below 1e-6) the same problem is solved by
    orthogonal projection and QR least squares on the explicit regressors instead
    (slower, exact in the conditioning).

    The fitted outputs (one (T_i, p) array per experiment, from its estimated x0) are
    the modal signals times the solution, which is the model's simulation written in
    its modal coordinates; without a modal basis they are simulated.
    """
    p, n = C.shape
    m = pairs[0][0].shape[1]
    basis = _modal_basis(A, C)
    grams, signals = zip(*(_experiment_gram(A, C, u, y, basis, feedthrough) for u, y in pairs))
    solved = _solve_normal(list(grams), n)
    if solved is None:
        solved = _solve_orthogonal(
            [_experiment_regressors(A, C, u, y, basis, feedthrough) for u, y in pairs], n
        )
    theta, x0_list = solved
    B = theta[: n * m].reshape(n, m)
    D = theta[n * m :].reshape(p, m) if feedthrough else np.zeros((p, m))
    x0 = np.array(x0_list).reshape(len(pairs), n)
    if basis is None:
        system = StateSpace(A, B, C, D)
        return B, D, x0, [system.simulate(u, x) for (u, _), x in zip(pairs, x0)]
    K = _modal_mixing(basis, m, feedthrough)[:, :-p, :-1]  # signals without y -> x0 and theta columns
    fitted = [
        W[:, :-p] @ np.einsum("qwc,c->wq", K, np.concatenate([xi, theta])) for W, xi in zip(signals, x0)
    ]
    return basis.M @ B, D, x0 @ basis.M.T, fitted


def estimate_initial_state(system: StateSpace, u: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Least-squares initial state of ``system`` for a measured pair.

    Parameters
    ----------
    system
        The model.
    u, y
        Input (T, m) and output (T, p).

    Returns
    -------
    numpy.ndarray
        x0 (n,) minimising ``|y - system.simulate(u, x0)|``.

    Examples
    --------
    >>> import numpy as np
    >>> sys = StateSpace(np.array([[0.5]]), np.array([[1.0]]), np.array([[1.0]]), np.zeros((1, 1)))
    >>> u = np.ones((5, 1))
    >>> np.round(estimate_initial_state(sys, u, sys.simulate(u, np.array([3.0]))), 9).tolist()
    [3.0]
    """
    ((u, y),) = _check_experiments([(u, y)])
    if u.shape[1] != system.n_inputs or y.shape[1] != system.n_outputs:
        raise IdentificationError(
            f"the pair has {u.shape[1]} inputs and {y.shape[1]} outputs, the model {system.n_inputs} and "
            f"{system.n_outputs}"
        )
    n = system.n_states
    basis = _modal_basis(system.A, system.C)
    free = y - system.simulate(u)  # the part of y the initial state has to explain
    phi_x = _experiment_regressors(system.A, system.C, u[:, :0], free, basis, False)
    xi, *_ = scipy.linalg.lstsq(phi_x[:, :n], phi_x[:, -1], check_finite=False)
    return basis.M @ xi if basis is not None else xi


# --------------------------------------------------------------------- results
@dataclass(frozen=True, eq=False)
class SubspaceEstimate:
    """A model of one order with what its identification found.

    Attributes
    ----------
    system
        The identified model (A stable).
    order
        Model order n.
    initial_states
        Estimated initial state of each experiment, shape (E, n).
    reflected_poles
        Poles of the raw estimate that were outside (or on) the unit circle and were
        reflected; empty when A came out stable.
    fit
        NRMSE fit on the training experiments, shape (E, p).
    supported_order
        The suggested order of the identification (the documented rule).
    """

    system: StateSpace
    order: int
    initial_states: np.ndarray
    reflected_poles: np.ndarray
    fit: np.ndarray
    supported_order: int

    @property
    def stabilized(self) -> bool:
        """True when unstable poles were reflected."""
        return self.reflected_poles.size > 0


@dataclass(frozen=True, eq=False)
class SubspaceIdentification:
    """The order-independent part of a PO-MOESP identification: LQ factor and SVD.

    Make it with :meth:`fit`; then :meth:`model` or :meth:`estimate` give models of
    any order without redoing the factorization.

    Attributes
    ----------
    block_rows
        k, the past and future horizons of the Hankel matrices.
    singular_values
        Singular values of ``L32``, descending, shape (k p,): they guide the order.
    max_order
        Highest order the factorization allows (hard limit).
    suggested_order
        The order the data support (see the module's order rule).
    repeat
        How often each pair was tiled.
    feedthrough
        Whether models estimate D by default.
    dt
        Sampling interval given to the models.
    """

    block_rows: int
    singular_values: np.ndarray
    max_order: int
    suggested_order: int
    repeat: int
    feedthrough: bool
    dt: float
    experiment_lengths: tuple[int, ...]
    _basis: np.ndarray
    _pairs: tuple[tuple[np.ndarray, np.ndarray], ...]

    @property
    def n_inputs(self) -> int:
        """Number of inputs m."""
        return self._pairs[0][0].shape[1]

    @property
    def n_outputs(self) -> int:
        """Number of outputs p."""
        return self._pairs[0][1].shape[1]

    @classmethod
    def fit(
        cls,
        experiments: Experiments,
        *,
        block_rows: int | None = None,
        max_order: int | None = None,
        feedthrough: bool = True,
        repeat: int = 1,
        dt: float = 1.0,
        order_tol: float = 1e-6,
    ) -> SubspaceIdentification:
        """Factorize the stacked Hankel matrices of all experiments once.

        Parameters
        ----------
        experiments
            List of ``(u (T_i, m), y (T_i, p))`` pairs, each a separate experiment.
        block_rows
            k; by default :func:`default_block_rows` of ``max_order`` (or of
            :data:`DEFAULT_MAX_ORDER`, clipped to what the data allow).
        max_order
            Highest order you intend to ask for; sizes the default block rows and
            raises here if the data cannot support it.
        feedthrough
            Estimate D (default) or keep it zero.
        repeat
            Tile each pair this many times into one experiment (the poster used 28).
        dt
            Sampling interval of the data (seconds), stored in the models.
        order_tol
            Relative singular value threshold of the order rule.

        Returns
        -------
        SubspaceIdentification

        Raises
        ------
        IdentificationError
            Bad experiments (named), or too little data for the block rows / order:
            the message says how many frames are needed and which ``repeat`` would do.

        Examples
        --------
        >>> import numpy as np
        >>> rng = np.random.default_rng(0)
        >>> true = StateSpace(np.array([[0.9]]), np.array([[1.0]]), np.array([[1.0]]), np.zeros((1, 1)))
        >>> u = rng.standard_normal((400, 1))
        >>> ident = SubspaceIdentification.fit([(u, true.simulate(u))], max_order=1)
        >>> np.round(ident.model(1).poles.real, 6).tolist()
        [0.9]
        """
        pairs = _check_experiments(experiments)
        repeat = int(repeat)
        unique_lengths = [u.shape[0] for u, _ in pairs]
        if repeat != 1:
            pairs = [tile_experiment(u, y, repeat) for u, y in pairs]
        m, p = pairs[0][0].shape[1], pairs[0][1].shape[1]
        lengths = [u.shape[0] for u, _ in pairs]
        k_data = _max_block_rows(lengths, m, p)
        if max_order is not None:
            max_order = int(max_order)
            if max_order < 1:
                raise IdentificationError(f"the model order must be at least 1, got {max_order}")
            k_need, frames, rep = _needed(max_order, unique_lengths, m, p)
            if k_data < k_need or _order_limit(lengths, k_data, m, p) < max_order:
                raise IdentificationError(
                    f"order {max_order} with {m} inputs and {p} outputs needs at least {k_need} block rows, "
                    f"hence at least {frames} frames over {len(pairs)} experiment(s) (each at least "
                    f"{2 * k_need} frames); the data have {sum(lengths)} frames (shortest {min(lengths)}). "
                    f"Add experiments, lower the order, or repeat each pair (repeat={rep * repeat})"
                )
        if block_rows is None:
            target = default_block_rows(max_order if max_order is not None else DEFAULT_MAX_ORDER, p)
            k = min(target, k_data)
            if k < 2:
                raise IdentificationError(
                    f"too little data: {sum(lengths)} frames (shortest experiment {min(lengths)}) with "
                    f"{m} inputs and {p} outputs do not fill even 2 block rows; give at least "
                    f"{4 * (m + p) + 3 * len(pairs)} frames or repeat each pair (repeat=K)"
                )
        else:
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
        L = _triangular_factor(pairs, k)
        km, kz = k * m, k * (m + p)
        L32 = L[km + kz :, km : km + kz]
        U, s, _ = scipy.linalg.svd(L32, full_matrices=False, check_finite=False)
        n_max = min(_order_limit(lengths, k, m, p), s.size)
        k_unique = min(_max_block_rows(unique_lengths, m, p), k)
        n_data = min(n_max, _order_limit(unique_lengths, k_unique, m, p)) if k_unique >= 2 else 0
        suggested = _suggest_order(s, n_data, order_tol)
        U.setflags(write=False)
        s.setflags(write=False)
        frozen = []
        for u, y in pairs:
            u.setflags(write=False)
            y.setflags(write=False)
            frozen.append((u, y))
        return cls(
            block_rows=k,
            singular_values=s,
            max_order=n_max,
            suggested_order=suggested,
            repeat=repeat,
            feedthrough=bool(feedthrough),
            dt=float(dt),
            experiment_lengths=tuple(lengths),
            _basis=U,
            _pairs=tuple(frozen),
        )

    def _order(self, order: int | None) -> int:
        if order is None:
            return self.suggested_order
        order = int(order)
        if order < 1:
            raise IdentificationError(f"the model order must be at least 1, got {order}")
        if order > self.max_order:
            m, p = self.n_inputs, self.n_outputs
            k, frames, rep = _needed(order, self.experiment_lengths, m, p)
            raise IdentificationError(
                f"order {order} is above the limit {self.max_order} of this factorization (block rows "
                f"{self.block_rows}, {sum(self.experiment_lengths)} frames); it needs {k} block rows and at "
                f"least {frames} frames: fit again with more data, block_rows={k}, or "
                f"repeat={rep * self.repeat}"
            )
        if order > self.suggested_order:
            warnings.warn(
                f"order {order} exceeds what the data support (suggested order {self.suggested_order}: "
                f"singular values and {sum(self.experiment_lengths) // self.repeat} distinct frames); "
                f"the model will fit the training data closely and may not generalize",
                OrderWarning,
                stacklevel=3,
            )
        return order

    def estimate(self, order: int | None = None, *, feedthrough: bool | None = None) -> SubspaceEstimate:
        """A model of the given order, with initial states, fit and stabilization record.

        Parameters
        ----------
        order
            Model order n (default: :attr:`suggested_order`).
        feedthrough
            Override the identification's ``feedthrough`` setting.

        Returns
        -------
        SubspaceEstimate

        Warns
        -----
        OrderWarning
            The order is above :attr:`suggested_order`.
        StabilizationWarning
            Unstable poles were reflected into the unit circle.
        """
        n = self._order(order)
        p = self.n_outputs
        gamma = self._basis[:, :n] * np.sqrt(self.singular_values[:n])
        C = gamma[:p].copy()
        A, *_ = scipy.linalg.lstsq(gamma[:-p], gamma[p:], check_finite=False)
        A, moved = reflect_unstable_poles(A)
        if moved.size:
            warnings.warn(
                f"the order-{n} estimate had {moved.size} pole(s) outside the unit circle (largest |pole| "
                f"{np.max(np.abs(moved)):.4f}); they were reflected to 1/conj(pole) so the model is stable",
                StabilizationWarning,
                stacklevel=2,
            )
        use_d = self.feedthrough if feedthrough is None else bool(feedthrough)
        pairs = list(self._pairs)
        B, D, x0, fitted = _least_squares_bd(A, C, pairs, use_d)
        system = StateSpace(A, B, C, D, dt=self.dt)
        fit = np.array([nrmse_fit(y, y_hat) for (_, y), y_hat in zip(pairs, fitted)])
        x0.setflags(write=False)
        fit.setflags(write=False)
        return SubspaceEstimate(
            system=system,
            order=n,
            initial_states=x0,
            reflected_poles=moved,
            fit=fit,
            supported_order=self.suggested_order,
        )

    def model(self, order: int | None = None, *, feedthrough: bool | None = None) -> StateSpace:
        """The state-space model of the given order (see :meth:`estimate`)."""
        return self.estimate(order, feedthrough=feedthrough).system


def identify(
    experiments: Experiments,
    order: int | None = None,
    *,
    block_rows: int | None = None,
    feedthrough: bool = True,
    repeat: int = 1,
    dt: float = 1.0,
) -> SubspaceEstimate:
    """Identify a state-space model in one call (fit, then estimate at ``order``).

    Parameters
    ----------
    experiments
        List of ``(u (T_i, m), y (T_i, p))`` pairs.
    order
        Model order (None: the suggested order).
    block_rows, feedthrough, repeat, dt
        As in :meth:`SubspaceIdentification.fit`.

    Returns
    -------
    SubspaceEstimate

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(1)
    >>> true = StateSpace(np.array([[0.8, 0.2], [0.0, 0.5]]), np.ones((2, 1)), np.array([[1.0, 0.0]]),
    ...                   np.zeros((1, 1)))
    >>> u = rng.standard_normal((300, 1))
    >>> est = identify([(u, true.simulate(u))], order=2)
    >>> np.round(np.sort(est.system.poles.real), 6).tolist()
    [0.5, 0.8]
    """
    ident = SubspaceIdentification.fit(
        experiments, block_rows=block_rows, max_order=order, feedthrough=feedthrough, repeat=repeat, dt=dt
    )
    return ident.estimate(order)
