"""BLAS threads: fitting through the Python API runs with the command line's one thread."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

import explorer.sysid.subspace as subspace
from explorer.formats.bvh import read_bvh
from explorer.style.translator import Translator
from explorer.sysid.factor import _triangular_factor
from explorer.threads import (
    FIT_BLAS_THREADS,
    blas_threads,
    default_blas_threads,
    fixed_blas_threads,
    limit_blas_threads,
)


def blas_thread_counts() -> list[int]:
    return [pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas"]


@pytest.fixture
def two_threads(monkeypatch):
    """BLAS at 2 threads outside the call (as for an API user without OPENBLAS_NUM_THREADS)."""
    for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        monkeypatch.delenv(name, raising=False)
    with threadpool_limits(limits=2, user_api="blas"):
        if not blas_thread_counts() or max(blas_thread_counts()) < 2:
            pytest.skip("the BLAS here cannot run 2 threads")
        yield


def test_default_limit_is_one_or_what_the_user_set(monkeypatch):
    for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        monkeypatch.delenv(name, raising=False)
    assert default_blas_threads() == 1
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    assert default_blas_threads() == 3
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    assert default_blas_threads() == 2
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "many")  # not a count: the next variable
    assert default_blas_threads() == 3


def test_context_manager_limits_and_restores(two_threads):
    with blas_threads():
        assert set(blas_thread_counts()) == {1}
        with blas_threads():  # nested without a limit: the outer one stays
            assert set(blas_thread_counts()) == {1}
        with blas_threads(3):  # an explicit nested limit applies inside its block
            assert set(blas_thread_counts()) == {3}
            with blas_threads():
                assert set(blas_thread_counts()) == {3}
        assert set(blas_thread_counts()) == {1}
    assert max(blas_thread_counts()) == 2

    @limit_blas_threads
    def inside():
        return blas_thread_counts()

    assert set(inside()) == {1}
    assert max(blas_thread_counts()) == 2


def test_translator_fit_runs_with_one_blas_thread(two_threads, monkeypatch):
    samples = Path(__file__).resolve().parents[1] / "data_samples"
    pair = tuple(read_bvh(samples / name).to_motion() for name in ("adult_jump.bvh", "child_jump.bvh"))
    seen = []
    real_fit = subspace.SubspaceIdentification.fit.__func__

    def spying_fit(cls, *args, **kwargs):
        seen.append(blas_thread_counts())
        return real_fit(cls, *args, **kwargs)

    monkeypatch.setattr(subspace.SubspaceIdentification, "fit", classmethod(spying_fit))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        Translator(progress=False).fit([pair])
    assert seen and all(set(counts) == {1} for counts in seen)
    assert max(blas_thread_counts()) == 2  # restored for the caller


def test_the_fit_keeps_its_thread_count_whatever_the_caller_asks(two_threads, monkeypatch):
    """The arithmetic of a fit, and so its model, does not depend on the caller's BLAS threads:
    the executors' workers run it with the same count."""
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")

    @fixed_blas_threads
    def fit_like():
        @limit_blas_threads
        def identification():
            return blas_thread_counts()

        return identification()

    assert set(fit_like()) == {FIT_BLAS_THREADS} == {1}
    with blas_threads(3):
        assert set(fit_like()) == {1}
        assert set(blas_thread_counts()) == {3}


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_identification_entry_points_limit_threads(two_threads, monkeypatch):
    seen = []
    spying = lambda *a, **kw: seen.append(blas_thread_counts()) or _triangular_factor(*a, **kw)  # noqa: E731
    monkeypatch.setattr(subspace, "_triangular_factor", spying)
    rng = np.random.default_rng(0)
    u = rng.standard_normal((300, 1))
    y = np.cumsum(u, axis=0) * 0.1 + 0.01 * rng.standard_normal((300, 1))
    subspace.identify(u, y, 2)
    subspace.SubspaceIdentification.fit([(u, y)], max_order=2)
    assert len(seen) == 2 and all(set(counts) == {1} for counts in seen)


def test_equilibrium_refit_limits_threads(two_threads, monkeypatch):
    from explorer.sysid import equilibrium

    seen = []
    real = equilibrium._normal_equations_modal
    spying = lambda *a, **kw: seen.append(blas_thread_counts()) or real(*a, **kw)  # noqa: E731
    monkeypatch.setattr(equilibrium, "_normal_equations_modal", spying)
    rng = np.random.default_rng(1)
    u = rng.standard_normal((200, 1))
    equilibrium.equilibrium_bd(np.array([[0.5]]), np.array([[1.0]]), [(u, 0.3 * u)])
    assert len(seen) == 1 and set(seen[0]) == {1}


def test_batch_workers_keep_one_thread_inside_the_translators_decorated_calls(
    two_threads, monkeypatch, tmp_path
):
    """A batch worker's file (:func:`~explorer.batch.tasks.translate_file`) runs the translator's
    decorated calls with one BLAS thread, though the API user's setting says 2."""
    import explorer.rig.translate as rig_translate
    from explorer.batch.tasks import ModelPayload, TranslateTask, translate_file
    from explorer.errors import ExplorerError

    monkeypatch.setenv("OMP_NUM_THREADS", "2")  # an API user's setting: the decorator's default
    seen = []

    @limit_blas_threads
    def inside():
        return blas_thread_counts()

    def translate_from_rig(*args):
        seen.append(inside())
        raise ExplorerError("stopped after the thread count")

    assert set(inside()) == {2}
    monkeypatch.setattr(rig_translate, "translate_from_rig", translate_from_rig)
    monkeypatch.setattr("explorer.batch.tasks.load_payload", lambda payload: None)
    samples = Path(__file__).resolve().parents[1] / "data_samples"
    task = TranslateTask(str(samples / "adult_jump.bvh"), str(tmp_path / "out.bvh"))
    entry = translate_file(task, ModelPayload("0" * 64, b""))
    assert entry["status"] == "error" and "stopped after the thread count" in entry["error"]
    assert seen and set(seen[0]) == {1}  # the worker's one thread holds (it was reset to 2)
