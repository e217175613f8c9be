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
from tests.test_subspace import _rotation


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


SYSTEMS = {
    # a conjugate pair and a real pole, two inputs
    "pair and real": (np.block([[_rotation(0.92, 0.22), np.zeros((2, 1))], [np.zeros((1, 2)), 0.5]]), 2),
    # a pair within 1e-3 of 1 (the complex first-order filter) and a repeated real pole, one input
    "slow pair, repeated pole": (
        np.block([[_rotation(0.9996, 5e-4), np.zeros((2, 2))], [np.zeros((2, 2)), 0.6 * np.eye(2)]]),
        1,
    ),
}


@pytest.mark.parametrize("feedthrough", [True, False])
@pytest.mark.parametrize("name", list(SYSTEMS))
def test_mapped_and_summed_moments_give_the_b_and_d_of_the_mapped_experiments(name, feedthrough):
    rng = np.random.default_rng(0)
    T = rng.standard_normal((SYSTEMS[name][0].shape[0],) * 2) * 0.3 + np.eye(SYSTEMS[name][0].shape[0])
    A = T @ SYSTEMS[name][0] @ np.linalg.inv(T)  # not in its eigenbasis
    m, p = SYSTEMS[name][1], 3
    system, experiments = _experiments(rng, A, (200, 91, 333), m, p)
    W = np.eye(m + p) + 0.1 * rng.standard_normal((m + p, m + p))
    W[:m, m:] = 0.0  # new inputs from the inputs alone (a renormalization), outputs from both
    b = rng.standard_normal(m + p)
    C = 1.1 * system.C
    mapped = _mapped(experiments, W, b, m)
    expected = equilibrium_bd(A, C, mapped, feedthrough, 1e-3)
    each = [SignalMoments.of(A, [e]) for e in experiments]
    for moments in (
        SignalMoments.total(each).mapped(W, b),  # summed, then mapped once
        SignalMoments.total([item.mapped(W, b) for item in each]),
        SignalMoments.of(A, experiments).mapped(W, b),  # filtered together
        # two mapped, one already in the new coordinates (a half-split fit's own first half)
        SignalMoments.total(
            [SignalMoments.total(each[:2]).mapped(W, b), SignalMoments.of(A, mapped[2:], like=each[0])]
        ),
    ):
        B, D = equilibrium_bd_from_moments(C, moments, feedthrough, 1e-3)
        np.testing.assert_allclose(B, expected[0], atol=1e-10 * np.abs(expected[0]).max())
        np.testing.assert_allclose(D, expected[1], atol=1e-10 * np.abs(expected[1]).max(initial=1.0))
        assert feedthrough or not D.any()


def test_moments_refuse_what_they_cannot_map():
    rng = np.random.default_rng(1)
    A = np.diag([0.8, 0.6])
    system, experiments = _experiments(rng, A, (120,))
    moments = SignalMoments.of(A, experiments)
    W = np.eye(5)
    W[0, 3] = 0.5  # an input from an output: its filters are not the inputs' filters
    with pytest.raises(ValueError, match="depend on the outputs"):
        moments.mapped(W, np.zeros(5))
    with pytest.raises(ValueError, match="need"):
        moments.mapped(np.eye(4), np.zeros(4))
    with pytest.raises(ValueError, match="need"):
        equilibrium_bd_from_moments(system.C[:2], moments)
    # the same poles, other eigenvectors: another state matrix
    other = np.array([[0.8, 0.3], [0.0, 0.6]])
    with pytest.raises(ValueError, match="different state matrices"):
        SignalMoments.total([moments, SignalMoments.of(other, experiments)])
    with pytest.raises(ValueError, match="another state matrix"):
        SignalMoments.of(other, experiments, like=moments)
    with pytest.raises(ValueError, match="no moments"):
        SignalMoments.total([])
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

    def spying(self, jobs, pairs, data, settings):
        out = real(self, jobs, pairs, data, settings)
        # the left-out fit's output coordinates against the full fit's: y' = a y + b per channel
        joined = [
            np.concatenate([c.std, r.std])
            for c, r in ((self.child_stats, self.rate_stats), (data.child_stats, data.rate_stats))
        ]
        seen.append((out, joined[0] / joined[1]))
        return out

    monkeypatch.setattr(FullFit, "with_dynamics", spying)
    fitted = _fit(three_pairs)
    full = {model.name: model for model in fitted.models_}
    assert len(seen) == 2 * len(three_pairs)  # left one out, and first halves
    for jobs, scale in seen:
        with_system = [job for job in jobs if job.system is not None]
        assert len(with_system) == sum(model.system is not None for model in fitted.models_)
        for job in with_system:
            mine = full[job.name].system
            assert np.array_equal(job.system.A, mine.A)
            # C in the left-out fit's output coordinates: its rows scaled by the deviations' ratio
            np.testing.assert_array_equal(job.system.C, scale[job.outputs][:, None] * mine.C)
            assert not np.allclose(job.system.B, mine.B)  # B and D are the left-out fit's own
        assert np.ptp(scale) > 0.05  # the left-out fits' normalizations do differ


@pytest.mark.parametrize("shared_adult", [False, True])
def test_the_guard_from_moments_equals_the_guard_from_the_regressors(three_pairs, shared_adult, monkeypatch):
    pairs = list(three_pairs)
    if shared_adult:  # two children imitating one adult clip: the pairs are told apart by both motions
        adult = pairs[0][0]
        pairs[1] = (adult, planted(adult, tempo=1.1))
    moments = _fit(pairs)
    # every A "defective": each left-out fit solves B and D from its renormalized experiments
    monkeypatch.setattr(refits.SignalMoments, "of", classmethod(lambda cls, *args, **kwargs: None))
    regressors = _fit(pairs)
    for name in ("weights", "known", "input_low", "input_high"):
        np.testing.assert_allclose(getattr(moments.guard_, name), getattr(regressors.guard_, name), atol=1e-8)
    assert moments.guard_.rate_errors == pytest.approx(regressors.guard_.rate_errors, abs=1e-9)
    for model_a, model_b in zip(moments.models_, regressors.models_):  # the full fit is untouched
        if model_a.system is not None:
            for matrix in ("A", "B", "C", "D"):
                assert np.array_equal(getattr(model_a.system, matrix), getattr(model_b.system, matrix))
    adult = pairs[0][0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a, b = moments.translate(adult).motion, regressors.translate(adult).motion
    assert np.abs(a.positions - b.positions).max() < 1e-8 * adult.height


def test_the_guard_aligns_nothing_given_the_alignments(three_pairs, monkeypatch):
    """The half-split validation takes each first half's correspondence from its pair's
    alignment (:meth:`MotionAlignment.head`), not a new alignment."""
    from explorer.style import training

    aligned = _fit(three_pairs).alignments_
    calls = []
    real = training.align_motions  # the translator's aligner calls this name
    monkeypatch.setattr(training, "align_motions", lambda *a, **k: calls.append(1) or real(*a, **k))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fitted = Translator(progress=False).fit(three_pairs, aligned)
    assert calls == [] and fitted.guard_.known is not None


def test_jobs_with_a_known_system_stay_in_process(three_pairs):
    """A left-out fit's jobs carry their system: nothing for an executor's workers to do."""
    sent = []

    def mapper(function, items):
        items = list(items)
        sent.extend(getattr(item, "system", None) is not None for item in items)
        return map(function, items)

    serial = _fit(three_pairs)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        mapped = Translator(progress=False).fit(three_pairs, mapper=mapper)
    assert sent and not any(sent)
    np.testing.assert_array_equal(mapped.guard_.weights, serial.guard_.weights)
