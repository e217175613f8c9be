"""A fit and a translation give the same motion in this process, in local worker processes and
on a Dask cluster, and the foot clean-up does not turn a difference in the last bits into
a different set of planted frames."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from explorer.batch.executors import make_executor
from explorer.export.planted import planted_bvh
from explorer.formats.io import load_motion
from explorer.ik.footik import keep_contacts
from explorer.motion.contacts import CONTACT_HEIGHT, contact_weights, detect_contacts, legs
from explorer.motion.motion import Motion
from explorer.samples.walk import walk_motion
from explorer.style.translator import Translator
from explorer.threads import blas_threads

SAMPLES = Path(__file__).resolve().parents[1] / "data_samples"
TOLERANCE = 1e-6
"""Of the height: the largest difference allowed between executors."""


def _fit(pairs, mapper=map) -> Translator:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Translator(progress=False).fit(pairs, mapper=mapper)


def translated(item: tuple[Translator, Motion]) -> tuple[np.ndarray, np.ndarray]:
    """The translation of a motion, cleaned and as written (planted export): joint positions."""
    translator, motion = item
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        translation = translator.translate(motion)
    out = translation.motion
    return out.positions, planted_bvh(out, out.skeleton, translation.contacts).to_motion().positions


@pytest.fixture(scope="module")
def sample_fit():
    """The sample pairs, their held-out adult, and the fit in this process with two BLAS
    threads asked for around it (the fit keeps its own one)."""
    adult, adult2, child = (load_motion(SAMPLES / f"{n}_jump.bvh") for n in ("adult", "adult2", "child"))
    pairs = [(adult, child), (adult2, child)]
    with blas_threads(2):
        local = _fit(pairs)
    return pairs, adult2, local, child.height


def _assert_close(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray], height: float) -> None:
    for x, y in zip(a, b):
        assert x.shape == y.shape
        assert np.max(np.abs(x - y)) <= TOLERANCE * height


def test_worker_processes_fit_and_translate_as_this_process(sample_fit):
    pairs, adult2, local, height = sample_fit
    here = translated((local, adult2))
    with make_executor(2) as executor:
        fitted = _fit(pairs, executor.map)
        there = next(iter(executor.map(translated, [(local, adult2)])))
    _assert_close(translated((fitted, adult2)), here, height)
    _assert_close(there, here, height)


def test_a_dask_cluster_fits_and_translates_as_this_process(sample_fit):
    try:
        import distributed
    except ImportError:
        pytest.skip('dask.distributed is not installed (pip install "explorer[cluster]")')
    pairs, adult2, local, height = sample_fit
    here = translated((local, adult2))
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, host="127.0.0.1"
    ) as cluster:
        with make_executor(scheduler=cluster.scheduler_address) as executor:
            fitted = _fit(pairs, executor.map)
            there = next(iter(executor.map(translated, [(local, adult2)])))
    _assert_close(translated((fitted, adult2)), here, height)
    _assert_close(there, here, height)


def _lifted(factor: float) -> Motion:
    """A standing figure whose left foot, on frames 10-49, is lifted by ``factor`` x the contact
    height limit and slides at 0.1 heights per second: planted or not depends on ``factor``."""
    motion, _ = walk_motion(cycles=1, fps=30.0)
    pos = np.repeat(motion.positions[:1], 60, axis=0)
    left = legs(motion.skeleton)[0]
    foot = list(motion.skeleton.subtree(left.ankle))
    window = np.arange(10, 50)
    pos[np.ix_(window, foot, [1])] += factor * CONTACT_HEIGHT * motion.height
    slide = 0.1 * motion.height / motion.fps * (window - window[0])
    pos[np.ix_(window, foot, [0])] += slide[:, None, None]
    return Motion(motion.skeleton, pos, motion.fps)


def test_a_foot_at_the_contact_limit_is_cleaned_alike_on_either_side_of_it():
    below, above = _lifted(1 - 1e-12), _lifted(1 + 1e-12)
    # a threshold tells the two apart (planted on 40 frames or on none) ...
    assert detect_contacts(below).mask[12:46, 0].all() and not detect_contacts(above).mask[10:50, 0].any()
    # ... the weights hardly
    assert np.max(np.abs(contact_weights(below).weights - contact_weights(above).weights)) < 1e-9
    frames = np.arange(60, dtype=float)
    cleaned = [keep_contacts(m, m, frames).positions for m in (below, above)]
    height = below.height
    assert np.max(np.abs(cleaned[0] - cleaned[1])) <= TOLERANCE * height
    planted = _lifted(0.5)  # well below the limit: pinned, so that it stops sliding
    moved = keep_contacts(planted, planted, frames).positions - planted.positions
    assert np.max(np.abs(moved[20:40])) > 0.01 * height  # mid-stretch, away from the next contact's fade


def test_a_foot_where_its_contact_weight_reaches_zero_is_cleaned_alike_on_either_side():
    """At the far end of the weights' ramp (``1 + CONTACT_SOFTNESS`` times the height limit) a
    foot is pinned by a weight of about 1e-12 or not at all: the cleaned motions agree."""
    from explorer.motion.contacts import CONTACT_SOFTNESS

    edge = 1 + CONTACT_SOFTNESS
    near, beyond = _lifted(edge - 1e-12), _lifted(edge + 1e-12)
    frames = np.arange(60, dtype=float)
    cleaned = [keep_contacts(m, m, frames).positions for m in (near, beyond)]
    assert np.max(np.abs(cleaned[0] - cleaned[1])) <= TOLERANCE * near.height
    inside = _lifted(edge - 0.1)  # well inside the ramp: pinned by a small weight, so it slides less
    moved = keep_contacts(inside, inside, frames).positions - inside.positions
    assert np.max(np.abs(moved[20:40])) > 0.01 * inside.height  # mid-stretch, as above


def test_contact_weights_fall_linearly_to_zero_beyond_the_limits():
    motion = _lifted(0.0)
    weights = contact_weights(motion).weights
    np.testing.assert_array_equal(weights[:10], 1.0)  # standing: low and still
    assert (weights[detect_contacts(motion).mask] == 1.0).all()
    for factor, expected in ((0.9, 1.0), (1.1, 0.6), (1.2, 0.2), (1.25, 0.0)):
        weight = contact_weights(_lifted(factor), speed=10.0).weights[20:40, 0]
        np.testing.assert_allclose(weight, expected, atol=1e-9)


@pytest.mark.parametrize("frames", [1, 7, 8, 9, 64, 65, 1000])
def test_the_pins_means_are_the_weighted_running_sums_both_ways(frames):
    """The pinned position of a contact stretch (:func:`~explorer.ik.footik._joined_means`,
    vectorized in blocks) against its definition, the recurrence ``run_t = a_t (v_t + run_{t-1})``
    frame by frame both ways: on weights with cuts (0), dips, tiny values and whole stretches of 1,
    at lengths about the block size."""
    from explorer.ik.footik import _joined_means

    rng = np.random.default_rng(frames)
    weight = np.clip(2 * np.sin(np.arange(frames)[:, None] * 0.07 + np.arange(2)), 0.0, 1.0)
    weight[::5] *= rng.uniform(size=weight[::5].shape)
    weight[rng.uniform(size=weight.shape) < 0.02] = 1e-250
    x = rng.standard_normal((frames, 2, 3))
    values = np.concatenate([x, np.ones((frames, 2, 1))], axis=-1)
    ways = []
    for order in (range(frames), range(frames - 1, -1, -1)):
        run, sums = np.zeros((2, 4)), np.zeros_like(values)
        for t in order:
            run = weight[t, :, None] * (values[t] + run)
            sums[t] = run
        ways.append(sums)
    total = ways[0] + ways[1] - weight[..., None] * values
    expected = np.where(total[..., -1:] > 0, total[..., :-1] / np.maximum(total[..., -1:], 1e-300), 0.0)
    np.testing.assert_allclose(_joined_means(x, weight), expected, rtol=1e-12, atol=1e-12)
    whole = np.ones((frames, 1))  # one stretch: its plain mean on every frame
    np.testing.assert_allclose(
        _joined_means(x[:, :1], whole), np.broadcast_to(x[:, :1].mean(axis=0), x[:, :1].shape), atol=1e-12
    )
