"""The guard's weight fit: per joint, simplex weights of the candidate outputs fitted on
left-out predictions (:mod:`explorer.style.guard.validation` builds the predictions,
:mod:`explorer.style.guard.blend` uses the weights).

With several training pairs the weights for a new action are the fit itself: in the
cross-family validation (docs/quality.md) shrinking them toward a safe output by a nested
validation bought 1.8 % on Xia's new actions as written and cost 1.4 % on Bandai's, and the
rules choosing the safe output (a whole-body vote for the input, like actions left out
together) went with it. The weights of a single pair, validated between the quarters of its
later half, are shrunk toward statistics mapping (:func:`shrink_share`).

The candidates, in order: ``statsmap`` (statistics mapping), ``input`` (the input itself),
``offset`` (the input shifted by the child-minus-adult mean) and ``model`` (the residual
state-space model).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import nnls

__all__ = [
    "CANDIDATES",
    "MODEL",
    "STATSMAP",
    "INPUT",
    "SHRINK_GRID",
    "fit_weights",
    "shrink_share",
]

CANDIDATES: tuple[str, ...] = ("statsmap", "input", "offset", "model")
STATSMAP = CANDIDATES.index("statsmap")
INPUT = CANDIDATES.index("input")
MODEL = CANDIDATES.index("model")


def _simplex_lstsq(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """min |a w - b| over w >= 0, sum w = 1 (a: (N, K))."""
    scale = np.sqrt(max(float(np.sum(a * a)), 1e-12))
    big = 1e3 * scale
    aug = np.vstack([a, np.full((1, a.shape[1]), big)])
    w, _ = nnls(aug, np.concatenate([b, [big]]))
    total = w.sum()
    return w / total if total > 0 else np.eye(a.shape[1])[STATSMAP]


SHRINK_GRID = np.linspace(0.0, 1.0, 5)
"""Shares of the fitted blend (the rest statistics mapping) tried by the nested validation."""


def _blocks(
    cands: list[np.ndarray], targets: list[np.ndarray], cols: np.ndarray, scale: np.ndarray
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per pair, the candidates (N, K) and the target (N,) on columns ``cols``, in units of
    ``scale``, each pair weighted equally."""
    k = cands[0].shape[0]
    blocks = []
    for c, y in zip(cands, targets):
        w = 1.0 / np.sqrt(y.shape[0] * max(cols.size, 1))
        blocks.append(
            ((c[:, :, cols] / scale[cols]).reshape(k, -1).T * w, (y[:, cols] / scale[cols]).ravel() * w)
        )
    return blocks


def shrink_share(blocks: list[tuple[np.ndarray, np.ndarray]]) -> float:
    """The share of the fitted blend to keep (the rest goes to statistics mapping), by a
    validation nested inside the left-out predictions: each pair's weights are fitted on the
    other pairs only, and the share minimizing the mean over pairs of log(error / statistics
    mapping's error) is kept (for a single training pair, whose blocks are the quarters of
    its later half: a fit judged on the very predictions it was fitted to is optimistic);
    with fewer than two blocks there is nothing to judge it on and the blend is kept.
    """
    if len(blocks) < 2:
        return 1.0
    logs = np.zeros((len(blocks), SHRINK_GRID.size))
    for k, (a_k, b_k) in enumerate(blocks):
        a = np.vstack([a for i, (a, _) in enumerate(blocks) if i != k])
        b = np.concatenate([b for i, (_, b) in enumerate(blocks) if i != k])
        w = _simplex_lstsq(a, b)
        base = np.mean((a_k[:, STATSMAP] - b_k) ** 2) + 1e-12
        for j, lam in enumerate(SHRINK_GRID):
            pred = lam * (a_k @ w) + (1.0 - lam) * a_k[:, STATSMAP]
            logs[k, j] = np.log((np.mean((pred - b_k) ** 2) + 1e-12) / base)
    return float(SHRINK_GRID[int(np.argmin(logs.mean(axis=0)))])


def fit_weights(
    cands: list[np.ndarray],
    targets: list[np.ndarray],
    groups: list[np.ndarray],
    scale: np.ndarray,
    shrink: bool = True,
) -> np.ndarray:
    """Per group, the simplex weights of the candidates that best predict the targets, with
    ``shrink`` shrunk toward statistics mapping by a nested validation (:func:`shrink_share`).

    Parameters
    ----------
    cands
        Per pair, candidate outputs (K, T_k, C).
    targets
        Per pair, the true outputs (T_k, C).
    groups
        Output columns of each group.
    scale
        Per channel, the unit errors are measured in (the child deviation), shape (C,).
    shrink
        Apply the nested shrink (False: the weights as fitted).

    Returns
    -------
    np.ndarray
        Weights, shape (G, K).
    """
    k = cands[0].shape[0]
    weights = np.zeros((len(groups), k))
    for g, cols in enumerate(groups):
        blocks = _blocks(cands, targets, cols, scale)
        a, b = np.vstack([x for x, _ in blocks]), np.concatenate([y for _, y in blocks])
        lam = shrink_share(blocks) if shrink else 1.0
        weights[g] = lam * _simplex_lstsq(a, b) + (1.0 - lam) * np.eye(k)[STATSMAP]
    return weights
