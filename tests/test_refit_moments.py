"""Issue 26: the guard's left-out fits from the full fit's window moments (no new pass over the data)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from explorer.samples.body import ADULT_BODY
from explorer.samples.walk import WalkStyle, walk_motion
from explorer.style.guard.refits import FullFit
from explorer.style.translator import Translator
from explorer.sysid import factor
from explorer.sysid.factor import _structured_gram
from explorer.sysid.moments import WindowMoments, summed_gram
from explorer.sysid.order_rule import choose_block_rows
from explorer.sysid.statespace import StateSpace
from explorer.sysid.subspace import SubspaceIdentification
from tests.test_quality_guard import planted


def _experiments(rng, lengths, m=2, p=3):
    A = np.diag([0.9, 0.7, -0.5])
    system = StateSpace(
        A, rng.standard_normal((3, m)), rng.standard_normal((p, 3)), rng.standard_normal((p, m))
    )
    out = []
    for T in lengths:
        u = np.cumsum(rng.standard_normal((T, m)), axis=0) * 0.1 + rng.standard_normal(m)
        out.append((u, system.simulate(u) + 0.01 * rng.standard_normal((T, p))))
    return out


def test_mapped_and_summed_moments_equal_the_gram_of_the_mapped_experiments():
    rng = np.random.default_rng(0)
    experiments = _experiments(rng, (200, 91, 333))
    W, b = rng.standard_normal((5, 5)), rng.standard_normal(5)
    mapped = [np.hstack([u, y]) @ W.T + b for u, y in experiments]
    k = 6
    expected = _structured_gram([(z[:, :2], z[:, 2:]) for z in mapped], k)
    moments = [WindowMoments.of(u, y, k) for u, y in experiments]
    each = summed_gram([item.mapped(W, b) for item in moments])
    together = summed_gram([WindowMoments.total(moments).mapped(W, b)])
    scale = np.abs(expected).max()
    np.testing.assert_allclose(each, expected, atol=1e-12 * scale)
    np.testing.assert_allclose(together, expected, atol=1e-12 * scale)
    with pytest.raises(ValueError, match="different block rows"):
        WindowMoments.total([moments[0], WindowMoments.of(*experiments[1], k + 1)])


def test_a_fit_given_its_gram_finds_the_same_model():
    rng = np.random.default_rng(1)
    experiments = _experiments(rng, (400, 300))
    k = choose_block_rows([400, 300], 2, 3, max_order=3)
    gram = summed_gram([WindowMoments.of(u, y, k) for u, y in experiments])
    plain = SubspaceIdentification.fit(experiments, max_order=3)
    given = SubspaceIdentification.fit(experiments, max_order=3, gram=gram)
    assert given.block_rows == plain.block_rows == k
    np.testing.assert_allclose(given.singular_values, plain.singular_values, rtol=1e-6)
    assert given.suggested_order == plain.suggested_order
    np.testing.assert_allclose(
        np.sort_complex(given.model(3).poles), np.sort_complex(plain.model(3).poles), atol=1e-6
    )
    with pytest.raises(ValueError, match="block rows"):
        SubspaceIdentification.fit(experiments, max_order=3, gram=gram[:-1, :-1])


def test_an_inaccurate_gram_factor_falls_back_to_the_passes_over_the_data():
    rng = np.random.default_rng(2)
    u = rng.standard_normal((300, 1))
    experiments = [(u, np.hstack([u, u]))]  # y = [u, u]: a rank-deficient Hankel matrix
    k = choose_block_rows([300], 1, 2, max_order=2)
    gram = summed_gram([WindowMoments.of(*experiments[0], k)])
    assert factor._gram_factor(gram, 300 - 2 * k + 1) is None
    plain = SubspaceIdentification.fit(experiments, max_order=2)
    given = SubspaceIdentification.fit(experiments, max_order=2, gram=gram)
    np.testing.assert_allclose(
        given.singular_values, plain.singular_values, atol=1e-9 * plain.singular_values[0]
    )


@pytest.fixture(scope="module")
def three_pairs():
    styles = {
        "walk": WalkStyle(),
        "march": WalkStyle(period=1.3, stride=0.9, lift=0.25, arm_swing=0.6),
        "stroll": WalkStyle(period=1.1, stride=0.6, lift=0.1, arm_swing=0.4),
    }
    rng = np.random.default_rng(3)
    out = []
    for name, style in styles.items():
        adult = walk_motion(ADULT_BODY, style, cycles=3, fps=30.0, name=name)[0]
        # marker noise of 1 mm: noise-free procedural motion makes Hankel matrices too
        # ill-conditioned for a factor of the Gram matrix alone (they all take the passes)
        noisy = [
            m.with_positions(m.positions + 0.001 * rng.standard_normal(m.positions.shape))
            for m in (adult, planted(adult))
        ]
        out.append(tuple(noisy))
    return out


def test_the_guard_from_shared_moments_equals_the_guard_from_new_passes(three_pairs, monkeypatch):
    accepted = []
    real_factor = factor._gram_factor

    def spying(*args):
        found = real_factor(*args)
        accepted.append(found is not None)
        return found

    monkeypatch.setattr(factor, "_gram_factor", spying)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        shared = Translator(progress=False).fit(three_pairs)
        monkeypatch.setattr(FullFit, "with_grams", lambda self, jobs, *args: jobs)
        passes = Translator(progress=False).fit(three_pairs)
    assert sum(accepted) > 0.5 * len(accepted) > 0  # the left-out fits took their factors from the moments
    for name in ("weights", "known", "input_low", "input_high"):
        np.testing.assert_allclose(getattr(shared.guard_, name), getattr(passes.guard_, name), atol=1e-6)
    assert shared.guard_.rate_errors == pytest.approx(passes.guard_.rate_errors, abs=1e-9)
    for model_a, model_b in zip(shared.models_, passes.models_):  # the full fit is untouched
        if model_a.system is not None:
            for matrix in ("A", "B", "C", "D"):
                assert np.array_equal(getattr(model_a.system, matrix), getattr(model_b.system, matrix))
    adult = three_pairs[0][0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a, b = shared.translate(adult).motion, passes.translate(adult).motion
    assert np.abs(a.positions - b.positions).max() < 1e-6 * adult.height
