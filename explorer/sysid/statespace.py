"""A discrete-time linear state-space model as a frozen value object.

Conventions (time on axis 0 everywhere)::

    x[t+1] = A x[t] + B u[t]        A (n, n), B (n, m)
    y[t]   = C x[t] + D u[t]        C (p, n), D (p, m)

Inputs are arrays ``u`` of shape (T, m), outputs ``y`` of shape (T, p), state
trajectories (T, n). The matrices are validated once, when the object is made,
with errors that name the matrix and the expected shape; afterwards they are
read-only copies, so a model can be shared freely.

Around the model: :func:`simulate_states` (the state recursion), :func:`nrmse_fit` (how
well an output is matched) and :func:`reflect_unstable_poles` (a stable state matrix).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.errors import IdentificationError, ModelFileError

__all__ = ["StateSpace", "nrmse_fit", "reflect_unstable_poles", "simulate_states"]

_KEYS = ("A", "B", "C", "D", "dt")


def _as_matrix(value: object, name: str) -> np.ndarray:
    """A read-only float copy of a 2-D matrix; IdentificationError otherwise."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise IdentificationError(f"state-space matrix {name} is not numeric: {exc}") from None
    if array.ndim != 2:
        raise IdentificationError(
            f"state-space matrix {name} must be 2-D, got shape {array.shape}; "
            f"write a column or row as a (k, 1) or (1, k) array"
        )
    if not np.all(np.isfinite(array)):
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(array))[0])
        raise IdentificationError(f"state-space matrix {name} has a non-finite entry at {bad}")
    array.setflags(write=False)
    return array


def simulate_states(A: np.ndarray, Bu: np.ndarray, x0: np.ndarray) -> np.ndarray:
    """States of ``x[t+1] = A x[t] + Bu[t]`` for t = 0 .. T.

    Parameters
    ----------
    A
        State matrix (n, n).
    Bu
        Driving term per step (T, ...) with trailing shape (n,) or (n, k): several
        state columns are simulated at once when ``Bu`` is (T, n, k).
    x0
        Initial state (n,) or (n, k).

    Returns
    -------
    numpy.ndarray
        States (T + 1, n) or (T + 1, n, k); row 0 is ``x0``, row T the state after the
        last input.

    Notes
    -----
    With one state column, a well-conditioned eigenbasis of A and enough steps for its order
    (:data:`MODAL_MAX_ORDER`) the recursion runs per mode (:func:`_modal_states`: one first-order
    filter per distinct pole, a loop over poles, not time). Otherwise it runs over time steps
    with small matrices (written in the row convention ``x' = x A^T + bu`` so each step is one
    small BLAS call on a preallocated row).

    Examples
    --------
    >>> import numpy as np
    >>> simulate_states(np.array([[0.5]]), np.ones((3, 1)), np.zeros(1))[:, 0]
    array([0.  , 1.  , 1.5 , 1.75])
    """
    T = Bu.shape[0]
    n = np.shape(A)[0]
    if Bu.ndim == 2 and n <= MODAL_MAX_ORDER and T >= MODAL_STEPS_PER_STATE * n:
        modal = _modal_states(np.asarray(A), np.asarray(Bu), np.asarray(x0))
        if modal is not None:
            return modal
    states = np.empty((T + 1, *np.shape(x0)), dtype=np.result_type(A, Bu, x0))
    states[0] = x0
    if Bu.ndim == 2:
        At = np.ascontiguousarray(A.T)
        for t in range(T):
            np.dot(states[t], At, out=states[t + 1])
            states[t + 1] += Bu[t]
    else:
        for t in range(T):
            np.dot(A, states[t], out=states[t + 1])
            states[t + 1] += Bu[t]
    return states


