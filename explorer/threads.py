"""Threads: BLAS threads for the back end (one unless the user asks for more), and background threads
that yield the cores to the thread a user waits on.

Fitting is many small dense problems (one per joint), which BLAS threads slow down by
fighting over the cores. The command line sets ``OPENBLAS_NUM_THREADS=1`` before numpy
is imported; Python callers and batch workers get the same from :func:`blas_threads`
(a context manager) or :func:`limit_blas_threads` (a decorator), for the call only: the
first of ``OPENBLAS_NUM_THREADS``, ``OMP_NUM_THREADS``, ``MKL_NUM_THREADS`` the user
set, else 1. A fit runs with :data:`FIT_BLAS_THREADS` whatever the environment or an
enclosing block says (:func:`fixed_blas_threads`), and so do the parts of it that an
executor sends to worker processes: OpenBLAS splits a product differently over 1 and 2
threads, which changed the last bits of the models and, through the fit's discrete
choices, translations by up to 5e-5 of the height (the sample pair fitted with
``OPENBLAS_NUM_THREADS=2`` in this process against 1 in the workers).
:func:`lower_priority` makes the calling thread a background one, so that a render on
the event loop gets the cores first.

Design notes: docs/notes/session_and_batch.md.
"""

from __future__ import annotations

import contextlib
import functools
import os
import sys
import threading
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

__all__ = [
    "THREAD_VARIABLES",
    "BACKGROUND_NICENESS",
    "FIT_BLAS_THREADS",
    "blas_threads",
    "default_blas_threads",
    "fixed_blas_threads",
    "limit_blas_threads",
    "lower_priority",
]

THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
"""Environment variables that set the BLAS thread count, in the order they are read."""

BACKGROUND_NICENESS = 10
"""How much :func:`lower_priority` raises a thread's nice value (Linux: a nice-10 thread gets
about a tenth of a core that a nice-0 thread also wants)."""

FIT_BLAS_THREADS = 1
"""BLAS threads of a fit in every process and executor, so that its arithmetic (and the
model) does not depend on where it ran. One thread is also the fastest: the fit is many
small dense problems (the sample pair: 1.5 s with one thread, 21 s with two on two busy
cores)."""

F = TypeVar("F", bound=Callable[..., Any])

_state = threading.local()
_controllers: list = []  # the threadpoolctl.ThreadpoolController, made on first use


def default_blas_threads() -> int:
    """The thread limit: the first positive integer among :data:`THREAD_VARIABLES`, else 1.

    Examples
    --------
    >>> isinstance(default_blas_threads(), int)
    True
    """
    for name in THREAD_VARIABLES:
        value = os.environ.get(name, "").strip()
        if value.isdigit() and int(value) > 0:
            return int(value)
    return 1


def _controller():
    """The loaded BLAS libraries, listed once per process (a scan reads /proc: 1-5 ms)."""
    if not _controllers:
        import numpy  # noqa: F401  (their BLAS must be loaded before the libraries are listed)
        import scipy.linalg  # noqa: F401
        from threadpoolctl import ThreadpoolController

        _controllers.append(ThreadpoolController())
    return _controllers[0]


@contextlib.contextmanager
def blas_threads(limit: int | None = None) -> Iterator[None]:
    """Limit the BLAS libraries loaded in this process to ``limit`` threads inside the block.

    Parameters
    ----------
    limit
        Threads; None for :func:`default_blas_threads`.

    Notes
    -----
    The BLAS libraries are listed once, on the first call (numpy's and scipy's are
    loaded by then); each block that changes the limit sets it and restores the
    previous one on exit (about 20 microseconds). A block nested in another on the same
    thread keeps the outer limit when ``limit`` is None (so a decorated function called
    inside ``blas_threads(4)`` runs with 4) and costs nothing; an explicit ``limit``
    always applies inside its block.

    Examples
    --------
    >>> from threadpoolctl import threadpool_info
    >>> with blas_threads(1):
    ...     all(pool["num_threads"] == 1 for pool in threadpool_info() if pool["user_api"] == "blas")
    True
    """
    active = getattr(_state, "limit", None)
    threads = (active or default_blas_threads()) if limit is None else int(limit)
    if threads == active:
        yield
        return
    with _controller().limit(limits=threads, user_api="blas"):
        _state.limit = threads
        try:
            yield
        finally:
            _state.limit = active


def _in_blas_threads(limit: int | None) -> Callable[[F], F]:
    """A decorator running its function inside ``blas_threads(limit)``."""

    def decorate(function: F) -> F:
        @functools.wraps(function)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            with blas_threads(limit):
                return function(*args, **kwargs)

        return wrapper  # type: ignore[return-value]

    return decorate


limit_blas_threads = _in_blas_threads(None)
"""Decorator: run the function inside :func:`blas_threads` with the default limit."""
fixed_blas_threads = _in_blas_threads(FIT_BLAS_THREADS)
"""Decorator: run the function inside ``blas_threads(FIT_BLAS_THREADS)``, whatever the
environment or an enclosing :func:`blas_threads` block asks for (its own decorated calls keep
that limit)."""


def lower_priority(niceness: int = BACKGROUND_NICENESS) -> bool:
    """Lower the calling thread's scheduling priority by ``niceness`` (capped at nice 19).

    On Linux a thread has a nice value of its own; elsewhere (or when the system
    refuses) nothing changes. A thread cannot raise its priority back without
    privileges: call it only in a thread made for background work.

    Returns
    -------
    bool
        True when the thread's priority was lowered.
    """
    if not sys.platform.startswith("linux") or not hasattr(os, "setpriority"):
        return False
    try:
        thread = threading.get_native_id()
        nice = os.getpriority(os.PRIO_PROCESS, thread)
        os.setpriority(os.PRIO_PROCESS, thread, min(nice + niceness, 19))
    except OSError:
        return False
    return True
