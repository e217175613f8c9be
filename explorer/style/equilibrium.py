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

import numpy as np
import scipy.linalg

__all__ = ["equilibrium_bd", "limit_poles", "pole_limit"]


def _regressors(A: np.ndarray, C: np.ndarray, u: np.ndarray, feedthrough: bool) -> np.ndarray:
    """Columns d y / d theta for theta = [vec(B) (row-major n x m), vec(D) (p x m)], shape (T p, k).

    The response to ``B = E_ij`` is ``C A^(t-1-s) e_i`` convolved with ``u_j - u_j[0]``
    plus the equilibrium part ``C (I - A)^-1 e_i u_j[0]``: the Markov matrices
    ``C A^k`` are built once and the convolutions done by FFT, all (i, j) at once.
    """
    from scipy.signal import fftconvolve  # scipy.signal takes 0.8 s to import: only when fitting

    n, m = A.shape[0], u.shape[1]
    p = C.shape[0]
    T = u.shape[0]
    markov = np.empty((T, p, n))
    markov[0] = C
    for k in range(1, T):
        np.dot(markov[k - 1], A, out=markov[k])
    deviation = u - u[0]
    resp = np.zeros((T, p, n, m))
    if T > 1:
        full = fftconvolve(markov[: T - 1, :, :, None], deviation[: T - 1, None, None, :], axes=0)
        resp[1:] = full[: T - 1]
    steady = C @ np.linalg.solve(np.eye(n) - A, np.eye(n))  # C (I - A)^-1, (p, n)
    resp += steady[None, :, :, None] * u[0][None, None, None, :]
    blocks = [resp.reshape(T * p, n * m)]
    if feedthrough:
        d_cols = np.einsum("tj,pq->tpqj", u, np.eye(p)).reshape(T * p, p * m)
        blocks.append(d_cols)
    return np.hstack(blocks)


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
    gram = None
    rhs = None
    for u, y in experiments:
        phi = _regressors(A, C, np.asarray(u, float), feedthrough)
        g, r = phi.T @ phi, phi.T @ np.asarray(y, float).reshape(-1)
        gram = g if gram is None else gram + g
        rhs = r if rhs is None else rhs + r
    scale = np.trace(gram) / gram.shape[0]
    shrink = max(float(ridge), 1e-12) * scale
    theta = scipy.linalg.solve(gram + shrink * np.eye(gram.shape[0]), rhs, assume_a="pos")
    B = theta[: n * m].reshape(n, m)
    D = theta[n * m :].reshape(p, m) if feedthrough else np.zeros((p, m))
    return B, D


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
