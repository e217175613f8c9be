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
    signals of ``layout`` (:class:`~explorer.sysid.equilibrium.SignalLayout`, for the poles of
    A with eigenvectors ``vectors``), y the p outputs.

    Attributes
    ----------
    gram
        (d + p + 1, d + p + 1).
    layout
        The signals' layout.
    vectors
        Eigenvectors of A (``A = V diag(poles) V^-1``).
    """

    gram: np.ndarray
    layout: SignalLayout
    vectors: np.ndarray

    @classmethod
    def of(
        cls,
        A: np.ndarray,
        experiments: Sequence[tuple[np.ndarray, np.ndarray]],
        like: SignalMoments | None = None,
    ) -> SignalMoments | None:
        """The moments of ``experiments`` (``(u (T, m), y (T, p))`` each) for state matrix A;
        None when A is (nearly) defective (no eigenbasis: the fit then needs the regressors).
        ``like``: moments for the same A, whose eigenbasis is then taken as it is."""
        eigen = _eigenbasis(A) if like is None else (like.layout.poles, like.vectors)
        if eigen is None:
            return None
        layout = SignalLayout.of(eigen[0], experiments[0][0].shape[1])
        signals, outputs = _signals(layout, experiments)
        frames = np.zeros((signals.shape[0], 1))
        T = max(u.shape[0] for u, _ in experiments)
        for e, (u, _) in enumerate(experiments):  # rows (frame, experiment); padding rows stay 0
            frames[e * T : e * T + u.shape[0]] = 1.0
        z = np.hstack([signals, outputs, frames])
        return cls(z.T @ z, layout, eigen[1])

    def mapped(self, W: np.ndarray, b: np.ndarray) -> SignalMoments:
        """The moments with every frame's ``[u, y]`` mapped to ``W [u, y] + b`` (W (m + p, m + p),
        its new inputs from the inputs alone): ``P G P^T`` for the map P of ``z`` (no pass over
        the frames)."""
        m, f, d = self.layout.n_inputs, self.layout.filtered, self.layout.width
        q = W.shape[0]  # m + p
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
        frame = np.r_[f + m : d + q - m]  # [u, y] at the frame
        P[np.ix_(frame, frame)] = W
        P[frame, -1] = b
        P[-1, -1] = 1.0
        return SignalMoments(P @ self.gram @ P.T, self.layout, self.vectors)

    @classmethod
    def total(cls, moments: Sequence[SignalMoments]) -> SignalMoments:
        """The moments of the experiments together (one A): the sums of theirs."""
        first = moments[0]
        if not all(_same_layout(item.layout, first.layout) for item in moments[1:]):
            raise ValueError("the moments are for different state matrices or inputs")
        return cls(np.sum([item.gram for item in moments], axis=0), first.layout, first.vectors)


def _same_layout(a: SignalLayout, b: SignalLayout) -> bool:
    return a.n_inputs == b.n_inputs and np.array_equal(a.poles, b.poles)


@limit_blas_threads
def equilibrium_bd_from_moments(
    A: np.ndarray, C: np.ndarray, moments: SignalMoments, feedthrough: bool = True, ridge: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`~explorer.sysid.equilibrium.equilibrium_bd` of the experiments of ``moments``
    (:meth:`SignalMoments.of` with this A), from their moments alone."""
    layout, d = moments.layout, moments.layout.width
    p = C.shape[0]
    K = _mixing(A, C, moments.vectors, layout, feedthrough)
    gram, rhs = _normal_equations(K, moments.gram[:d, :d], moments.gram[:d, d : d + p])
    return solve_bd(gram, rhs, A.shape[0], layout.n_inputs, p, ridge)
