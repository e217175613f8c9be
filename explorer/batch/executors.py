"""Where batch tasks run: in this process, in local worker processes, or on a Dask cluster.

Every executor offers :meth:`Executor.map` (results in order, the workers' warnings given
again) and :meth:`Executor.run` (``function(item, shared)`` yielded as they finish, ``shared``
sent to each worker once). A script that uses :class:`ProcessExecutor` must guard its entry
point with ``if __name__ == "__main__":``.

Design notes: docs/notes/session_and_batch.md.
"""

from __future__ import annotations

import importlib
import multiprocessing
import os
import threading
import time
import warnings
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from explorer.errors import SettingsError

__all__ = ["Executor", "InlineExecutor", "ProcessExecutor", "DaskExecutor", "make_executor"]

CLUSTER_EXTRA = 'pip install "explorer[cluster]"'
Outcome = tuple[Any, Any, BaseException | None]


class Executor:
    """Base class: runs everything in this process, one item after the other."""

    workers: int = 1

    def map(self, function: Callable, items: Iterable) -> Iterator:
        """``function(item)`` for every item, results in order."""
        return map(function, items)

    def run(self, function: Callable, items: Iterable, shared: Any) -> Iterator[Outcome]:
        """``function(item, shared)`` for every item: ``(item, result, None)`` or
        ``(item, None, exception)`` in the order they finish."""
        for item in items:
            try:
                yield item, function(item, shared), None
            except Exception as exc:
                yield item, None, exc

    def close(self) -> None:
        """Release the workers (the cluster itself stays up)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class InlineExecutor(Executor):
    """Everything in this process (``--workers 1``)."""


# ---------------------------------------------------------------------- local processes
_SHARED: Any = None
#: Imported before the workers are forked, so that they start ready: every module a translation
#: imports, including the lazy ones (scipy.signal alone takes about a second).
PRELOAD = (
    "explorer.batch.tasks", "explorer.batch.manifest", "explorer.style.translator", "explorer.formats.io",
    "explorer.formats.bvh", "explorer.formats.kinect", "explorer.formats.output_paths",
    "explorer.export.write", "explorer.export.retarget", "explorer.rig.translate", "scipy.signal",
    "threadpoolctl",
)  # fmt: skip


def _single_threaded() -> bool:
    """Whether this process runs a single thread (Linux only: ``/proc/self/task``), so that a
    fork copies no lock another thread holds."""
    try:
        return len(os.listdir("/proc/self/task")) == 1
    except OSError:
        return False


def _context() -> multiprocessing.context.BaseContext:
    """Fork this process when it runs one thread (its workers start at once, with its modules);
    else fork from a fork server (spawn where there is none: Windows)."""
    if _single_threaded():
        for name in PRELOAD:
            importlib.import_module(name)
        if _single_threaded():  # no import started a thread
            return multiprocessing.get_context("fork")
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(list(PRELOAD))
    return context


def _watch_parent(parent: int) -> None:
    """Exit when the batch that started this worker is gone (killed with SIGKILL, say)."""
    from explorer.formats.atomic import remove_live_temporaries

    while True:
        time.sleep(1.0)
        try:
            os.kill(parent, 0)
        except (ProcessLookupError, PermissionError):  # gone (or its id taken by another user)
            remove_live_temporaries()  # os._exit skips every clean-up: no half-written output left
            os._exit(1)


def _init_worker(parent: int, shared: Any) -> None:
    global _SHARED
    for variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[variable] = "1"
    _SHARED = shared
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


def _call_shared(function: Callable, item: Any) -> Any:
    return function(item, _SHARED)


def _call_limited(function: Callable, item: Any) -> tuple[Any, list[tuple[str, type]]]:
    """``function(item)`` with the fit's BLAS threads (:data:`explorer.threads.FIT_BLAS_THREADS`,
    as :meth:`Translator.fit <explorer.style.translator.Translator.fit>` uses in the caller),
    and the warnings it gave."""
    from explorer.threads import FIT_BLAS_THREADS, blas_threads

    with blas_threads(FIT_BLAS_THREADS), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = function(item)
    return result, [(str(w.message), w.category) for w in caught]


def _replay(outcome: tuple[Any, list[tuple[str, type]]]) -> Any:
    """The result of :func:`_call_limited`, its warnings given again in this process."""
    result, notes = outcome
    for message, category in notes:
        warnings.warn(message, category, stacklevel=2)
    return result


class ProcessExecutor(Executor):
    """``workers`` local processes (forked, see :func:`_context`; one BLAS thread each)."""

    def __init__(self, workers: int) -> None:
        if workers < 1:
            raise SettingsError(f"--workers must be at least 1, got {workers}")
        self.workers = int(workers)
        self._pool: ProcessPoolExecutor | None = None

    def _new_pool(self, shared: Any = None) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(
            self.workers, mp_context=_context(), initializer=_init_worker,
            initargs=(os.getpid(), shared),
        )  # fmt: skip

    def map(self, function: Callable, items: Iterable) -> Iterator:
        if self._pool is None:
            self._pool = self._new_pool()
        futures = [self._pool.submit(_call_limited, function, item) for item in items]
        return (_replay(future.result()) for future in futures)

    def run(self, function: Callable, items: Iterable, shared: Any) -> Iterator[Outcome]:
        pool = self._new_pool(shared)
        try:
            # a bounded window of submitted tasks: results stream back while the rest wait
            pending: dict[Future, Any] = {}
            source = iter(items)
            window = 4 * self.workers
            exhausted = False
            while pending or not exhausted:
                while not exhausted and len(pending) < window:
                    try:
                        item = next(source)
                    except StopIteration:
                        exhausted = True
                        break
                    try:
                        pending[pool.submit(_call_shared, function, item)] = item
                    except BrokenProcessPool as exc:  # a worker died: report the rest, go on
                        yield item, None, exc
                if not pending:
                    break
                done, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    item = pending.pop(future)
                    exc = future.exception()
                    yield item, (None if exc else future.result()), exc
        finally:
            pool.shutdown(wait=True, cancel_futures=True)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


# ---------------------------------------------------------------------- Dask
def _require_distributed():
    try:
        import distributed
    except ImportError:
        raise SettingsError(
            f"--scheduler needs dask.distributed, which is not installed: {CLUSTER_EXTRA}"
        ) from None
    return distributed


def _dask_shared(function: Callable, item: Any, shared: Any) -> Any:
    from explorer.threads import blas_threads

    with blas_threads(1):  # one file per worker, side by side: more threads fight over the cores
        return function(item, shared)


class DaskExecutor(Executor):
    """Tasks sent to an existing ``dask.distributed`` scheduler at ``address``."""

    def __init__(self, address: str, timeout: float = 20.0) -> None:
        distributed = _require_distributed()
        try:
            self.client = distributed.Client(address, timeout=timeout)
        except (OSError, TimeoutError, ValueError) as exc:
            raise SettingsError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
        self.workers = max(1, len(self.client.scheduler_info().get("workers", {})))
        self._as_completed = distributed.as_completed

    def map(self, function: Callable, items: Iterable) -> Iterator:
        items = list(items)
        futures = self.client.map(_call_limited, [function] * len(items), items, pure=False)
        return (_replay(future.result()) for future in futures)

    def run(self, function: Callable, items: Iterable, shared: Any) -> Iterator[Outcome]:
        items = list(items)
        if not items:
            return
        handle = self.client.scatter(shared, broadcast=True, hash=False)
        futures = self.client.map(_dask_shared, [function] * len(items), items, shared=handle, pure=False)
        index = {future.key: item for future, item in zip(futures, items)}
        try:
            for future in self._as_completed(futures):
                item = index[future.key]
                try:
                    yield item, future.result(), None
                except Exception as exc:
                    yield item, None, exc
        finally:
            self.client.cancel(futures)

    def close(self) -> None:
        self.client.close()


def make_executor(workers: int = 1, scheduler: str | None = None) -> Executor:
    """The executor the ``--workers`` / ``--scheduler`` options ask for.

    Raises
    ------
    SettingsError
        ``--scheduler`` without dask.distributed installed (the message names the extra
        to install), a scheduler that cannot be reached, or fewer than one worker.
    """
    if scheduler:
        return DaskExecutor(scheduler)
    if workers < 1:
        raise SettingsError(f"--workers must be at least 1, got {workers}")
    return InlineExecutor() if workers == 1 else ProcessExecutor(workers)
