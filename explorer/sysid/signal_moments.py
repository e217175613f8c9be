"""B and D of fits that share A, C and experiments, each in its own coordinates: no new pass over the data.

With A and C fixed, the normal equations of :func:`~explorer.sysid.equilibrium.equilibrium_bd`
are sums over the frames of products of the real signals ``w = [filtered deviations, u[0],
u]`` and the outputs (:func:`~explorer.sysid.equilibrium._normal_equations_modal`). An
experiment whose frames are mapped to ``[u', y'] = W [u, y] + b`` has signals that follow
from the original's: the filters are linear and see only deviations ``u - u[0]``, so each
filtered block maps by W's input block alone, the first input and the input by it and b.
So :meth:`SignalMoments.of` each experiment once (the Gram matrix of ``[w, y, 1]``),
:meth:`SignalMoments.mapped` into each fit's coordinates, and
:func:`equilibrium_bd_from_moments` gives the fit's B and D. The translator's guard uses this
for its left-out fits (docs/notes/translator_and_guard.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from explorer.sysid.equilibrium import (
    SignalLayout,
    _batches,
    _eigenbasis,
    _mixing,
    _normal_equations,
    _signals,
    solve_bd,
)
from explorer.threads import limit_blas_threads

__all__ = ["SignalMoments", "equilibrium_bd_from_moments"]


@dataclass(frozen=True, eq=False)
class SignalMoments:
    """``sum_t z_t z_t^T`` over the frames of some experiments, ``z = [w, y, 1]``: w the distinct
    signals of ``layout`` (:class:`~explorer.sysid.equilibrium.SignalLayout`) for the state
    matrix ``A``, y the p outputs.

    Attributes
    ----------
    gram
        (d + p + 1, d + p + 1).
    A
        The state matrix the signals are filtered with.
    layout
        The signals' layout (the poles of A and the input count m).
    vectors
        Eigenvectors of A (``A = V diag(poles) V^-1``).
    """

    gram: np.ndarray
    A: np.ndarray
    layout: SignalLayout
    vectors: np.ndarray

    @property
    def n_outputs(self) -> int:
        """p."""
        return self.gram.shape[0] - self.layout.width - 1

    @classmethod
    def of(
        cls,
        A: np.ndarray,
        experiments: Sequence[tuple[np.ndarray, np.ndarray]],
        like: SignalMoments | None = None,
    ) -> SignalMoments | None:
        """The moments of ``experiments`` (``(u (T, m), y (T, p))`` each) for state matrix A.

        None when A is (nearly) defective (no eigenbasis: the fit then needs the regressors).
        ``like``: moments for the same A, whose eigenbasis is then taken as it is. Experiments
        of similar lengths are filtered together (zero-padded to the longest, as
        :func:`~explorer.sysid.equilibrium.equilibrium_bd` batches them).
        """
        if like is not None and not np.array_equal(like.A, A):
            raise ValueError("like holds the moments of another state matrix")
        eigen = _eigenbasis(A) if like is None else (like.layout.poles, like.vectors)
        if eigen is None:
            return None
        layout = SignalLayout.of(eigen[0], experiments[0][0].shape[1])
        lengths = [u.shape[0] for u, _ in experiments]
        gram = 0.0
        for batch in _batches(lengths, layout.width):
            signals, outputs = _signals(layout, [experiments[e] for e in batch])
            frames = np.zeros((signals.shape[0], 1))
            T = max(lengths[e] for e in batch)
            for row, e in enumerate(batch):  # rows (frame, experiment); padding rows stay 0
                frames[row * T : row * T + lengths[e]] = 1.0
            z = np.hstack([signals, outputs, frames])
            gram = gram + z.T @ z
        return cls(gram, A, layout, eigen[1])

    def mapped(self, W: np.ndarray, b: np.ndarray) -> SignalMoments:
        """The moments with every frame's ``[u, y]`` mapped to ``W [u, y] + b``.

        W is (m + p, m + p), its new inputs from the inputs alone (``W[:m, m:] == 0``, a
        renormalization); the result is ``P G P^T`` for the map P of ``z`` (no pass over the
        frames). It is exact up to a rounding of about ``eps |b|^2 / spread^2`` relative (the
        offsets' squares cancel in the normal equations): the guard's renormalizations, with
        scales and offsets of order 1, agree with the mapped experiments to 1e-12.
        """
        m, f, d, p = self.layout.n_inputs, self.layout.filtered, self.layout.width, self.n_outputs
        if np.shape(W) != (m + p, m + p) or np.shape(b) != (m + p,):
            raise ValueError(
                f"the map is {np.shape(W)} + {np.shape(b)}; these moments need ({m + p}, {m + p})"
            )
        if np.any(W[:m, m:]):
            raise ValueError(
                "the mapped inputs depend on the outputs: their filters are not the inputs' filters mapped"
            )
        W_uu = W[:m, :m]
        P = np.zeros_like(self.gram)
        for first in range(0, f, m):  # a filtered block sees deviations: W's input block alone
            P[first : first + m, first : first + m] = W_uu
        levels = np.r_[f : f + m]  # the first input: the input block and its offset
        P[np.ix_(levels, levels)] = W_uu
        P[levels, -1] = b[:m]
        frame = np.r_[f + m : d + p]  # [u, y] at the frame
        P[np.ix_(frame, frame)] = W
        P[frame, -1] = b
        P[-1, -1] = 1.0
        return SignalMoments(P @ self.gram @ P.T, self.A, self.layout, self.vectors)

    @classmethod
    def total(cls, moments: Sequence[SignalMoments]) -> SignalMoments:
        """The moments of the experiments together (one A, one m and p): the sums of theirs."""
        if not moments:
            raise ValueError("no moments to sum")
        first = moments[0]
        for item in moments[1:]:
            if not np.array_equal(item.A, first.A):
                raise ValueError("the moments are for different state matrices")
            if item.gram.shape != first.gram.shape or item.layout.n_inputs != first.layout.n_inputs:
                raise ValueError("the moments are for different numbers of inputs or outputs")
        return cls(np.sum([item.gram for item in moments], axis=0), first.A, first.layout, first.vectors)


@limit_blas_threads
def equilibrium_bd_from_moments(
    C: np.ndarray, moments: SignalMoments, feedthrough: bool = True, ridge: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`~explorer.sysid.equilibrium.equilibrium_bd` of the experiments of ``moments``,
    from their moments alone.

    Parameters
    ----------
    C
        Output matrix, (p, n) for the moments' A (n, n) and p outputs.
    moments
        :class:`SignalMoments` of the experiments, in the coordinates of the fit.
    feedthrough, ridge
        As in :func:`~explorer.sysid.equilibrium.equilibrium_bd`.

    Returns
    -------
    (B, D)
        As :func:`~explorer.sysid.equilibrium.solve_bd` returns them.
    """
    A, layout, d, p = moments.A, moments.layout, moments.layout.width, moments.n_outputs
    if C.shape != (p, A.shape[0]):
        raise ValueError(
            f"C is {C.shape}; these moments of {p} outputs and {A.shape[0]} states need ({p}, {A.shape[0]})"
        )
    K = _mixing(A, C, moments.vectors, layout, feedthrough)
    gram, rhs = _normal_equations(K, moments.gram[:d, :d], moments.gram[:d, d : d + p])
    return solve_bd(gram, rhs, A.shape[0], layout.n_inputs, p, ridge)
