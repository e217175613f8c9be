"""The guard's rules, switched off one at a time: research variants for the cross-family validation.

Each variant is a context manager that patches one rule or constant of the package's guard
(:mod:`explorer.style.guard`) while a translator is fitted; ``translated`` is the package as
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
from explorer.style.guard.beats import Beats

__all__ = ["VARIANTS", "SIMPLICITY", "cached_refits", "variant"]


def _patched(*patches: tuple[object, str, object]) -> Callable[[], contextlib.AbstractContextManager]:
    @contextlib.contextmanager
    def apply() -> Iterator[None]:
        with contextlib.ExitStack() as stack:
            for target, name, value in patches:
                stack.enter_context(mock.patch.object(target, name, value))
            yield

    return apply


def _no_family_out(refit, pairs, alignments, locals_, families, cands):
    return list(cands)


_ORIGINAL_FIT_WEIGHTS = weights.fit_weights


def _ls_share(prior_pairs: float):
    """The input's least-squares share in a blend with statistics mapping over the body, times
    ``n / (n + prior_pairs)``."""

    def share(sa: np.ndarray, b: np.ndarray, blocks, n: int) -> float:
        d, r = sa[:, weights.INPUT] - sa[:, weights.STATSMAP], b - sa[:, weights.STATSMAP]
        return float(np.clip(d @ r / max(d @ d, 1e-12), 0.0, 1.0)) * n / (n + prior_pairs)

    return share


def _succession(sa, b, blocks, n: int) -> float:
    """Laplace's rule of succession on the body vote: (pairs the input won + 1) / (pairs + 2)."""
    return (sum(weights._input_wins(blocks)) + 1.0) / (n + 2.0)


def _evidence_body(share_of) -> Callable[[], contextlib.AbstractContextManager]:
    """The body vote made continuous: over the whole body, ``share_of(...)`` of the input in a
    blend with statistics mapping is every joint's safe output (the left-out pairs predicted
    with their like actions left out)."""

    def fit(cands, targets, groups, scale, shrink=True, by_style=False, safe_cands=None):
        if not (shrink and by_style):
            return _ORIGINAL_FIT_WEIGHTS(cands, targets, groups, scale, shrink, by_style, safe_cands)
        safe_cands = cands if safe_cands is None else safe_cands
        k, n = cands[0].shape[0], len(cands)
        body = np.concatenate([np.asarray(c, dtype=np.intp) for c in groups])
        body_blocks = weights._blocks(safe_cands, targets, body, scale)
        sa = np.vstack([x for x, _ in body_blocks])
        b = np.concatenate([y for _, y in body_blocks])
        share = share_of(sa, b, body_blocks, n)
        safe_row = np.eye(k)[weights.STATSMAP] * (1 - share) + np.eye(k)[weights.INPUT] * share
        out_w, out_e = np.zeros((len(groups), k)), np.zeros((len(groups), 2))
        for g, cols in enumerate(groups):
            blocks = weights._blocks(cands, targets, cols, scale)
            a, y = np.vstack([x for x, _ in blocks]), np.concatenate([t for _, t in blocks])
            lam = _shrink_to_row(blocks, safe_row)
            out_w[g] = lam * weights._simplex_lstsq(a, y) + (1.0 - lam) * safe_row
            out_e[g] = np.mean((a @ out_w[g] - y) ** 2), np.mean((a @ safe_row - y) ** 2)
        return out_w, out_e, np.full(len(groups), weights.STATSMAP)

    return _patched((validation, "fit_weights", fit))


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


def _shrink_to_row(blocks, safe_row: np.ndarray) -> float:
    """:func:`explorer.style.guard.weights.shrink_share` toward a blended safe output."""
    if len(blocks) < 2:
        return 1.0
    logs = np.zeros((len(blocks), weights.SHRINK_GRID.size))
    for k, (a_k, b_k) in enumerate(blocks):
        a = np.vstack([a for i, (a, _) in enumerate(blocks) if i != k])
        b = np.concatenate([b for i, (_, b) in enumerate(blocks) if i != k])
        w = weights._simplex_lstsq(a, b)
        base = np.mean((a_k @ safe_row - b_k) ** 2) + 1e-12
        for j, lam in enumerate(weights.SHRINK_GRID):
            pred = a_k @ (lam * w + (1.0 - lam) * safe_row)
            logs[k, j] = np.log((np.mean((pred - b_k) ** 2) + 1e-12) / base)
    return float(weights.SHRINK_GRID[int(np.argmin(logs.mean(axis=0)))])


VARIANTS: dict[str, Callable[[], contextlib.AbstractContextManager]] = {
    "translated": contextlib.nullcontext,
    "no-family-out": _patched((validation, "_family_out", _no_family_out)),
    "no-body-vote": _patched((weights, "style_keeps_input", lambda *a, **k: False)),
    "succession": _evidence_body(_succession),
    "ls-share": _evidence_body(_ls_share(1.0)),
    "no-shrink": _patched((weights, "shrink_share", lambda blocks, safe=weights.STATSMAP: 1.0)),
    "safe-only": _patched((weights, "shrink_share", lambda blocks, safe=weights.STATSMAP: 0.0)),
    "no-known": _patched((validation, "_half_split_weights", lambda *a, **k: None)),
    "no-clamp": _no_clamp,
    "no-beats": _patched((Beats, "fit", classmethod(lambda cls, *a, **k: None))),
    "no-smoothing": _patched((translator_module, "training_smoothing", lambda t, pairs: 0.0)),
}
"""Variant name -> context manager that applies it while a translator is fitted: the package
(``translated``), each of its guard's rules off, and two forms of the body vote in proportion
to the evidence (``succession``: Laplace's rule on the pairs the input won; ``ls-share``: the
input's least-squares share shrunk by ``n / (n + 1)``)."""

SIMPLICITY: dict[str, int] = {"translated": 2, "safe-only": 0}
"""Fewer rules first (a variant not named here: 1, one rule fewer or other than the package's):
where variants tie on the family they are chosen on, the simpler wins."""


def _key(pair) -> tuple:
    return tuple((m.name, m.n_frames, float(np.sum(m.positions))) for m in pair)


@contextlib.contextmanager
def cached_refits() -> Iterator[None]:
    """The guard's left-out refits (no guard; the same under every variant) computed once."""
    cache: dict = {}
    original = translator_module.fit_guard

    def fit_guard(model, refit, align, pairs, alignments, locals_, targets):
        def cached(train, aligned):
            key = tuple(_key(p) for p in train)
            if key not in cache:
                cache[key] = refit(train, aligned)
            return cache[key]

        return original(model, cached, align, pairs, alignments, locals_, targets)

    with mock.patch.object(translator_module, "fit_guard", fit_guard):
        yield


def variant(name: str) -> contextlib.AbstractContextManager:
    """The context manager of variant ``name``."""
    return VARIANTS[name]()
