"""Issue 26: the guard's left-out fits keep the full fit's dynamics, with B and D from moments
of the full fit's experiments (no identification, no new pass over the data)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from explorer.samples.body import ADULT_BODY
from explorer.samples.walk import WalkStyle, walk_motion
from explorer.style.guard import refits
from explorer.style.guard.refits import FullFit
from explorer.style.translator import Translator
from explorer.sysid.equilibrium import equilibrium_bd
from explorer.sysid.signal_moments import SignalMoments, equilibrium_bd_from_moments
from explorer.sysid.statespace import StateSpace
from tests.test_quality_guard import planted


def _experiments(rng, A, lengths, m=2, p=3):
    n = A.shape[0]
    system = StateSpace(
        A, rng.standard_normal((n, m)), rng.standard_normal((p, n)), rng.standard_normal((p, m))
    )
    out = []
    for T in lengths:
        u = np.cumsum(rng.standard_normal((T, m)), axis=0) * 0.1 + rng.standard_normal(m)
        out.append((u, system.simulate(u) + 0.01 * rng.standard_normal((T, p))))
    return system, out


def _mapped(experiments, W, b, m):
    return [tuple(np.split(np.hstack([u, y]) @ W.T + b, [m], axis=1)) for u, y in experiments]


@pytest.mark.parametrize("feedthrough", [True, False])
def test_mapped_and_summed_moments_give_the_b_and_d_of_the_mapped_experiments(feedthrough):
    rng = np.random.default_rng(0)
    A = np.array([[0.9, 0.2, 0.0], [-0.2, 0.9, 0.0], [0.0, 0.0, 0.5]])  # a conjugate pair and a real pole
    m, p = 2, 3
    system, experiments = _experiments(rng, A, (200, 91, 333), m, p)
    W = np.eye(m + p) + 0.1 * rng.standard_normal((m + p, m + p))
    W[:m, m:] = 0.0  # new inputs from the inputs alone (a renormalization), outputs from both
    b = rng.standard_normal(m + p)
    C = 1.1 * system.C
    expected = equilibrium_bd(A, C, _mapped(experiments, W, b, m), feedthrough, 1e-3)
    each = [SignalMoments.of(A, [e]) for e in experiments]
    for moments in (
        SignalMoments.total(each).mapped(W, b),  # summed, then mapped once
        SignalMoments.total([item.mapped(W, b) for item in each]),
        SignalMoments.of(A, experiments).mapped(W, b),  # filtered together
    ):
        found = equilibrium_bd_from_moments(A, C, moments, feedthrough, 1e-3)
        for got, want in zip(found, expected):
            np.testing.assert_allclose(got, want, atol=1e-12 * np.abs(want).max(initial=1.0))
    if not feedthrough:
        assert not found[1].any()


def test_moments_refuse_what_they_cannot_map():
    rng = np.random.default_rng(1)
    A = np.diag([0.8, 0.6])
    _, experiments = _experiments(rng, A, (120,))
    moments = SignalMoments.of(A, experiments)
    W = np.eye(5)
    W[0, 3] = 0.5  # an input from an output: its filters are not the inputs' filters
    with pytest.raises(ValueError, match="depend on the outputs"):
        moments.mapped(W, np.zeros(5))
    other = SignalMoments.of(np.diag([0.8, 0.5]), experiments)
    with pytest.raises(ValueError, match="different state matrices"):
        SignalMoments.total([moments, other])
    jordan = np.array([[0.5, 1.0], [0.0, 0.5]])  # defective: no eigenbasis, the fit takes the regressors
    assert SignalMoments.of(jordan, experiments) is None


@pytest.fixture(scope="module")
def three_pairs():
    styles = {
        "walk": WalkStyle(),
        "march": WalkStyle(period=1.3, stride=0.9, lift=0.25, arm_swing=0.6),
        "stroll": WalkStyle(period=1.1, stride=0.6, lift=0.1, arm_swing=0.4),
    }
    out = []
    for name, style in styles.items():
        adult = walk_motion(ADULT_BODY, style, cycles=3, fps=30.0, name=name)[0]
        out.append((adult, planted(adult)))
    return out


def _fit(pairs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Translator(progress=False).fit(pairs)


def test_the_left_out_fits_keep_the_full_fits_dynamics(three_pairs, monkeypatch):
    seen = []
    real = FullFit.with_dynamics

    def spying(self, jobs, *args):
        out = real(self, jobs, *args)
        seen.append(out)
        return out

    monkeypatch.setattr(FullFit, "with_dynamics", spying)
    fitted = _fit(three_pairs)
    full = {model.name: model for model in fitted.models_}
    assert len(seen) == 2 * len(three_pairs)  # left one out, and first halves
    for jobs in seen:
        with_system = [job for job in jobs if job.system is not None]
        assert len(with_system) == sum(model.system is not None for model in fitted.models_)
        for job in with_system:
            mine = full[job.name].system
            assert np.array_equal(job.system.A, mine.A)
            # C in the left-out fit's output coordinates: each output row scaled by one factor
            rows = np.arange(mine.C.shape[0])
            largest = mine.C[rows, np.abs(mine.C).argmax(axis=1)]
            scale = job.system.C[rows, np.abs(mine.C).argmax(axis=1)] / np.where(largest == 0, 1.0, largest)
            np.testing.assert_allclose(job.system.C, scale[:, None] * mine.C, rtol=1e-12, atol=1e-15)
            assert not np.allclose(job.system.B, mine.B)  # B and D are the left-out fit's own


def test_the_guard_from_moments_equals_the_guard_from_the_regressors(three_pairs, monkeypatch):
    moments = _fit(three_pairs)
    # every A "defective": each left-out fit solves B and D from its renormalized experiments
    monkeypatch.setattr(refits.SignalMoments, "of", classmethod(lambda cls, *args, **kwargs: None))
    regressors = _fit(three_pairs)
    for name in ("weights", "known", "input_low", "input_high"):
        np.testing.assert_allclose(getattr(moments.guard_, name), getattr(regressors.guard_, name), atol=1e-8)
    assert moments.guard_.rate_errors == pytest.approx(regressors.guard_.rate_errors, abs=1e-9)
    for model_a, model_b in zip(moments.models_, regressors.models_):  # the full fit is untouched
        if model_a.system is not None:
            for matrix in ("A", "B", "C", "D"):
                assert np.array_equal(getattr(model_a.system, matrix), getattr(model_b.system, matrix))
    adult = three_pairs[0][0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a, b = moments.translate(adult).motion, regressors.translate(adult).motion
    assert np.abs(a.positions - b.positions).max() < 1e-8 * adult.height
