"""B and D for a translation model that starts at equilibrium.

A new adult motion has no child partner, so its translation cannot start from an
estimated initial state; it starts from the equilibrium of the first input frame,
``x0 = (I - A)^-1 B u[0]`` (no start-up transient). The identification's B and D
were fitted with a free initial state per experiment, which may carry part of the
signal (a slow mode's offset) that is then missing at translation. Refitting B and
D with the initial state *tied* to the equilibrium keeps training and translation
consistent. The output stays linear in (B, D):

    y[t] = C (I - A)^-1 B u[0] + C sum_{s<t} A^(t-1-s) B (u[s] - u[0]) + D u[t]

so one least squares over all experiments gives them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from explorer.sysid.input_matrices import _flush_tiny, _mode_filter
from explorer.sysid.statespace import _eigenbasis
from explorer.threads import limit_blas_threads

__all__ = ["SignalLayout", "equilibrium_bd", "limit_poles", "pole_limit", "solve_bd"]


def _markov(A: np.ndarray, C: np.ndarray, T: int) -> np.ndarray:
    """Markov matrices ``C A^t`` for t < T, shape (T, p, n), by doubling (log2 T products, no loop over t).

    Block ``[L, 2L)`` is block ``[0, L)`` times ``A^L``; entries below
    :data:`~explorer.sysid.input_matrices._TINY` are set to zero (no subnormal numbers).
    """
    p, n = C.shape
    markov = np.empty((T, p, n))
    markov[0] = C
    power = A.copy()  # A^filled
    filled = 1
    while filled < T:  # log2(T) rounds, each one product
        step = min(filled, T - filled)  # step < filled only in the last round
        _flush_tiny(np.matmul(markov[:step], power, out=markov[filled : filled + step]))
        filled += step
        power = _flush_tiny(power @ power)
    return markov


def _responses_fft(A: np.ndarray, C: np.ndarray, deviation: np.ndarray) -> np.ndarray:
    """``resp[t, q, i, j] = sum_{s<t} (C A^(t-1-s))[q, i] deviation[s, j]`` by FFT (any A), (T, p, n, m)."""
    from scipy.signal import fftconvolve  # scipy.signal takes 0.8 s to import: only when fitting

    T, m = deviation.shape
    p, n = C.shape
    resp = np.zeros((T, p, n, m))
    if T > 1:
        markov = _markov(A, C, T - 1)
        full = fftconvolve(markov[:, :, :, None], deviation[: T - 1, None, None, :], axes=0)
        resp[1:] = full[: T - 1]
    return resp


def _responses_modal(
    A: np.ndarray, C: np.ndarray, deviation: np.ndarray, max_condition: float = 1e8
) -> np.ndarray | None:
    """The responses of :func:`_responses_fft` in the eigenbasis of A, or None when A is (nearly) defective.

    With ``A = V diag(lam) V^-1``, ``C A^r e_i = sum_l (C V)[:, l] lam_l^r V^-1[l, i]``,
    so every response mixes the first-order filters ``z_l[t] = lam_l z_l[t-1] +
    deviation[t-1]`` (one ``lfilter`` per pole, a loop over poles, not time).
    """
    from scipy.signal import lfilter  # scipy.signal takes 0.8 s to import: only when fitting

    poles, V = np.linalg.eig(A)
    if not np.linalg.cond(V) <= max_condition:
        return None
    T, m = deviation.shape
    z = np.empty((T, poles.size, m), dtype=complex)
    for l, lam in enumerate(poles):
        z[:, l, :] = lfilter([0.0, 1.0], [1.0, -lam], deviation, axis=0)
    CV = C @ V
    V_inv = np.linalg.inv(V)
    resp = np.einsum("ql,tlj,li->tqij", CV, z, V_inv, optimize=True).real
    return _flush_tiny(np.ascontiguousarray(resp))


def _normal_equations_modal(
    A: np.ndarray,
    C: np.ndarray,
    experiments: Sequence[tuple[np.ndarray, np.ndarray]],
    feedthrough: bool,
    max_condition: float = 1e8,
    eigen: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray] | None:
    """``(phi^T phi, phi^T y)`` of :func:`_regressors`, summed over the experiments, without
    forming phi; None when A is (nearly) defective.

    The regressor row of output q at time t is ``w[t] @ K[q]`` with the real signals
    ``w[t] = [Re z[t], Im z[t], u[0], u[t]]`` (z the first-order filters of
    :func:`_responses_modal`, ``(n, m)`` each, by
    :func:`explorer.sysid.input_matrices._mode_filter`): ``Re(a z) = Re a Re z - Im a Im
    z`` for the mixing ``a[q, l, i] = (C V)[q, l] V^-1[l, i]``, the experiment's first
    input (constant over its frames) carries the equilibrium part and u the feedthrough.
    K (:func:`_mixing`) is then the same for every experiment, and the normal equations are
    ``sum_q K[q]^T (w^T w) K[q]`` with the Gram of the signals of all experiments stacked
    (:func:`_signals`): one product for all of them, formed from the distinct signals only.
    ``eigen`` is :func:`_eigenbasis` of A when the caller already has it.
    """
    if eigen is None:
        eigen = _eigenbasis(A, max_condition)
        if eigen is None:
            return None
    layout = SignalLayout.of(eigen[0], experiments[0][0].shape[1])
    signals, outputs = _signals(layout, experiments)
    return _normal_equations(
        _mixing(A, C, eigen[1], layout, feedthrough), signals.T @ signals, signals.T @ outputs
    )


@dataclass(frozen=True, eq=False)
class SignalLayout:
    """Which real signals of :func:`_normal_equations_modal` are distinct, for the poles of A.

    A conjugate pair shares its filters, a real pole has no imaginary part: the distinct
    signals are :attr:`filtered` signals in blocks of m channels (the real or imaginary part
    of one pole's filter), then the first input and the input (m each).

    Attributes
    ----------
    poles
        The poles of A, as LAPACK lists them (conjugates together).
    n_inputs
        m.
    source, sign
        Column f of the full layout ``w = [Re z, Im z, u[0], u]`` (``2 n m + 2 m`` columns)
        is ``sign[f]`` times distinct signal ``source[f]``.
    """

    poles: np.ndarray
    n_inputs: int
    source: np.ndarray
    sign: np.ndarray

    @classmethod
    def of(cls, poles: np.ndarray, m: int) -> SignalLayout:
        """The layout for ``poles`` (as LAPACK lists them: conjugates together) and m inputs."""
        n = poles.size
        width = 2 * n * m + 2 * m
        source, sign = np.zeros(width, dtype=int), np.ones(width)
        d = 0
        for l, lam in enumerate(poles):
            re = np.arange(l * m, (l + 1) * m)
            im = n * m + re
            if l and lam.imag != 0 and lam == np.conj(poles[l - 1]):
                source[re], source[im], sign[im] = source[re - m], source[im - m], -1.0
                continue
            source[re], d = np.arange(d, d + m), d + m
            if lam.imag == 0:
                sign[im] = 0.0
            else:
                source[im], d = np.arange(d, d + m), d + m
        source[2 * n * m :] = np.arange(d, d + 2 * m)
        return cls(poles, m, source, sign)

    @property
    def filtered(self) -> int:
        """Number of distinct filtered signals (``m`` per block)."""
        return int(self.source[2 * self.poles.size * self.n_inputs])

    @property
    def width(self) -> int:
        """Number of distinct signals: the filtered ones, the first input and the input."""
        return self.filtered + 2 * self.n_inputs


def _signals(
    layout: SignalLayout, experiments: Sequence[tuple[np.ndarray, np.ndarray]]
) -> tuple[np.ndarray, np.ndarray]:
    """The distinct signals (T E, d) of ``layout`` and the outputs (T E, p) of every experiment,
    rows (frame, experiment); experiments shorter than the longest are zero-padded at the end
    (padding after an experiment does not reach its frames, and its rows are zero)."""
    m, n, d = layout.n_inputs, layout.poles.size, layout.width
    p = experiments[0][1].shape[1]
    lengths = [u.shape[0] for u, _ in experiments]
    E, T = len(experiments), max(lengths)
    # deviations u - u[0] of every experiment side by side, column e + E j for channel j of
    # experiment e: the order in which a column-major (T, E, m) block of the signals is a
    # (T, E m) matrix, so the filters write into the signals directly (no copy of their parts)
    deviation = np.zeros((T, E, m), order="F")
    for e, (u, _) in enumerate(experiments):
        deviation[: lengths[e], e] = u - u[0]
    deviation = deviation.reshape(T, E * m, order="F")
    signals = np.empty((T, E, d), order="F")
    part = lambda first: signals[:, :, first : first + m].reshape(T, E * m, order="F")  # noqa: E731
    for l, lam in enumerate(layout.poles):  # one filter per distinct pole (a loop over poles, not time)
        if l and lam.imag != 0 and lam == np.conj(layout.poles[l - 1]):
            continue
        real = part(layout.source[l * m])
        imag = part(layout.source[(n + l) * m]) if lam.imag != 0 else None
        _mode_filter(complex(lam), deviation, (real, imag))
        _flush_tiny(real)
        if imag is not None:
            _flush_tiny(imag)
    f = layout.filtered
    outputs = np.zeros((T, E, p), order="F")
    for e, (u, y) in enumerate(experiments):
        signals[:, e, f : f + m] = u[0]
        signals[: lengths[e], e, f + m :] = u
        signals[lengths[e] :, e, :] = 0.0  # padding: rows that are no frame
        outputs[: lengths[e], e] = y
    return signals.reshape(T * E, d, order="F"), outputs.reshape(T * E, p, order="F")


def _mixing(
    A: np.ndarray, C: np.ndarray, V: np.ndarray, layout: SignalLayout, feedthrough: bool
) -> np.ndarray:
    """K (p, d, n_theta): output q's regressor row is ``w @ K[q]`` for the distinct signals w of
    ``layout`` and theta = [vec(B) (row-major n x m), vec(D) (p x m)]; V the eigenvectors of A."""
    m, n, p = layout.n_inputs, A.shape[0], C.shape[0]
    width = 2 * n * m + 2 * m
    fold = np.zeros((layout.width, width))
    fold[layout.source, np.arange(width)] = layout.sign
    mixing = (C @ V)[:, :, None] * np.linalg.inv(V)[None, :, :]  # (p, n poles l, n states i)
    steady = C @ np.linalg.solve(np.eye(n) - A, np.eye(n))  # C (I - A)^-1, (p, n)
    n_theta = n * m + (p * m if feedthrough else 0)
    K = np.zeros((p, width, n_theta))
    eye_m = np.eye(m)
    # B column i m + j takes Re a[q, l, i] from Re z[l, j] and -Im a[q, l, i] from Im z[l, j]
    spread = lambda a: np.einsum("qli,jk->qljik", a, eye_m).reshape(p, n * m, n * m)  # noqa: E731
    K[:, : n * m, : n * m] = spread(mixing.real)
    K[:, n * m : 2 * n * m, : n * m] = -spread(mixing.imag)
    # B column i m + j takes steady[q, i] from the first input's channel j: the equilibrium part
    K[:, 2 * n * m : 2 * n * m + m, : n * m] = np.einsum("qi,jk->qjik", steady, eye_m).reshape(p, m, n * m)
    if feedthrough:
        q = np.arange(p)
        for l in range(m):  # D[q, l] multiplies u[t, l] in output q only
            K[q, 2 * n * m + m + l, n * m + q * m + l] = 1.0
    return np.matmul(fold, K)  # the mixing of the distinct signals


def _normal_equations(
    K: np.ndarray, signal_gram: np.ndarray, signal_outputs: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``(phi^T phi, phi^T y)`` from the mixing K (:func:`_mixing`), ``w^T w`` (d, d) and ``w^T y`` (d, p)."""
    n_theta = K.shape[2]
    # sum_q K[q]^T (w^T w) K[q] as one product over (q, d): no einsum path search per call
    products = np.matmul(signal_gram, K)
    gram = K.reshape(-1, n_theta).T @ products.reshape(-1, n_theta)
    return gram, np.einsum("qda,dq->a", K, signal_outputs)


def _regressors(A: np.ndarray, C: np.ndarray, u: np.ndarray, feedthrough: bool) -> np.ndarray:
    """Columns d y / d theta for theta = [vec(B) (row-major n x m), vec(D) (p x m)], shape (T p, k).

    The response to ``B = E_ij`` is ``C A^(t-1-s) e_i`` convolved with ``u_j - u_j[0]``
    plus the equilibrium part ``C (I - A)^-1 e_i u_j[0]``: all (i, j) at once, by
    first-order filters in the eigenbasis of A (:func:`_responses_modal`), or by FFT
    convolution with the Markov matrices when A's eigenvectors are ill-conditioned.
    """
    n, m = A.shape[0], u.shape[1]
    p = C.shape[0]
    T = u.shape[0]
    deviation = u - u[0]
    resp = _responses_modal(A, C, deviation)
    if resp is None:
        resp = _responses_fft(A, C, deviation)
    steady = C @ np.linalg.solve(np.eye(n) - A, np.eye(n))  # C (I - A)^-1, (p, n)
    resp += steady[None, :, :, None] * u[0][None, None, None, :]
    blocks = [resp.reshape(T * p, n * m)]
    if feedthrough:
        d_cols = np.einsum("tj,pq->tpqj", u, np.eye(p)).reshape(T * p, p * m)
        blocks.append(d_cols)
    return np.hstack(blocks)


@limit_blas_threads
def equilibrium_bd(
    A: np.ndarray,
    C: np.ndarray,
    experiments: Sequence[tuple[np.ndarray, np.ndarray]],
    feedthrough: bool = True,
    ridge: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares B and D with every experiment starting at the equilibrium of its first input.

    Parameters
    ----------
    A, C
        State and output matrices (from the subspace step), shapes (n, n) and (p, n).
    experiments
        ``(u (T_i, m), y (T_i, p))`` pairs.
    feedthrough
        Estimate D; otherwise D = 0.
    ridge
        Shrinkage of (B, D) toward zero, relative to the mean diagonal of the normal
        equations: ``(G + ridge * trace(G) / k * I) theta = r``. With residual models
        zero is statistics mapping, so the ridge pulls toward the best simple baseline.

    Returns
    -------
    B : numpy.ndarray
        Shape (n, m).
    D : numpy.ndarray
        Shape (p, m).
    """
    n = A.shape[0]
    p = C.shape[0]
    m = experiments[0][0].shape[1]
    experiments = [(np.asarray(u, float), np.asarray(y, float)) for u, y in experiments]
    eigen = _eigenbasis(A)
    if eigen is not None:  # the experiments in batches of similar lengths
        normals = [
            _normal_equations_modal(A, C, [experiments[e] for e in batch], feedthrough, eigen=eigen)
            for batch in _batches([u.shape[0] for u, _ in experiments], 2 * (n + 1) * m)
        ]
        gram, rhs = sum(g for g, _ in normals), sum(r for _, r in normals)
    else:  # no eigenbasis: the explicit regressors (FFT convolutions), one experiment at a time
        phis = [(_regressors(A, C, u, feedthrough), y) for u, y in experiments]
        gram = sum(phi.T @ phi for phi, _ in phis)
        rhs = sum(phi.T @ y.reshape(-1) for phi, y in phis)
    return solve_bd(gram, rhs, n, m, p, ridge)


def solve_bd(
    gram: np.ndarray, rhs: np.ndarray, n: int, m: int, p: int, ridge: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """B and D from the normal equations of :func:`equilibrium_bd`.

    Parameters
    ----------
    gram, rhs
        ``phi^T phi`` and ``phi^T y`` for theta = [vec(B) (row-major n x m), vec(D) (p x m)];
        without feedthrough theta (and ``rhs``) has B's ``n m`` entries alone.
    n, m, p
        States, inputs, outputs.
    ridge
        As in :func:`equilibrium_bd`.

    Returns
    -------
    B : numpy.ndarray
        Shape (n, m).
    D : numpy.ndarray
        Shape (p, m), zero without feedthrough.
    """
    scale = np.trace(gram) / gram.shape[0]
    shrink = max(float(ridge), 1e-12) * scale
    theta = scipy.linalg.solve(gram + shrink * np.eye(gram.shape[0]), rhs, assume_a="pos")
    B = theta[: n * m].reshape(n, m)
    D = theta[n * m :].reshape(p, m) if theta.size > n * m else np.zeros((p, m))
    return B, D


_BATCH_ENTRIES = 1 << 22
"""Most signal entries (frames x experiments x signals, 32 MB) of one batch of experiments
filtered together by :func:`_normal_equations_modal`."""

_MAX_PADDING = 2.0
"""Most padded frames of a batch per frame of its experiments: at most half of what is filtered is
padding. The translator's 4 Xia pairs (79-327 frames) make one batch: 0.8 ms a refit of B and D
against 1.9 ms one experiment at a time (1.1 ms with batches padded by at most 1.25)."""


def _batches(lengths: Sequence[int], width: int) -> list[list[int]]:
    """The experiments (indices, longest first) in batches for :func:`_normal_equations_modal`:
    each padded to its longest by at most :data:`_MAX_PADDING`, and within :data:`_BATCH_ENTRIES`
    for ``width`` signals per frame."""
    batches: list[list[int]] = []
    for e in sorted(range(len(lengths)), key=lambda i: -lengths[i]):
        batch = batches[-1] if batches else []
        frames = sum(lengths[i] for i in batch) + lengths[e]
        padded = (lengths[batch[0]] if batch else lengths[e]) * (len(batch) + 1)
        if batch and padded <= _MAX_PADDING * frames and padded * width <= _BATCH_ENTRIES:
            batch.append(e)
        else:
            batches.append([e])
    return batches


def pole_limit(max_time_constant: float, fps: float) -> float:
    """Largest pole magnitude allowed for a time constant of ``max_time_constant`` seconds."""
    return float(np.exp(-1.0 / (max_time_constant * fps)))


def limit_poles(A: np.ndarray, radius: float) -> np.ndarray:
    """A with every pole of magnitude above ``radius`` pulled in to ``radius`` (same angle).

    A pole at 0.9999 (a time constant of minutes) makes the model an integrator: its
    equilibrium gain ``(I - A)^-1`` is 10^4, so a new input that differs a little from
    the training ones drifts without bound. Translation needs no memory longer than a
    movement, so poles are limited. Falls back to scaling the whole of A when its
    eigenvectors are ill-conditioned.
    """
    values, vectors = np.linalg.eig(A)
    magnitude = np.abs(values)
    if np.all(magnitude <= radius):
        return A
    if np.linalg.cond(vectors) > 1e8:
        return A * (radius / magnitude.max())
    limited = values * np.minimum(1.0, radius / np.maximum(magnitude, 1e-300))
    return np.real(vectors @ np.diag(limited) @ np.linalg.inv(vectors))
