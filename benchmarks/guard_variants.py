"""The guard's rules, switched off one at a time: research variants for the cross-family validation.

Each variant is a context manager that patches one rule or constant of the package's guard
(:mod:`explorer.style.guard`) while a translator is fitted and used; ``translated`` is the package as
it is. :func:`cached_refits` makes the guard's left-out refits (models without a guard, the
same under every variant) computed once per run, so that a variant costs its own rules only.
Used by ``bench_quality.py --protocols cross-family``.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from dataclasses import replace
from unittest import mock

import numpy as np

from explorer.style import translator as translator_module
from explorer.style.guard import validation, weights
from explorer.style.guard.blend import Guard

__all__ = ["VARIANTS", "SIMPLICITY", "cached_refits", "variant"]


def _patched(*patches: tuple[object, str, object]) -> Callable[[], contextlib.AbstractContextManager]:
    @contextlib.contextmanager
    def apply() -> Iterator[None]:
        with contextlib.ExitStack() as stack:
            for target, name, value in patches:
                stack.enter_context(mock.patch.object(target, name, value))
            yield

    return apply


_ORIGINAL_FIT_WEIGHTS = weights.fit_weights


def _statsmap_weights(cands, targets, groups, scale, shrink=True):
    """``fit_weights`` that puts every weight on statistics mapping (no blend for a new action)."""
    return np.eye(cands[0].shape[0])[np.full(len(groups), weights.STATSMAP)]


def _shrunk_weights(cands, targets, groups, scale, shrink=True):
    """``fit_weights`` with the nested shrink toward statistics mapping for several pairs too."""
    return _ORIGINAL_FIT_WEIGHTS(cands, targets, groups, scale, True)


@contextlib.contextmanager
def _no_clamp() -> Iterator[None]:
    """The models see the input unclamped (the guard's range of the training inputs unbounded)."""
    inner = translator_module.fit_guard

    def fit_guard(*args):
        guard = inner(*args)
        unbounded = np.full(guard.input_low.shape, np.inf)
        return replace(guard, input_low=-unbounded, input_high=unbounded)

    with mock.patch.object(translator_module, "fit_guard", fit_guard):
        yield


VARIANTS: dict[str, Callable[[], contextlib.AbstractContextManager]] = {
    "translated": contextlib.nullcontext,
    "statsmap-new": _patched((validation, "fit_weights", _statsmap_weights)),
    "shrunk": _patched((validation, "fit_weights", _shrunk_weights)),
    "no-clamp": _no_clamp,
    "constant-rate": _patched((Guard, "rate_for", staticmethod(lambda rate, novelty: float(rate)))),
    "no-smoothing": _patched((translator_module, "training_smoothing", lambda t, pairs: 0.0)),
}
"""Variant name -> context manager that applies it while a translator is fitted or used: the
package (``translated``) and each of its guard's rules off: ``statsmap-new``, statistics
mapping instead of the blend fitted on the left-out pairs for a new action; ``shrunk``, that
blend shrunk toward statistics mapping by a nested validation (as for a single pair);
``no-clamp``, the models see the input beyond the training range;
``constant-rate``, an unfamiliar input at the training pairs' rate (not pulled toward its own
timing); ``no-smoothing``, no output smoothing."""

SIMPLICITY: dict[str, int] = {"translated": 2, "shrunk": 3}
"""Fewer rules first (a variant not named here: 1, a rule fewer than the package): where
variants tie on the family they are chosen on, the simpler wins."""


def _key(pair) -> tuple:
    return tuple((m.name, m.n_frames, float(np.sum(m.positions))) for m in pair)


@contextlib.contextmanager
def cached_refits() -> Iterator[None]:
    """The guard's left-out refits (no guard; the same under every variant) computed once: one
    per full fit's pairs and left-out fit's pairs (a left-out fit keeps its full fit's dynamics)."""
    cache: dict = {}
    original = translator_module.fit_guard

    def fit_guard(model, refit, pairs, *args):
        full = tuple(_key(p) for p in pairs)

        def cached(train, aligned):
            key = (full, tuple(_key(p) for p in train))
            if key not in cache:
                cache[key] = refit(train, aligned)
            return cache[key]

        return original(model, cached, pairs, *args)

    with mock.patch.object(translator_module, "fit_guard", fit_guard):
        yield


def variant(name: str) -> contextlib.AbstractContextManager:
    """The context manager of variant ``name``."""
    return VARIANTS[name]()
