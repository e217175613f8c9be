"""B and D for a start at equilibrium: the vectorized regressors equal the time loop's."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from scipy.signal import fftconvolve
from test_subspace import random_system

from explorer.sysid import equilibrium
from explorer.sysid.equilibrium import equilibrium_bd
from explorer.sysid.statespace import StateSpace


def loop_regressors(A, C, u, feedthrough):
    """The regressors as they were computed before: Markov matrices by a loop over time steps."""
    n, m = A.shape[0], u.shape[1]
    p, T = C.shape[0], u.shape[0]
    markov = np.empty((T, p, n))
    markov[0] = C
    for k in range(1, T):
        markov[k] = markov[k - 1] @ A
    deviation = u - u[0]
    resp = np.zeros((T, p, n, m))
    if T > 1:
        full = fftconvolve(markov[: T - 1, :, :, None], deviation[: T - 1, None, None, :], axes=0)
        resp[1:] = full[: T - 1]
    resp += (C @ np.linalg.inv(np.eye(n) - A))[None, :, :, None] * u[0][None, None, None, :]
    blocks = [resp.reshape(T * p, n * m)]
    if feedthrough:
        blocks.append(np.einsum("tj,pq->tpqj", u, np.eye(p)).reshape(T * p, p * m))
    return np.hstack(blocks)


def loop_equilibrium_bd(A, C, experiments, feedthrough, ridge):
    n, p, m = A.shape[0], C.shape[0], experiments[0][0].shape[1]
    phis = [loop_regressors(A, C, u, feedthrough) for u, _ in experiments]
    gram = sum(phi.T @ phi for phi in phis)
    rhs = sum(phi.T @ y.reshape(-1) for phi, (_, y) in zip(phis, experiments))
    shrink = max(ridge, 1e-12) * np.trace(gram) / gram.shape[0]
    theta = scipy.linalg.solve(gram + shrink * np.eye(gram.shape[0]), rhs, assume_a="pos")
    D = theta[n * m :].reshape(p, m) if feedthrough else np.zeros((p, m))
    return theta[: n * m].reshape(n, m), D


@pytest.mark.parametrize(("n", "m", "p", "T"), [(1, 1, 1, 7), (4, 2, 3, 300), (9, 3, 2, 1000), (2, 1, 1, 2)])
def test_markov_matrices_by_doubling_equal_the_loop(n, m, p, T):
    rng = np.random.default_rng(n * T)
    sys = random_system(n, m, p, rng)
    markov = equilibrium._markov(sys.A, sys.C, T)
    reference = np.empty((T, p, n))
    reference[0] = sys.C
    for k in range(1, T):
        reference[k] = reference[k - 1] @ sys.A
    # A^(2^j) by squaring rounds differently from step-by-step products: equal to rounding
    np.testing.assert_allclose(markov, reference, rtol=1e-8, atol=1e-11 * np.abs(reference).max())


@pytest.mark.parametrize("feedthrough", [True, False])
@pytest.mark.parametrize(("n", "m", "p"), [(1, 1, 1), (5, 2, 3), (8, 3, 3)])
def test_vectorized_regressors_and_estimate_equal_the_loop_version(n, m, p, feedthrough):
    rng = np.random.default_rng(10 * n + m)
    sys = random_system(n, m, p, rng)
    experiments = []
    for T in (400, 250):
        u = rng.standard_normal((T, m)) + rng.standard_normal(m)  # an offset: u[0] matters
        experiments.append((u, sys.simulate(u) + 0.1 * rng.standard_normal((T, p))))
    u = experiments[0][0]
    reference = loop_regressors(sys.A, sys.C, u, feedthrough)
    np.testing.assert_allclose(
        equilibrium._regressors(sys.A, sys.C, u, feedthrough), reference, atol=1e-11 * np.abs(reference).max()
    )
    y = experiments[0][1]
    gram, rhs = equilibrium._normal_equations_modal(sys.A, sys.C, [(u, y)], feedthrough)
    gram_ref, rhs_ref = reference.T @ reference, reference.T @ y.reshape(-1)
    np.testing.assert_allclose(gram, gram_ref, atol=1e-10 * np.abs(gram_ref).max())
    np.testing.assert_allclose(rhs, rhs_ref, atol=1e-10 * np.abs(rhs_ref).max())
    for ridge in (0.0, 0.1):
        B, D = equilibrium_bd(sys.A, sys.C, experiments, feedthrough, ridge)
        B_ref, D_ref = loop_equilibrium_bd(sys.A, sys.C, experiments, feedthrough, ridge)
        np.testing.assert_allclose(B, B_ref, rtol=1e-8, atol=1e-10)
        np.testing.assert_allclose(D, D_ref, rtol=1e-8, atol=1e-10)


def test_defective_state_matrix_takes_the_fft_path_with_the_same_result():
    A = np.array([[0.9, 1.0], [0.0, 0.9]])  # a Jordan block: no eigenbasis
    C = np.array([[1.0, 0.5]])
    u = np.random.default_rng(3).standard_normal((300, 1)) + 1.0
    assert equilibrium._responses_modal(A, C, u - u[0]) is None
    assert equilibrium._normal_equations_modal(A, C, [(u, u)], True) is None
    reference = loop_regressors(A, C, u, True)
    vectorized = equilibrium._regressors(A, C, u, True)
    np.testing.assert_allclose(vectorized, reference, atol=1e-10 * np.abs(reference).max())


def test_equilibrium_fit_recovers_a_system_that_starts_at_equilibrium():
    rng = np.random.default_rng(4)
    sys = random_system(4, 2, 2, rng)
    u = rng.standard_normal((600, 2)) + 2.0
    x0 = np.linalg.solve(np.eye(4) - sys.A, sys.B @ u[0])
    y = sys.simulate(u, x0)
    B, D = equilibrium_bd(sys.A, sys.C, [(u, y)], True, 0.0)
    fitted = StateSpace(sys.A, B, sys.C, D)
    np.testing.assert_allclose(fitted.simulate(u, np.linalg.solve(np.eye(4) - sys.A, B @ u[0])), y, atol=1e-6)


def test_eigenbasis_is_computed_once_for_all_experiments(monkeypatch):
    rng = np.random.default_rng(12)
    sys = random_system(6, 2, 2, rng)
    experiments = []
    for T in (300, 200, 250):
        u = rng.standard_normal((T, 2)) + 0.5
        experiments.append((u, sys.simulate(u) + 0.05 * rng.standard_normal((T, 2))))
    B_ref, D_ref = loop_equilibrium_bd(sys.A, sys.C, experiments, True, 0.0)
    calls = []
    real = equilibrium._eigenbasis
    monkeypatch.setattr(equilibrium, "_eigenbasis", lambda *a: calls.append(1) or real(*a))
    B, D = equilibrium_bd(sys.A, sys.C, experiments)
    assert calls == [1]
    np.testing.assert_allclose(B, B_ref, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(D, D_ref, rtol=1e-8, atol=1e-10)