MODAL_STEPS_PER_STATE = 10
"""Fewest steps per state for which :func:`simulate_states` runs per mode (see :data:`MODAL_MAX_ORDER`)."""
MODAL_MAX_ORDER = 24
""":func:`simulate_states` runs per mode for at most this order and at least
:data:`MODAL_STEPS_PER_STATE` steps per state: measured (one BLAS thread), the loop takes about
2.7 us a step at any order up to 40; per mode, order 8 took 0.18 ms at 150 steps (the loop 0.36),
order 16 0.41 at 327 (0.80), order 24 0.69 at 327 (0.80) and 1.01 at 1,000 (2.78), order 40
1.48 at 150 (0.39) and 14.1 at 5,000 (14.8): its decomposition and complex products grow with the
order, so above 24 the loop stays."""
MODAL_CONDITION = 1e4
"""Largest condition number of A's eigenvectors for the modal simulation (its rounding error is
about this times the loop's, 1e-12 relative)."""


def _eigenbasis(A: np.ndarray, max_condition: float = 1e8) -> tuple[np.ndarray, np.ndarray] | None:
    """Poles and eigenvectors of A; None when A is (nearly) defective (eigenvectors too ill-conditioned)."""
    poles, V = np.linalg.eig(A)
    return (poles, V) if np.linalg.cond(V) <= max_condition else None


def _modal_states(A: np.ndarray, Bu: np.ndarray, x0: np.ndarray) -> np.ndarray | None:
    """:func:`simulate_states` of one state column in the eigenbasis of A, or None when A is
    (nearly) defective or not real.

    With ``A = V diag(lam) V^-1`` the modes ``xi = V^-1 x`` follow ``xi_l[t+1] = lam_l xi_l[t]
    + (V^-1 Bu[t])_l``: one ``lfilter`` per distinct pole (a conjugate pair's second mode is
    the conjugate of the first), and ``x = Re(V xi)``. Measured against the loop over time
    steps (order 8): 4 times faster at 327 steps, 7 times at 5,000, equal to 1e-14 (where it
    runs: :data:`MODAL_MAX_ORDER`).
    """
    from scipy.signal import lfilter  # scipy.signal takes 0.8 s to import: only when running

    if not (np.isrealobj(A) and np.isrealobj(Bu) and np.isrealobj(x0)):
        return None
    eigen = _eigenbasis(A, MODAL_CONDITION)
    if eigen is None:
        return None
    poles, V = eigen
    n = poles.size
    distinct = [l for l in range(n) if not (l and poles[l].imag != 0 and poles[l] == np.conj(poles[l - 1]))]
    paired = [l + 1 < n and poles[l + 1] == np.conj(poles[l]) for l in distinct if poles[l].imag != 0]
    if not all(paired):  # LAPACK lists a real matrix's conjugates together; anything else: the loop
        return None
    V_inv = np.linalg.inv(V)[distinct]
    T = Bu.shape[0]
    drive = np.zeros((T + 1, len(distinct)), complex)
    drive[:T] = Bu @ V_inv.T
    start = V_inv @ x0
    modes = np.empty_like(drive)
    for k, l in enumerate(distinct):  # modes[t] = lam modes[t-1] + drive[t-1], modes[0] = start
        modes[:, k] = lfilter([0.0, 1.0], [1.0, -poles[l]], drive[:, k], zi=start[k : k + 1])[0]
    # a conjugate pair's two modes add up to twice the real part of the first
    twice = np.array([2.0 if poles[l].imag != 0 else 1.0 for l in distinct])
    return (modes @ (V[:, distinct] * twice).T).real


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


