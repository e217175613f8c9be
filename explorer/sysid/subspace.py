"""Subspace identification (PO-MOESP) of ``x[t+1] = A x + B u``, ``y = C x + D u``.

:meth:`SubspaceIdentification.fit` builds each experiment's block Hankel matrices (stacked,
never glued end to end), factors them (:mod:`explorer.sysid.factor`) and keeps the SVD whose
singular values show the order; :meth:`SubspaceIdentification.estimate` then gives ``A, C``
from the observability basis (unstable poles reflected, with a warning) and ``B, D`` and the
initial states by least squares (:mod:`explorer.sysid.input_matrices`), cheaply for any
order. :func:`identify` does both, as ``n4sid`` would. An order above ``max_order`` raises
:class:`~explorer.errors.IdentificationError`; one above
:attr:`SubspaceIdentification.suggested_order` warns (:class:`~explorer.errors.OrderWarning`).

Design notes: docs/notes/identification.md.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from explorer.errors import IdentificationError, OrderWarning, StabilizationWarning
from explorer.sysid.factor import _triangular_factor
from explorer.sysid.hankel import Experiments, _check_experiments, _paired, tile_experiment
from explorer.sysid.input_matrices import _least_squares_bd
from explorer.sysid.order_rule import _check_order_supported, _needed, _order_limits, choose_block_rows
from explorer.sysid.statespace import StateSpace, nrmse_fit, reflect_unstable_poles
from explorer.threads import limit_blas_threads

__all__ = [
    "POSTER_PRESET",
    "SubspacePreset",
    "SubspaceEstimate",
    "SubspaceIdentification",
    "identify",
]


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


def _read_only(a: np.ndarray) -> np.ndarray:
    """``a`` itself, made read-only (the identification shares it with its models)."""
    a.setflags(write=False)
    return a


def _observability_svd(
    pairs: list[tuple[np.ndarray, np.ndarray]], k: int, repeat: int
) -> tuple[np.ndarray, np.ndarray]:
    """Left singular vectors and singular values of ``L32`` (steps 2 and 3 of PO-MOESP:
    docs/notes/identification.md).

    ``L32`` is the block of the LQ factor that relates the future outputs to the past
    inputs and outputs, the future inputs projected out; its column space is the
    extended observability matrix.
    """
    m, p = pairs[0][0].shape[1], pairs[0][1].shape[1]
    L = _triangular_factor(pairs, k, repeat)
    km, kz = k * m, k * (m + p)
    U, s, _ = scipy.linalg.svd(L[km + kz :, km : km + kz], full_matrices=False, check_finite=False)
    return U, s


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

    Make it with :meth:`fit`; then :meth:`estimate` (or :meth:`model`) gives models of
    any order without redoing the factorization, and :attr:`singular_values` show which
    order the data support.

    Attributes
    ----------
    block_rows
        k, the past and future horizons of the Hankel matrices.
    singular_values
        Singular values of ``L32`` (future outputs against the past, future inputs
        projected out), descending, shape (k p,), read-only: a model of order n
        explains the first n, so a gap after the n-th value marks the order; the
        noise floor is where they level off.
    max_order
        Highest order the factorization allows (hard limit).
    suggested_order
        The order the data support (the rule of :mod:`explorer.sysid.order_rule`),
        used when no order is given.
    repeat
        How often each pair was tiled.
    feedthrough
        Whether models estimate D by default.
    dt
        Sampling interval given to the models.
    experiment_lengths
        Frames of each (tiled) experiment.

    Examples
    --------
    A second-order system: the singular values drop by orders of magnitude after the
    second, and the suggested order is 2.

    >>> import numpy as np
    >>> true = StateSpace(np.array([[0.8, 0.2], [0.0, 0.5]]), np.ones((2, 1)), np.array([[1.0, 0.0]]),
    ...                   np.zeros((1, 1)))
    >>> u = np.random.default_rng(1).standard_normal((300, 1))
    >>> ident = SubspaceIdentification.fit([(u, true.simulate(u))], max_order=2)
    >>> s = ident.singular_values
    >>> bool(s[1] / s[2] > 1e6), ident.suggested_order
    (True, 2)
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
    @limit_blas_threads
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
        order_cap: int | None = None,
    ) -> SubspaceIdentification:
        """Factorize the stacked Hankel matrices of all experiments once.

        Parameters
        ----------
        experiments
            List of ``(u (T_i, m), y (T_i, p))`` pairs, each a separate experiment.
        block_rows
            k; by default :func:`~explorer.sysid.order_rule.default_block_rows` of
            ``max_order`` (or :func:`~explorer.sysid.order_rule.cap_block_rows` of
            ``order_cap``, or the default of
            :data:`~explorer.sysid.order_rule.DEFAULT_MAX_ORDER`), clipped to what the
            data allow.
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
            Relative singular value threshold of the order rule (:mod:`explorer.sysid.order_rule`).
        order_cap
            Highest order the caller will use when the order is chosen from the data
            (the translator's ``max_order``): without ``max_order`` and
            ``block_rows``, the default block rows are sized for this cap instead of
            :data:`~explorer.sysid.order_rule.DEFAULT_MAX_ORDER`. Raises nothing when
            the data support less (the suggested order is then lower).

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
        if max_order is not None:
            max_order = int(max_order)
            _check_order_supported(max_order, lengths, unique_lengths, m, p, repeat)
        k = choose_block_rows(lengths, m, p, block_rows=block_rows, max_order=max_order, order_cap=order_cap)
        basis, s = _observability_svd(pairs, k, repeat)
        n_max, suggested = _order_limits(s, lengths, unique_lengths, k, m, p, order_tol)
        return cls(
            block_rows=k,
            singular_values=_read_only(s),
            max_order=n_max,
            suggested_order=suggested,
            repeat=repeat,
            feedthrough=bool(feedthrough),
            dt=float(dt),
            experiment_lengths=tuple(lengths),
            _basis=_read_only(basis),
            _pairs=tuple((_read_only(u), _read_only(y)) for u, y in pairs),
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
                stacklevel=4,  # the public method's caller (through its thread-limiting wrapper)
            )
        return order

    @limit_blas_threads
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
        A, C, moved = self._state_and_output(n)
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

    def _state_and_output(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A (stabilized), C and the reflected poles of order ``n``, from the observability basis."""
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
                stacklevel=4,  # the public method's caller (through its thread-limiting wrapper)
            )
        return A, C, moved

    @limit_blas_threads
    def state_matrices(self, order: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """A (stable) and C of the given order (see :meth:`estimate`), without the least
        squares of B, D and the initial states: for a caller that fits B and D its own way
        (the translator's start at equilibrium, :func:`~explorer.sysid.equilibrium.equilibrium_bd`).

        Warns
        -----
        OrderWarning, StabilizationWarning
            As :meth:`estimate`.
        """
        A, C, _ = self._state_and_output(self._order(order))
        return A, C

    def model(self, order: int | None = None, *, feedthrough: bool | None = None) -> StateSpace:
        """The state-space model of the given order (see :meth:`estimate`)."""
        return self.estimate(order, feedthrough=feedthrough).system


@limit_blas_threads
def identify(
    u: ArrayLike | Sequence[ArrayLike],
    y: ArrayLike | Sequence[ArrayLike],
    order: int | None = None,
    *,
    block_rows: int | None = None,
    feedthrough: bool = True,
    repeat: int = 1,
    dt: float = 1.0,
) -> StateSpace:
    """Identify a discrete-time state-space model from input/output data (PO-MOESP).

    Parameters
    ----------
    u
        Input samples, shape (T, m), time along axis 0; or a list of such arrays, one
        per experiment (separate records: their Hankel columns are stacked, never
        glued end to end).
    y
        Output samples, shape (T, p); or a list of them matching ``u``.
    order
        Model order n. None (the default) takes the order the data support, the
        suggested order of the singular values (:mod:`explorer.sysid.order_rule`).
    block_rows
        k, the past and future horizons of the Hankel matrices (default: sized for
        ``order``, clipped to what the data allow).
    feedthrough
        Estimate D (default) or keep it zero.
    repeat
        Tile each experiment this many times end to end (the poster used 28).
    dt
        Sampling interval of the data (seconds), stored in the model.

    Returns
    -------
    StateSpace
        The model ``x[t+1] = A x + B u``, ``y = C x + D u``, with A stable.

    Raises
    ------
    IdentificationError
        Malformed data (the message names the experiment), or too little data for the
        order or block rows (it says how many frames, or which ``repeat``, would do).

    Warns
    -----
    OrderWarning
        ``order`` is above the order the data support.
    StabilizationWarning
        Unstable poles of the estimate were reflected into the unit circle.

    See Also
    --------
    SubspaceIdentification.fit : The same identification kept for any order: its
        ``singular_values`` guide the choice of order, and its ``estimate`` also gives
        the initial states and the fit of each experiment.

    Examples
    --------
    A second-order system with poles 0.8 and 0.5, from 300 samples of white noise:

    >>> import numpy as np
    >>> true = StateSpace(np.array([[0.8, 0.2], [0.0, 0.5]]), np.ones((2, 1)), np.array([[1.0, 0.0]]),
    ...                   np.zeros((1, 1)))
    >>> u = np.random.default_rng(1).standard_normal((300, 1))
    >>> model = identify(u, true.simulate(u), 2)
    >>> np.round(np.sort(model.poles.real), 6).tolist()
    [0.5, 0.8]
    """
    ident = SubspaceIdentification.fit(
        _paired(u, y), block_rows=block_rows, max_order=order, feedthrough=feedthrough, repeat=repeat, dt=dt
    )
    return ident.estimate(order).system
