"""Evaluation protocols (method.md section 7): held-out takes and leave-one-action-out.

A :class:`Case` is one evaluation: training pairs, an adult input not used in
training, and the real child performance it is scored against. The poster's
protocol uses the same action (another take, or the later part of a long periodic
clip: :func:`split_case`); cross-action holds out one action and trains on the
others (:func:`leave_one_out`). :func:`run_cases` translates every case with every
method and scores it with :func:`~explorer.evaluate.metrics.evaluate`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from explorer.errors import AlignmentError, IdentificationError
from explorer.evaluate.metrics import Evaluation, compare
from explorer.motion.motion import Motion

__all__ = ["Case", "split_case", "leave_one_out", "run_cases", "summarize", "BASELINES"]

Pair = tuple[Motion, Motion]
Method = Callable[[Sequence[Pair], Motion, Motion], Motion]
"""A method: (training pairs, adult input, real child) -> translated motion. The real
child may only be used for ``reference`` timing, never for fitting."""


@dataclass(frozen=True, eq=False)
class Case:
    """One evaluation: fit on ``train``, translate ``adult``, compare with ``child``."""

    name: str
    train: tuple[Pair, ...]
    adult: Motion
    child: Motion


def split_case(name: str, adult: Motion, child: Motion, fraction: float = 0.5) -> Case:
    """Train on the first part of a long periodic pair, test on the rest.

    Both clips are cut at ``fraction`` of their length; the training pair is the two
    first parts, the test the two last parts (a performance not used in training).
    """
    ka, kc = int(round(adult.n_frames * fraction)), int(round(child.n_frames * fraction))
    return Case(
        name,
        ((adult.frames(0, ka), child.frames(0, kc)),),
        adult.frames(ka).with_positions(adult.positions[ka:], name=f"{adult.name} [{ka}:]"),
        child.frames(kc).with_positions(child.positions[kc:], name=f"{child.name} [{kc}:]"),
    )


def leave_one_out(pairs: Mapping[str, Pair]) -> list[Case]:
    """One case per action: train on all other actions' pairs, test on this one's."""
    cases = []
    for held in pairs:
        train = tuple(p for name, p in pairs.items() if name != held)
        cases.append(Case(f"{held} (others)", train, *pairs[held]))
    return cases


def _baseline(name: str) -> Method:
    def run(train, adult, child):
        from explorer.style.baselines import BASELINE_CLASSES

        return BASELINE_CLASSES[name]().fit(train).translate(adult)

    return run


BASELINES: dict[str, Method] = {name: _baseline(name) for name in ("identity", "scaling", "statsmap")}
"""The three baselines as methods."""


def run_cases(cases: Sequence[Case], methods: Mapping[str, Method]) -> dict[str, dict[str, Evaluation]]:
    """Translate every case with every method (baselines included if given) and score it.

    Returns
    -------
    dict
        Case name -> method name -> :class:`Evaluation`, or None where the method
        could not be fitted (too little data for its setting) or its output could not
        be aligned with the child (e.g. more than twice as long).
    """
    results = {}
    for case in cases:
        outputs, failed = {}, {}
        for name, method in methods.items():
            try:
                outputs[name] = method(case.train, case.adult, case.child)
            except IdentificationError:  # too little data for this method's setting
                failed[name] = None
        try:
            results[case.name] = {**compare(outputs, case.child), **failed}
        except AlignmentError:  # one output cannot be aligned with the child: score the others
            scored = {}
            for name, motion in outputs.items():
                try:
                    scored[name] = compare({name: motion}, case.child)[name]
                except AlignmentError:
                    scored[name] = None
            results[case.name] = {**scored, **failed}
    return results


def summarize(
    results: Mapping[str, Mapping[str, Evaluation]], reference: str = "identity"
) -> dict[str, dict]:
    """Per method: mean error, geometric mean of the error ratio to ``reference``, mean
    duration ratio and jitter, over the cases."""
    methods = next(iter(results.values())).keys()
    out = {}
    for method in methods:
        scored = [r for r in results.values() if r[method] is not None and r[reference] is not None]
        ratios = np.array([r[method].error / r[reference].error for r in scored])
        out[method] = {
            "error": float(np.mean([r[method].error for r in scored])),
            "x_input": float(np.exp(np.log(ratios).mean())),
            "duration_ratio": float(np.mean([r[method].duration_ratio for r in scored])),
            "jitter": float(np.mean([r[method].jitter for r in scored])),
            "failed": len(results) - len(scored),
        }
    return out
