"""The guard's weight fit: per joint, simplex weights of the candidate outputs fitted on
left-out predictions, shrunk toward a safe output by a nested validation
(:mod:`explorer.style.guard.validation` builds the predictions,
:mod:`explorer.style.guard.blend` uses the weights).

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
    "style_keeps_input",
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
"""Shares of the fitted blend (the rest the safe output) tried by the nested validation."""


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


def _input_wins(blocks: list[tuple[np.ndarray, np.ndarray]]) -> list[bool]:
    """Per pair, whether the input predicted it better than statistics mapping."""
    return [bool(np.mean((a[:, INPUT] - b) ** 2) < np.mean((a[:, STATSMAP] - b) ** 2)) for a, b in blocks]


def style_keeps_input(
    cands: list[np.ndarray], targets: list[np.ndarray], groups: list[np.ndarray], scale: np.ndarray
) -> bool:
    """Whether, over the whole body (every group's channels together, in units of ``scale``),
    the input predicted more than half of the left-out pairs better than statistics mapping.

    Then the style's pooled statistics mostly did not carry over from its other actions to
    a left-out one, and :func:`fit_weights` makes the input the safe output of every joint.
    Asked of the pairs predicted with their like actions left out (``safe_cands`` of
    :func:`fit_weights`). In the cross-family validation (docs/quality.md) it took the new
    actions from 0.952 to 0.916 times statistics mapping on Xia and from 0.869 to 0.856 on
    Bandai; an input share growing with the evidence instead of the vote (Laplace's rule of
    succession on the same wins, or the least-squares share shrunk by ``n / (n + 1)``)
    validated worse on both families (0.926 and 0.938 on Xia, 0.860 and 0.864 on Bandai).
    """
    if len(cands) < 2 or not groups:
        return False
    body = np.concatenate([np.asarray(cols, dtype=np.intp) for cols in groups])
    return body.size > 0 and bool(np.mean(_input_wins(_blocks(cands, targets, body, scale))) > 0.5)


def shrink_share(blocks: list[tuple[np.ndarray, np.ndarray]], safe: int = STATSMAP) -> float:
    """The share of the fitted blend to keep (the rest goes to the ``safe`` candidate), by a
    validation nested inside the left-out predictions: each pair's weights are fitted on the
    other pairs only, and the share minimizing the mean over pairs of log(error / the safe
    candidate's error) is kept. A weight fit judged on the very predictions it was fitted to
    is optimistic (on the real data, offsets chosen on three training actions lost on the
    fourth); with fewer than two pairs there is nothing to judge it on and the blend is kept.
    """
    if len(blocks) < 2:
        return 1.0
    logs = np.zeros((len(blocks), SHRINK_GRID.size))
    for k, (a_k, b_k) in enumerate(blocks):
        a = np.vstack([a for i, (a, _) in enumerate(blocks) if i != k])
        b = np.concatenate([b for i, (_, b) in enumerate(blocks) if i != k])
        w = _simplex_lstsq(a, b)
        base = np.mean((a_k[:, safe] - b_k) ** 2) + 1e-12
        for j, lam in enumerate(SHRINK_GRID):
            pred = lam * (a_k @ w) + (1.0 - lam) * a_k[:, safe]
            logs[k, j] = np.log((np.mean((pred - b_k) ** 2) + 1e-12) / base)
    return float(SHRINK_GRID[int(np.argmin(logs.mean(axis=0)))])


def fit_weights(
    cands: list[np.ndarray],
    targets: list[np.ndarray],
    groups: list[np.ndarray],
    scale: np.ndarray,
    shrink: bool = True,
    by_style: bool = False,
    safe_cands: list[np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per group, the simplex weights of the candidates that best predict the targets,
    shrunk by a nested validation (:func:`shrink_share`, which leaves out whole pairs: the
    question asked of the weights for a new action) toward the safe output: statistics
    mapping or, with ``by_style``, the input on every group where it predicted most pairs
    better over the whole body (:func:`style_keeps_input`).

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
    by_style
        The pairs are left-out actions: where :func:`style_keeps_input` holds, the safe
        output of every group is the input.
    safe_cands
        Per pair, the candidates the safe output is chosen on (default ``cands``): each
        pair predicted with its whole family of like actions left out
        (:func:`explorer.style.guard.validation.fit_guard`).

    Returns
    -------
    (weights, errors, safe)
        Weights, shape (G, K); the left-out mean squared error, shape (G, 2), of the blend
        (column 0) and of the safe output (column 1); the safe output's candidate index per
        group, shape (G,).
    """
    k = cands[0].shape[0]
    weights = np.zeros((len(groups), k))
    errors = np.zeros((len(groups), 2))
    safe = np.full(len(groups), STATSMAP)
    safe_cands = cands if safe_cands is None else safe_cands
    keep_input = shrink and by_style and style_keeps_input(safe_cands, targets, groups, scale)
    if keep_input:
        safe[:] = INPUT
    for g, cols in enumerate(groups):
        blocks = _blocks(cands, targets, cols, scale)
        a, b = np.vstack([x for x, _ in blocks]), np.concatenate([y for _, y in blocks])
        lam = shrink_share(blocks, safe[g]) if shrink else 1.0
        weights[g] = lam * _simplex_lstsq(a, b) + (1.0 - lam) * np.eye(k)[safe[g]]
        errors[g] = np.mean((a @ weights[g] - b) ** 2), np.mean((a[:, safe[g]] - b) ** 2)
    return weights, errors, safe
