"""Subspace identification and the state-space value object.

Identification tests start from known systems and compare basis-independent
quantities: poles, Markov parameters and the fit on fresh validation data.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.linalg
import scipy.signal
from conftest import shared_file
from scipy.optimize import linear_sum_assignment

import explorer.sysid.factor as factor
import explorer.sysid.hankel as hankel
import explorer.sysid.input_matrices as input_matrices
import explorer.sysid.subspace as subspace
from explorer.errors import IdentificationError, ModelFileError, OrderWarning, StabilizationWarning
from explorer.sysid.hankel import tile_experiment
from explorer.sysid.input_matrices import estimate_initial_state
from explorer.sysid.statespace import StateSpace, nrmse_fit, reflect_unstable_poles
from explorer.sysid.subspace import (
    POSTER_PRESET,
    SubspaceEstimate,
    SubspaceIdentification,
    identify,
)


def random_system(n: int, m: int, p: int, rng: np.random.Generator, rmin=0.5, rmax=0.95) -> StateSpace:
    """A stable random system with well separated poles, in a random basis."""
    A = np.zeros((n, n))
    i = 0
    while i < n:
        r = rng.uniform(rmin, rmax)
        if n - i >= 2:
            th = rng.uniform(0.1, np.pi - 0.1)
            c, s = r * np.cos(th), r * np.sin(th)
            A[i : i + 2, i : i + 2] = [[c, s], [-s, c]]
            i += 2
        else:
            A[i, i] = r
            i += 1
    T = rng.standard_normal((n, n))
    A = T @ A @ np.linalg.inv(T)
    return StateSpace(
        A, rng.standard_normal((n, m)), rng.standard_normal((p, n)), rng.standard_normal((p, m))
    )


def pole_error(a: np.ndarray, b: np.ndarray) -> float:
    """Largest distance between two pole sets after optimal matching."""
    cost = np.abs(a[:, None] - b[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].max())


def estimate(pairs, order: int, **fit_options) -> SubspaceEstimate:
    """The order-``order`` estimate with its record (:func:`identify` returns its system)."""
    return SubspaceIdentification.fit(pairs, max_order=order, **fit_options).estimate(order)


def relative_markov_error(est: StateSpace, true: StateSpace, k: int = 30) -> float:
    diff = est.markov_parameters(k) - true.markov_parameters(k)
    return float(np.linalg.norm(diff) / np.linalg.norm(true.markov_parameters(k)))


# ------------------------------------------------------------------ StateSpace
def simple_system() -> StateSpace:
    A = np.array([[0.9, 0.2], [-0.1, 0.7]])
    B = np.array([[1.0, 0.0], [0.5, 1.0]])
    C = np.array([[1.0, -1.0]])
    D = np.array([[0.1, 0.2]])
    return StateSpace(A, B, C, D, dt=1 / 30)


@pytest.mark.parametrize(
    ("matrices", "match"),
    [
        (
            (np.eye(4), np.ones((5, 3)), np.ones((2, 4)), np.ones((2, 3))),
            r"B must have shape \(n, m\) = \(4, 3\), got \(5, 3\)",
        ),
        (
            (np.eye(4), np.ones((4, 3)), np.ones((2, 5)), np.ones((2, 3))),
            r"C must have shape \(p, n\) = \(2, 4\), got \(2, 5\)",
        ),
        (
            (np.eye(4), np.ones((4, 3)), np.ones((2, 4)), np.ones((3, 3))),
            r"D must have shape \(p, m\) = \(2, 3\), got \(3, 3\)",
        ),
        ((np.ones((4, 3)), np.ones((4, 3)), np.ones((2, 4)), np.ones((2, 3))), r"A must be square"),
        ((np.eye(2), np.ones(2), np.ones((1, 2)), np.ones((1, 1))), r"B must be 2-D"),
        (
            (np.eye(2) * np.nan, np.ones((2, 1)), np.ones((1, 2)), np.ones((1, 1))),
            r"A has a non-finite entry",
        ),
    ],
)
def test_statespace_validation_names_matrix_and_shape(matrices, match):
    with pytest.raises(IdentificationError, match=match):
        StateSpace(*matrices)


def test_statespace_rejects_bad_dt_and_is_read_only():
    with pytest.raises(IdentificationError, match="dt must be a positive"):
        StateSpace(np.eye(1), np.ones((1, 1)), np.ones((1, 1)), np.zeros((1, 1)), dt=0.0)
    A = np.eye(2) * 0.5
    sys = StateSpace(A, np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1)))
    A[0, 0] = 9.0  # the model keeps its own copy
    assert sys.A[0, 0] == 0.5
    with pytest.raises(ValueError):
        sys.A[0, 0] = 1.0


def test_simulate_equals_direct_loop_and_step_streaming():
    sys = simple_system()
    rng = np.random.default_rng(3)
    u = rng.standard_normal((50, 2))
    x0 = np.array([0.3, -1.0])
    x = x0.copy()
    expected = []
    for t in range(50):
        expected.append(sys.C @ x + sys.D @ u[t])
        x = sys.A @ x + sys.B @ u[t]
    y = sys.simulate(u, x0)
    np.testing.assert_allclose(y, np.array(expected), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(sys.simulate_states(u, x0)[-1], x, rtol=1e-12, atol=1e-12)
    x = x0.copy()
    streamed = []
    for t in range(50):
        x, y_t = sys.step(x, u[t])
        streamed.append(y_t)
    np.testing.assert_allclose(np.array(streamed), y, rtol=1e-12, atol=1e-12)


def _rotation(radius, angle):
    return radius * np.array([[np.cos(angle), np.sin(angle)], [-np.sin(angle), np.cos(angle)]])


@pytest.mark.parametrize(
    "A, modal",
    [
        (scipy.linalg.block_diag(_rotation(0.97, 0.3), _rotation(0.5, 2.0), 0.8, -0.4), True),
        (scipy.linalg.block_diag(_rotation(0.9995, 4e-4), 0.6 * np.eye(3)), True),  # slow pair, repeated pole
        (np.array([[0.7, 1.0, 0.0], [0.0, 0.7, 1.0], [0.0, 0.0, 0.7]]), False),  # defective: the loop
    ],
)
def test_long_simulations_run_per_mode_and_equal_the_loop(A, modal):
    from explorer.sysid.statespace import _modal_states, simulate_states

    rng = np.random.default_rng(5)
    n = A.shape[0]
    T_ = rng.standard_normal((n, n)) * 0.3 + np.eye(n)
    A = T_ @ A @ np.linalg.inv(T_)  # not in its eigenbasis
    Bu, x0 = rng.standard_normal((1000, n)), rng.standard_normal(n)
    expected = np.empty((1001, n))
    expected[0] = x0
    for t in range(1000):
        expected[t + 1] = A @ expected[t] + Bu[t]
    assert (_modal_states(A, Bu, x0) is not None) == modal
    np.testing.assert_allclose(simulate_states(A, Bu, x0), expected, atol=1e-11 * np.abs(expected).max())


def test_simulate_matches_scipy_dlsim():
    sys = simple_system()
    u = np.random.default_rng(4).standard_normal((40, 2))
    _, y_ref, _ = scipy.signal.dlsim((sys.A, sys.B, sys.C, sys.D, sys.dt), u)
    np.testing.assert_allclose(sys.simulate(u), y_ref, atol=1e-12)


def test_poles_stability_markov_and_dict_round_trip():
    sys = simple_system()
    np.testing.assert_allclose(np.sort(sys.poles.real), np.sort(np.linalg.eigvals(sys.A).real))
    assert sys.is_stable
    markov = sys.markov_parameters(4)
    np.testing.assert_allclose(markov[0], sys.D)
    np.testing.assert_allclose(markov[1], sys.C @ sys.B)
    np.testing.assert_allclose(markov[3], sys.C @ sys.A @ sys.A @ sys.B)
    impulse = sys.simulate(np.vstack([[1.0, 0.0], np.zeros((3, 2))]))
    np.testing.assert_allclose(impulse[:, 0], markov[:, 0, 0])
    back = StateSpace.from_dict(sys.to_dict())
    for key in "ABCD":
        np.testing.assert_array_equal(getattr(back, key), getattr(sys, key))
    assert back.dt == sys.dt
    assert not StateSpace(np.array([[1.2]]), np.ones((1, 1)), np.ones((1, 1)), np.zeros((1, 1))).is_stable


def test_from_dict_errors_and_bad_simulation_input():
    data = simple_system().to_dict()
    del data["C"]
    with pytest.raises(ModelFileError, match="lacks C"):
        StateSpace.from_dict(data)
    sys = simple_system()
    with pytest.raises(IdentificationError, match=r"u must have shape \(T, m\) = \(T, 2\)"):
        sys.simulate(np.ones((5, 3)))
    with pytest.raises(IdentificationError, match=r"x0 must have shape \(n,\) = \(2,\)"):
        sys.simulate(np.ones((5, 2)), np.ones(3))
    with pytest.raises(IdentificationError, match="not finite at frame 2"):
        sys.simulate(np.array([[0.0, 0], [0, 0], [np.nan, 0]]))


# ------------------------------------------------------------- identification
@pytest.mark.filterwarnings("ignore::explorer.errors.OrderWarning")
@pytest.mark.parametrize(("n", "m", "p", "lowpass"), [(4, 2, 2, False), (8, 1, 2, True), (40, 3, 3, False)])
def test_recovers_known_system_noiseless(n, m, p, lowpass):
    rng = np.random.default_rng(n)
    true = random_system(n, m, p, rng)
    T = 4256 if n == 40 else 1500
    u = rng.standard_normal((T, m))
    if lowpass:  # coloured input: a second-order Butterworth at 0.3 of Nyquist
        b, a = scipy.signal.butter(2, 0.3)
        u = scipy.signal.lfilter(b, a, u, axis=0)
    y = true.simulate(u, rng.standard_normal(n))
    est = estimate([(u, y)], n)
    assert est.order == n and not est.stabilized
    assert pole_error(est.system.poles, true.poles) < 1e-6
    assert relative_markov_error(est.system, true) < 1e-6
    u_val = rng.standard_normal((800, m))
    assert nrmse_fit(true.simulate(u_val), est.system.simulate(u_val)).min() > 0.99
    assert est.fit.min() > 0.999  # training fit with the estimated initial state


def test_identify_recovers_a_known_second_order_system():
    """The public API: a resonant system with poles 0.9 exp(+-0.5j) and transfer function
    (0.5 z + 0.3) / (z^2 - 1.8 cos(0.5) z + 0.81), from two records."""
    numerator, denominator = [0.5, 0.3], [1.0, -1.8 * np.cos(0.5), 0.81]
    true = StateSpace(*scipy.signal.tf2ss(numerator, denominator), dt=0.1)
    rng = np.random.default_rng(42)
    us = [rng.standard_normal((400, 1)), rng.standard_normal((250, 1))]
    ys = [true.simulate(u) for u in us]
    ident = SubspaceIdentification.fit(list(zip(us, ys)), dt=0.1)
    s = ident.singular_values
    assert s[1] / s[2] > 1e8 and s[0] / s[1] < 1e3  # the gap is after the second value
    assert ident.suggested_order == 2
    model = identify(us, ys, dt=0.1)  # the order from the data
    assert isinstance(model, StateSpace) and model.n_states == 2 and model.dt == 0.1
    expected = 0.9 * np.exp(np.array([0.5j, -0.5j]))
    assert pole_error(model.poles, expected) < 1e-9
    num, den = scipy.signal.ss2tf(model.A, model.B, model.C, model.D)
    np.testing.assert_allclose(den, denominator, atol=1e-9)
    np.testing.assert_allclose(num[0], [0.0, *numerator], atol=1e-9)
    one_record = identify(us[0], ys[0], 2)
    assert pole_error(one_record.poles, expected) < 1e-9
    noisy = [y + 0.01 * y.std() * rng.standard_normal(y.shape) for y in ys]
    assert pole_error(identify(us, noisy, 2).poles, expected) < 1e-2


def test_identify_needs_matching_records():
    u, y = np.ones((50, 1)), np.ones((50, 1))
    with pytest.raises(IdentificationError, match="must both be arrays .* or both lists"):
        identify([u, u], y)
    with pytest.raises(IdentificationError, match="u has 2 experiments and y 1"):
        identify([u, u], [y])


def test_recovers_known_system_with_noise():
    rng = np.random.default_rng(11)
    true = random_system(4, 2, 2, rng)
    u = rng.standard_normal((3000, 2))
    y = true.simulate(u)
    y_noisy = y + 0.05 * y.std(axis=0) * rng.standard_normal(y.shape)
    ident = SubspaceIdentification.fit([(u, y_noisy)], max_order=4)
    est = ident.estimate(4)
    assert pole_error(est.system.poles, true.poles) < 0.02
    assert relative_markov_error(est.system, true) < 0.05
    u_val = rng.standard_normal((800, 2))
    assert nrmse_fit(true.simulate(u_val), est.system.simulate(u_val)).min() > 0.97
    # the order rule finds the true order above the noise floor
    assert ident.suggested_order == 4


def test_separate_experiments_beat_concatenation():
    rng = np.random.default_rng(5)
    true = random_system(4, 1, 2, rng, rmin=0.85, rmax=0.95)
    pieces = []
    for _ in range(8):
        u = rng.standard_normal((60, 1))
        pieces.append((u, true.simulate(u, 5.0 * rng.standard_normal(4))))
    separate = estimate(pieces, 4, block_rows=5)
    glued = identify(np.vstack([u for u, _ in pieces]), np.vstack([y for _, y in pieces]), 4, block_rows=5)
    err_sep = pole_error(separate.system.poles, true.poles)
    err_glued = pole_error(glued.poles, true.poles)
    assert err_sep < 1e-6
    assert err_glued > 100 * err_sep
    u_val = rng.standard_normal((500, 1))
    fit_sep = nrmse_fit(true.simulate(u_val), separate.system.simulate(u_val)).min()
    fit_glued = nrmse_fit(true.simulate(u_val), glued.simulate(u_val)).min()
    assert fit_sep > 0.999 and fit_glued < fit_sep
    assert separate.initial_states.shape == (8, 4)


def real_matrix_with_poles(poles: list[complex], rng: np.random.Generator) -> np.ndarray:
    """A real matrix with the given poles (complex ones listed once, with positive imaginary part)."""
    blocks = []
    for pole in poles:
        if np.imag(pole) == 0:
            blocks.append(np.array([[np.real(pole)]]))
        else:
            c, s = np.real(pole), np.imag(pole)
            blocks.append(np.array([[c, s], [-s, c]]))
    J = scipy.linalg.block_diag(*blocks)
    V = rng.standard_normal(J.shape)
    return V @ J @ np.linalg.inv(V)


def test_reflect_unstable_poles():
    rng = np.random.default_rng(2)
    pair = 0.9 * np.exp(0.4j)
    A = real_matrix_with_poles([1.5, 0.5, pair], rng)
    stable, moved = reflect_unstable_poles(A)
    np.testing.assert_allclose(moved, [1.5])
    assert pole_error(np.linalg.eigvals(stable), np.array([1 / 1.5, 0.5, pair, np.conj(pair)])) < 1e-10
    same, none = reflect_unstable_poles(stable)
    np.testing.assert_allclose(same, stable)
    assert none.size == 0
    unstable_pair = 1.2 * np.exp(0.3j)
    stable2, moved2 = reflect_unstable_poles(real_matrix_with_poles([unstable_pair, 0.2], rng))
    assert moved2.size == 2
    expected = np.array([np.exp(0.3j) / 1.2, np.exp(-0.3j) / 1.2, 0.2])
    assert pole_error(np.linalg.eigvals(stable2), expected) < 1e-10
    assert np.isrealobj(stable2)


def test_unstable_estimate_is_stabilized_and_user_told():
    rng = np.random.default_rng(8)
    true = StateSpace(
        np.array([[1.01, 0.0], [0.0, 0.6]]), np.ones((2, 1)), np.array([[1.0, 1.0]]), np.zeros((1, 1))
    )
    u = rng.standard_normal((300, 1))
    y = true.simulate(u)
    with pytest.warns(StabilizationWarning, match="reflected"):
        est = estimate([(u, y)], 2)
    assert est.stabilized
    np.testing.assert_allclose(np.max(np.abs(est.reflected_poles)), 1.01, atol=1e-6)
    assert est.system.is_stable
    assert pole_error(est.system.poles, np.array([1 / 1.01, 0.6])) < 1e-6


def test_state_matrices_are_the_estimates_a_and_c():
    rng = np.random.default_rng(8)
    true = StateSpace(
        np.array([[1.01, 0.0], [0.0, 0.6]]), np.ones((2, 1)), np.array([[1.0, 1.0]]), np.zeros((1, 1))
    )
    u = rng.standard_normal((300, 1))
    ident = SubspaceIdentification.fit([(u, true.simulate(u))], max_order=2)
    with pytest.warns(StabilizationWarning, match="reflected"):
        A, C = ident.state_matrices(2)
    with pytest.warns(StabilizationWarning, match="reflected"):
        system = ident.model(2)
    assert np.array_equal(A, system.A) and np.array_equal(C, system.C)
    with pytest.warns(OrderWarning):
        ident.state_matrices(3)


def test_changing_order_reuses_factorization(monkeypatch):
    calls = {"factor": 0, "svd": 0}
    real_factor, real_svd = factor._triangular_factor, scipy.linalg.svd

    def counting_factor(*args, **kwargs):
        calls["factor"] += 1
        return real_factor(*args, **kwargs)

    def counting_svd(*args, **kwargs):
        calls["svd"] += 1
        return real_svd(*args, **kwargs)

    monkeypatch.setattr(subspace, "_triangular_factor", counting_factor)
    monkeypatch.setattr(scipy.linalg, "svd", counting_svd)
    rng = np.random.default_rng(9)
    true = random_system(6, 2, 2, rng)
    u = rng.standard_normal((1200, 2))
    y = true.simulate(u) + 0.01 * rng.standard_normal((1200, 2))
    ident = SubspaceIdentification.fit([(u, y)], block_rows=10)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OrderWarning)
        models = {n: ident.model(n) for n in (2, 4, 6, 8)}
    assert calls == {"factor": 1, "svd": 1}
    assert ident.singular_values.shape == (20,)
    assert np.all(np.diff(ident.singular_values) <= 0)
    fresh = identify(u, y, 4, block_rows=10)
    np.testing.assert_allclose(
        fresh.markov_parameters(20), models[4].markov_parameters(20), rtol=1e-9, atol=1e-12
    )
    np.testing.assert_allclose(np.sort_complex(fresh.poles), np.sort_complex(models[4].poles), atol=1e-12)
    assert [models[n].n_states for n in (2, 4, 6, 8)] == [2, 4, 6, 8]


def test_feedthrough_switch_and_initial_state_estimate():
    rng = np.random.default_rng(10)
    true = random_system(3, 1, 1, rng)
    true = StateSpace(true.A, true.B, true.C, np.zeros((1, 1)))
    u = rng.standard_normal((600, 1))
    x0 = np.array([1.0, -2.0, 0.5])
    y = true.simulate(u, x0)
    without_d = identify(u, y, 3, feedthrough=False)
    np.testing.assert_array_equal(without_d.D, 0.0)
    assert relative_markov_error(without_d, true) < 1e-6
    with_d = identify(u, y, 3)
    assert np.abs(with_d.D).max() < 1e-8
    x0_hat = estimate_initial_state(without_d, u, y)
    np.testing.assert_allclose(without_d.simulate(u, x0_hat), y, atol=1e-7)


def test_forced_order_above_support_warns():
    rng = np.random.default_rng(12)
    true = random_system(2, 1, 1, rng)
    u = rng.standard_normal((800, 1))
    y = true.simulate(u) + 0.05 * rng.standard_normal((800, 1))
    ident = SubspaceIdentification.fit([(u, y)], block_rows=8)
    assert ident.suggested_order == 2
    with pytest.warns(OrderWarning, match="exceeds what the data support"):
        ident.model(6)


def test_tile_experiment_and_poster_preset():
    u = np.arange(6.0).reshape(3, 2)
    y = np.arange(3.0)[:, None]
    ut, yt = tile_experiment(u, y, 4)
    assert ut.shape == (12, 2) and yt.shape == (12, 1)
    np.testing.assert_array_equal(ut[3:6], u)
    assert (POSTER_PRESET.order, POSTER_PRESET.repeat) == (40, 28)
    with pytest.raises(IdentificationError, match="repeat must be at least 1"):
        tile_experiment(u, y, 0)


# --------------------------------------------------------------------- bad input
def test_too_little_data_says_frames_needed_and_repeat():
    rng = np.random.default_rng(13)
    u = rng.standard_normal((152, 3))
    y = rng.standard_normal((152, 3))
    with pytest.raises(IdentificationError, match=r"order 40 .* at least \d+ frames.*repeat=2"):
        SubspaceIdentification.fit([(u, y)], max_order=40)
    ident = SubspaceIdentification.fit([(u, y)])
    with pytest.raises(IdentificationError, match=r"order 40 is above the limit.*frames.*repeat="):
        ident.model(40)
    # the poster's repetition makes order 40 run, with a warning that the data do not support it
    with pytest.warns(OrderWarning):
        est = estimate([(u, y)], POSTER_PRESET.order, repeat=POSTER_PRESET.repeat)
    assert est.order == 40 and est.system.is_stable


@pytest.mark.parametrize(
    ("experiments", "match"),
    [
        (
            [(np.ones((50, 1)), np.ones((50, 1))), (np.ones((40, 1)), np.ones((41, 1)))],
            "experiment 1: u has 40 frames but y has 41",
        ),
        (
            [(np.ones((50, 1)), np.ones((50, 1))), (np.ones((50, 2)), np.ones((50, 1)))],
            "experiment 1: has 2 inputs",
        ),
        ([(np.ones(50), np.ones((50, 1)))], r"experiment 0: u must be 2-D"),
        ([], "no experiments"),
        ((np.ones((50, 1)), np.ones((50, 1))), r"list of \(u, y\) pairs"),
    ],
)
def test_bad_experiments(experiments, match):
    with pytest.raises(IdentificationError, match=match):
        SubspaceIdentification.fit(experiments)


def test_nan_names_experiment_and_frame():
    u = np.random.default_rng(0).standard_normal((100, 2))
    y = u[:, :1].copy()
    y[37, 0] = np.nan
    with pytest.raises(IdentificationError, match=r"experiment 1: y is not finite .* at frame 37, channel 0"):
        SubspaceIdentification.fit([(u, u[:, :1]), (u, y)])


def test_explicit_block_rows_too_large_for_an_experiment():
    u = np.ones((30, 1))
    with pytest.raises(
        IdentificationError, match="experiment 0 has 30 frames, fewer than 2 \\* block_rows = 40"
    ):
        SubspaceIdentification.fit([(u, u)], block_rows=20)


@pytest.mark.filterwarnings("ignore::explorer.errors.OrderWarning")
def test_inputs_are_not_mutated():
    rng = np.random.default_rng(14)
    u = rng.standard_normal((300, 1))
    y = np.cumsum(u, axis=0) * 0.1
    u0, y0 = u.copy(), y.copy()
    identify(u, y, 2, repeat=2)
    np.testing.assert_array_equal(u, u0)
    np.testing.assert_array_equal(y, y0)


# --------------------------------------------------------------------- real data
def test_real_xia_jump_pair(shared_data):
    from explorer.formats.bvh import read_bvh

    adult = read_bvh(shared_file(shared_data, "xia/neutral_16_000.bvh")).to_motion()
    child = read_bvh(shared_file(shared_data, "xia/childlike_16_000.bvh")).to_motion()
    j = adult.skeleton.names.index("LeftHand") if "LeftHand" in adult.skeleton.names else -1

    def channels(motion, length):
        rel = motion.positions[:, j] - motion.positions[:, 0]
        grid = np.linspace(0, len(rel) - 1, length)
        res = np.stack([np.interp(grid, np.arange(len(rel)), rel[:, c]) for c in range(3)], axis=1)
        return (res - res.mean(axis=0)) / res.std(axis=0)

    T = min(adult.n_frames, child.n_frames)
    u, y = channels(adult, T), channels(child, T)
    ident = SubspaceIdentification.fit([(u, y)], dt=1 / adult.fps)
    est = ident.estimate()
    assert 1 <= est.order <= ident.max_order
    assert est.system.is_stable and est.system.dt == pytest.approx(1 / adult.fps)
    assert est.fit.mean() > 0.5  # a linear filter of the adult hand explains most of the child's
    with pytest.warns(OrderWarning):
        poster = estimate([(u, y)], 40, repeat=28)
    assert poster.system.is_stable and poster.fit.mean() > est.fit.mean() - 0.05


# ------------------------------------------------------- fast paths for long data
def stacked_hankel(pairs, k):
    """[U_f | U_p | Y_p | Y_f] of all experiments, built directly (the reference)."""
    rows = []
    for u, y in pairs:
        for j in range(u.shape[0] - 2 * k + 1):
            rows.append(
                np.concatenate(
                    [
                        u[j + k : j + 2 * k].ravel(),
                        u[j : j + k].ravel(),
                        y[j : j + k].ravel(),
                        y[j + k : j + 2 * k].ravel(),
                    ]
                )
            )
    return np.array(rows)


def noisy_pairs(rng, lengths, noise=0.05, n=6, m=2, p=2):
    true = random_system(n, m, p, rng)
    pairs = []
    for T in lengths:
        u = rng.standard_normal((T, m))
        y = true.simulate(u, rng.standard_normal(n))
        pairs.append((u, y + noise * y.std(axis=0) * rng.standard_normal(y.shape)))
    return true, pairs


def test_chunked_factorizations_equal_one_qr_of_the_stacked_hankel(monkeypatch):
    monkeypatch.setattr(
        hankel, "_CHUNK_ENTRIES", 1000
    )  # 40 columns: chunks of 40 rows, several per experiment
    rng = np.random.default_rng(20)
    _, pairs = noisy_pairs(rng, [150, 97, 230])
    k = 5
    chunks = list(hankel._hankel_chunks(pairs, k))
    assert len(chunks) > 3 and all(c.flags.c_contiguous for c in chunks)
    H = stacked_hankel(pairs, k)
    np.testing.assert_array_equal(np.vstack(chunks), H)
    reference = np.linalg.qr(H, mode="r")
    signs = np.sign(np.diag(reference))[:, None]
    householder = factor._householder_qr(pairs, k)
    cholesky = factor._cholesky_qr(pairs, k)
    assert cholesky is not None  # noisy data: well conditioned, the fast path is taken
    scale = np.abs(reference).max()
    np.testing.assert_allclose(
        np.sign(np.diag(householder))[:, None] * householder, signs * reference, atol=1e-12 * scale
    )
    np.testing.assert_allclose(cholesky, signs * reference, atol=1e-12 * scale)
    np.testing.assert_allclose(np.diag(cholesky) > 0, True)


def test_cholesky_path_declines_rank_deficient_hankel():
    rng = np.random.default_rng(21)
    true = random_system(4, 1, 2, rng)
    u = rng.standard_normal((600, 1))
    pairs = [(u, true.simulate(u))]  # noiseless: rank 2 k m + n < 2 k (m + p)
    assert factor._cholesky_qr(pairs, 8) is None
    L = factor._triangular_factor(pairs, 8)
    H = stacked_hankel(pairs, 8)
    np.testing.assert_allclose(np.abs(L @ L.T), np.abs(H.T @ H), atol=1e-9 * np.abs(H.T @ H).max())


@pytest.mark.parametrize("feedthrough", [True, False])
def test_modal_gram_equals_gram_of_the_time_loop_regressor(feedthrough):
    rng = np.random.default_rng(23)
    sys = random_system(5, 2, 3, rng)
    u = rng.standard_normal((200, 2))
    y = sys.simulate(u, rng.standard_normal(5)) + 0.1 * rng.standard_normal((200, 3))
    basis = input_matrices._modal_basis(sys.A, sys.C)
    assert basis is not None and np.any(basis.imag)  # a complex pair exercises the mixing of partners
    modal = input_matrices._experiment_regressors(sys.A, sys.C, u, y, basis, feedthrough)
    plain = input_matrices._experiment_regressors(
        sys.A, sys.C, u, y, None, feedthrough
    )  # loop over time steps
    n, m, p = 5, 2, 3
    to_modal = scipy.linalg.block_diag(
        basis.M, np.kron(basis.M, np.eye(m)), np.eye(p * m if feedthrough else 0), np.eye(1)
    )
    np.testing.assert_allclose(modal, plain @ to_modal, atol=1e-10 * np.abs(plain).max())
    gram, signals = input_matrices._experiment_gram(sys.A, sys.C, u, y, basis, feedthrough)
    assert signals.shape == (200, n + n * m + m + p)
    np.testing.assert_allclose(gram, modal.T @ modal, atol=1e-10 * np.abs(gram).max())


def test_decaying_responses_have_no_subnormal_numbers():
    rng = np.random.default_rng(24)
    sys = random_system(4, 1, 1, rng, rmin=0.3, rmax=0.6)
    u = rng.standard_normal((3000, 1))
    u[1000:] = 0.0  # the input stops: the filtered inputs decay as well as the free responses
    basis = input_matrices._modal_basis(sys.A, sys.C)
    W = input_matrices._modal_signals(basis, u, sys.simulate(u))[:, :8]  # the computed columns, not u and y
    tiny = np.finfo(float).tiny
    assert not np.any((W != 0) & (np.abs(W) < tiny))
    assert np.all(W[2000:, :4] == 0.0)  # 0.6 ** 2000 is far below the flush level


@pytest.mark.filterwarnings("ignore::explorer.errors.OrderWarning")
def test_training_fit_equals_simulated_fit():
    rng = np.random.default_rng(25)
    _, pairs = noisy_pairs(rng, [800, 500], noise=0.2)
    est = estimate(pairs, 6)
    simulated = np.array(
        [nrmse_fit(y, est.system.simulate(u, x0)) for (u, y), x0 in zip(pairs, est.initial_states)]
    )
    np.testing.assert_allclose(est.fit, simulated, atol=1e-9)
    assert est.fit.min() > 0.5


@pytest.mark.parametrize(
    "lam", [0.7, -0.4, 0.9 * np.exp(0.3j), 0.999 * np.exp(0.01j), (1 - 1e-4) * np.exp(1e-4j)]
)
def test_mode_filter_equals_the_first_order_recursion(lam):
    u = np.random.default_rng(24).standard_normal((3000, 2)).cumsum(axis=0)  # slow input: the hard case
    z = np.zeros((3000, 2), dtype=complex)
    for t in range(1, 3000):
        z[t] = lam * z[t - 1] + u[t - 1]
    re, im = input_matrices._mode_filter(complex(lam), u)
    scale = np.abs(z).max()
    np.testing.assert_allclose(re, z.real, atol=1e-11 * scale)
    if np.imag(lam) == 0:
        assert im is None
    else:
        np.testing.assert_allclose(im, z.imag, atol=1e-11 * scale)
    columns = np.full((3000, 4), np.nan, order="F")  # written in place, as into the signal matrix
    out = (columns[:, :2], None if im is None else columns[:, 2:])
    assert input_matrices._mode_filter(complex(lam), u, out) is out
    np.testing.assert_array_equal(out[0], re)
    if im is not None:
        np.testing.assert_array_equal(out[1], im)
