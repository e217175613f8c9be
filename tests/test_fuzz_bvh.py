"""Fuzz: mutated BVH files (generated samples and real captures) through every command.

Each example is a seed file cropped to a few frames and one to three mutations
(:mod:`fuzz_tools`); the outcome must be success with finite output or one
``ExplorerError`` line (:func:`fuzz_tools.check_command`). Hypothesis runs with a fixed
seed (``derandomize``) and a bounded number of examples, so the suite is the same on every
run and fast enough for CI.
"""

from __future__ import annotations

import pytest
from fuzz_tools import (
    BVH_MUTATIONS,
    SAMPLES,
    crop_bvh,
    deep_bvh,
    fuzz_file,
    mutate,
)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

FUZZ = settings(
    derandomize=True,
    max_examples=80,
    deadline=None,
    database=None,
    suppress_health_check=list(HealthCheck),
)
STEPS = st.lists(
    st.tuples(st.sampled_from(list(BVH_MUTATIONS)), st.integers(0, 10**6)), min_size=1, max_size=2
)
GENERATED = {
    name: crop_bvh((SAMPLES / name).read_text(), 32) for name in ("adult_jump.bvh", "adult2_jump.bvh")
}
REAL = ("xia/neutral_16_000.bvh", "bandai/dataset-1_bye_normal_001.bvh", "xia/childlike_01_000.bvh")


@FUZZ
@given(seed=st.sampled_from(sorted(GENERATED)), steps=STEPS)
def test_mutated_generated_bvh(tmp_path_factory, seed, steps):
    work = tmp_path_factory.mktemp("fuzz-bvh")
    fuzz_file(mutate(GENERATED[seed], steps, BVH_MUTATIONS), work, ".bvh", heavy=steps[0][1] % 2 == 0)


_REAL: dict[str, str] = {}


def real_seeds(shared_data) -> dict[str, str]:
    """The real seeds, read once and cropped in memory (never copied into the project)."""
    if not _REAL:
        for relative in REAL:
            path = shared_data / relative
            if path.is_file():
                _REAL[relative] = crop_bvh(path.read_text(), 32)
    if not _REAL:
        pytest.skip("none of the real BVH seeds is in ../shared/data")
    return _REAL


@settings(FUZZ, max_examples=40)
@given(data=st.data(), steps=STEPS)
def test_mutated_real_bvh(tmp_path_factory, shared_data, data, steps):
    seeds = real_seeds(shared_data)
    seed = data.draw(st.sampled_from(sorted(seeds)))
    work = tmp_path_factory.mktemp("fuzz-real")
    fuzz_file(mutate(seeds[seed], steps, BVH_MUTATIONS), work, ".bvh", heavy=steps[0][1] % 3 == 0)


@settings(FUZZ, max_examples=12)
@given(depth=st.sampled_from([1, 2, 255, 256, 257, 1000]), frames=st.integers(0, 2), duplicate=st.booleans())
def test_deep_and_odd_hierarchies(tmp_path_factory, depth, frames, duplicate):
    work = tmp_path_factory.mktemp("fuzz-deep")
    fuzz_file(deep_bvh(depth, frames, duplicate).encode(), work, ".bvh", heavy=depth < 10)