@dataclass(frozen=True, eq=False)
class StateSpace:
    """Discrete-time LTI model ``x[t+1] = A x + B u``, ``y = C x + D u``.

    Parameters
    ----------
    A
        State matrix, shape (n, n).
    B
        Input matrix, shape (n, m).
    C
        Output matrix, shape (p, n).
    D
        Feedthrough matrix, shape (p, m) (zeros for a strictly proper model).
    dt
        Sampling interval in seconds (> 0); 1.0 when unknown.

    Attributes
    ----------
    A, B, C, D
        The matrices, read-only float copies.
    dt
        The sampling interval (float).

    Raises
    ------
    IdentificationError
        A matrix has the wrong shape (the message names it and the expected shape), a
        non-finite entry, or ``dt`` is not positive.

    See Also
    --------
    explorer.sysid.subspace.identify : A model identified from input/output data.

    Notes
    -----
    The matrices and ``dt`` are those of python-control's ``StateSpace(A, B, C, D,
    dt)`` for a discrete-time system, or of SLICOT's routines; :attr:`poles`,
    :meth:`markov_parameters` and :meth:`simulate` are basis-independent ways to
    compare two models.

    Examples
    --------
    >>> import numpy as np
    >>> sys = StateSpace(np.array([[0.5]]), np.array([[1.0]]), np.array([[2.0]]), np.zeros((1, 1)))
    >>> sys.simulate(np.ones((3, 1)))[:, 0]
    array([0., 2., 3.])
    >>> sys.markov_parameters(3)[:, 0, 0]
    array([0., 2., 1.])
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float = 1.0

    def __post_init__(self) -> None:
        A = _as_matrix(self.A, "A")
        B = _as_matrix(self.B, "B")
        C = _as_matrix(self.C, "C")
        D = _as_matrix(self.D, "D")
        n = A.shape[0]
        if A.shape != (n, n):
            raise IdentificationError(f"A must be square, shape (n, n), got {A.shape}")
        m = B.shape[1]
        if B.shape != (n, m):
            raise IdentificationError(f"B must have shape (n, m) = ({n}, {m}), got {B.shape}")
        p = C.shape[0]
        if C.shape != (p, n):
            raise IdentificationError(f"C must have shape (p, n) = ({p}, {n}), got {C.shape}")
        if D.shape != (p, m):
            raise IdentificationError(f"D must have shape (p, m) = ({p}, {m}), got {D.shape}")
        try:
            dt = float(self.dt)
        except (TypeError, ValueError):
            raise IdentificationError(f"dt must be a positive number of seconds, got {self.dt!r}") from None
        if not (np.isfinite(dt) and dt > 0):
            raise IdentificationError(f"dt must be a positive number of seconds, got {self.dt!r}")
        for name, value in zip(_KEYS, (A, B, C, D, dt)):
            object.__setattr__(self, name, value)

    # ------------------------------------------------------------------ sizes
    @property
    def n_states(self) -> int:
        """Model order n."""
        return self.A.shape[0]

    @property
    def n_inputs(self) -> int:
        """Number of inputs m."""
        return self.B.shape[1]

    @property
    def n_outputs(self) -> int:
        """Number of outputs p."""
        return self.C.shape[0]

    # ------------------------------------------------------------- properties
    @property
    def poles(self) -> np.ndarray:
        """Eigenvalues of A, shape (n,), complex."""
        return np.linalg.eigvals(self.A).astype(complex)

    @property
    def spectral_radius(self) -> float:
        """Largest pole magnitude (0 for an order-0 model)."""
        poles = self.poles
        return float(np.max(np.abs(poles))) if poles.size else 0.0

    @property
    def is_stable(self) -> bool:
        """True when every pole lies strictly inside the unit circle."""
        return self.spectral_radius < 1.0

    def markov_parameters(self, k: int) -> np.ndarray:
        """The first ``k`` Markov parameters ``D, CB, CAB, ..., C A^(k-2) B``.

        Parameters
        ----------
        k
            How many (>= 1).

        Returns
        -------
        numpy.ndarray
            Shape (k, p, m): the impulse response, a basis-independent description.
        """
        k = int(k)
        if k < 1:
            raise IdentificationError(f"markov_parameters needs k >= 1, got {k}")
        out = np.empty((k, self.n_outputs, self.n_inputs))
        out[0] = self.D
        AkB = self.B
        for i in range(1, k):
            out[i] = self.C @ AkB
            AkB = self.A @ AkB
        return out

    # -------------------------------------------------------------- simulation
    def _check_input(self, u: np.ndarray, x0: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        u = np.asarray(u, dtype=float)
        if u.ndim != 2 or u.shape[1] != self.n_inputs:
            raise IdentificationError(f"input u must have shape (T, m) = (T, {self.n_inputs}), got {u.shape}")
        if not np.all(np.isfinite(u)):
            frame = int(np.argwhere(~np.isfinite(u))[0, 0])
            raise IdentificationError(f"input u is not finite at frame {frame}")
        if x0 is None:
            x = np.zeros(self.n_states)
        else:
            x = np.asarray(x0, dtype=float)
            if x.shape != (self.n_states,):
                raise IdentificationError(
                    f"initial state x0 must have shape (n,) = ({self.n_states},), got {x.shape}"
                )
        return u, x

    def simulate_states(self, u: np.ndarray, x0: np.ndarray | None = None) -> np.ndarray:
        """State trajectory for input ``u`` (T, m) from ``x0`` (zeros by default).

        Returns
        -------
        numpy.ndarray
            Shape (T + 1, n): row t is x[t]; the last row is the state after the input.
        """
        u, x = self._check_input(u, x0)
        return simulate_states(self.A, u @ self.B.T, x)

    def simulate(self, u: np.ndarray, x0: np.ndarray | None = None) -> np.ndarray:
        """Output for input ``u`` (T, m) from initial state ``x0`` (zeros by default).

        Parameters
        ----------
        u
            Input, shape (T, m).
        x0
            Initial state, shape (n,).

        Returns
        -------
        numpy.ndarray
            Output y, shape (T, p).
        """
        u, x = self._check_input(u, x0)
        states = simulate_states(self.A, u @ self.B.T, x)
        return states[:-1] @ self.C.T + u @ self.D.T

    def step(self, x: np.ndarray, u_t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One step for streaming: ``(x[t+1], y[t])`` from ``x[t]`` and ``u[t]``.

        Parameters
        ----------
        x
            Current state, shape (n,).
        u_t
            Current input, shape (m,).

        Returns
        -------
        tuple of numpy.ndarray
            The next state (n,) and the current output (p,).
        """
        x = np.asarray(x, dtype=float)
        u_t = np.asarray(u_t, dtype=float)
        if x.shape != (self.n_states,):
            raise IdentificationError(f"state x must have shape (n,) = ({self.n_states},), got {x.shape}")
        if u_t.shape != (self.n_inputs,):
            raise IdentificationError(f"input u_t must have shape (m,) = ({self.n_inputs},), got {u_t.shape}")
        return self.A @ x + self.B @ u_t, self.C @ x + self.D @ u_t

    # ------------------------------------------------------------------ saving
    def to_dict(self) -> dict[str, np.ndarray]:
        """Plain arrays for saving (for example with ``numpy.savez``), no pickle.

        Returns
        -------
        dict
            Keys ``A``, ``B``, ``C``, ``D`` (copies) and ``dt`` (0-d array).
        """
        return {
            "A": self.A.copy(),
            "B": self.B.copy(),
            "C": self.C.copy(),
            "D": self.D.copy(),
            "dt": np.array(self.dt),
        }

    @classmethod
    def from_dict(cls, data: dict) -> StateSpace:
        """Rebuild a model from :meth:`to_dict` output (or a loaded ``.npz``).

        Raises
        ------
        ModelFileError
            A key is missing or a matrix is malformed.
        """
        missing = [key for key in _KEYS if key not in data]
        if missing:
            raise ModelFileError(f"state-space data lacks {', '.join(missing)} (expected keys {_KEYS})")
        try:
            dt = float(np.asarray(data["dt"]))
            return cls(*(np.asarray(data[key]) for key in "ABCD"), dt=dt)
        except (IdentificationError, TypeError, ValueError) as exc:
            raise ModelFileError(f"state-space data is malformed: {exc}") from None

    def __repr__(self) -> str:
        return (
            f"StateSpace(n={self.n_states}, m={self.n_inputs}, p={self.n_outputs}, dt={self.dt:g}, "
            f"spectral_radius={self.spectral_radius:.4f})"
        )
