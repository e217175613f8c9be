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

from explorer.errors import IdentificationError
from explorer.evaluate.metrics import Evaluation, compare
from explorer.motion.motion import Motion

__all__ = ["Case", "split_case", "leave_one_out", "run_cases", "scored", "summarize", "BASELINES"]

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
        from explorer.evaluate.baselines import BASELINE_CLASSES

        return BASELINE_CLASSES[name]().fit(train).translate(adult)

    return run


BASELINES: dict[str, Method] = {name: _baseline(name) for name in ("identity", "scaling", "statsmap")}
"""The three baselines as methods."""


def run_cases(
    cases: Sequence[Case],
    methods: Mapping[str, Method],
    transform: Callable[[Motion], Motion] | None = None,
) -> dict[str, dict[str, Evaluation]]:
    """Translate every case with every method (baselines included if given) and score it.

    Parameters
    ----------
    cases, methods
        What to run.
    transform
        Applied to every method's output before scoring (for example the BVH export
        round trip, :func:`explorer.evaluate.fairness.through_export`), the same for all.

    Returns
    -------
    dict
        Case name -> method name -> :class:`Evaluation` (a candidate more than twice
        the child's length is a failed evaluation with its duration ratio), or None
        where the method could not be fitted (too little data for its setting).
    """
    results = {}
    for case in cases:
        outputs, failed = {}, {}
        for name, method in methods.items():
            try:
                out = method(case.train, case.adult, case.child)
                outputs[name] = out if transform is None else transform(out)
            except IdentificationError:  # too little data for this method's setting
                failed[name] = None
        results[case.name] = {**compare(outputs, case.child), **failed}
    return results


def scored(result: Evaluation | None) -> bool:
    """True for an evaluation with an error (not None, not failed)."""
    return result is not None and not result.failed


def summarize(
    results: Mapping[str, Mapping[str, Evaluation]], reference: str = "identity"
) -> dict[str, dict]:
    """Per method, over the cases: mean error, geometric means of the error ratio to
    ``reference`` (``x_input``) and to ``statsmap`` (``x_statsmap``, when present), the
    worst ratio to statsmap, mean duration ratio, the duration error
    (``duration_log_error``: the mean of ``|log duration ratio|``, the log of the geometric
    mean factor by which a duration is off), the same of the timing ratio
    (``timing_log_error``: the period ratio where both clips repeat, else the duration ratio,
    :attr:`Evaluation.timing_ratio`), cases whose timing is within 10 % of the
    child's (``within_10pct``: the period where both repeat, else the duration, see
    :attr:`Evaluation.timing_ratio`; ``durations_within_10pct``: the clip durations alone),
    jitter range, mean skate and the
    cases whose skate is at most the input's, the number of cases that could not be scored
    (not fitted, or failed)."""
    methods = next(iter(results.values())).keys()
    out = {}
    for method in methods:
        rows = list(results.values())
        ok = [r for r in rows if scored(r.get(method)) and scored(r.get(reference))]
        ratios = np.array([r[method].error / r[reference].error for r in ok])
        with_sm = [r for r in ok if scored(r.get("statsmap"))]
        to_sm = np.array([r[method].error / r["statsmap"].error for r in with_sm])
        timed = [r[method] for r in rows if r.get(method) is not None]
        durations = np.array([e.duration_ratio for e in timed])
        timings = np.array([e.timing_ratio for e in timed])
        jitters = np.array([e.jitter for e in timed])
        skates = np.array([e.skate for e in timed])
        base_skate = np.array(
            [r[reference].skate if r.get(reference) else np.nan for r in rows if r.get(method)]
        )
        out[method] = {
            "error": float(np.mean([r[method].error for r in ok])) if ok else float("nan"),
            "x_input": float(np.exp(np.log(ratios).mean())) if ok else float("nan"),
            "x_statsmap": float(np.exp(np.log(to_sm).mean())) if with_sm else float("nan"),
            "worst_x_statsmap": float(to_sm.max()) if with_sm else float("nan"),
            "duration_ratio": float(np.mean(durations)) if timed else float("nan"),
            "duration_log_error": _log_error(durations),
            "timing_log_error": _log_error(timings),
            "within_10pct": int(np.sum(np.abs(timings - 1.0) <= 0.1)),
            "durations_within_10pct": int(np.sum(np.abs(durations - 1.0) <= 0.1)),
            "jitter": float(np.mean(jitters)) if timed else float("nan"),
            "jitter_range": (float(jitters.min()), float(jitters.max())) if timed else (np.nan, np.nan),
            "skate": float(np.nanmean(skates)) if timed and np.isfinite(skates).any() else float("nan"),
            "skate_le_input": int(np.sum(skates <= base_skate + 1e-12)),
            "failed": len(rows) - len(ok),
            "cases": len(rows),
        }
    return out


def _log_error(ratios: np.ndarray) -> float:
    """Mean of ``|log ratio|`` over the finite positive ratios (NaN without one)."""
    ok = ratios[np.isfinite(ratios) & (ratios > 0)]
    return float(np.mean(np.abs(np.log(ok)))) if ok.size else float("nan")
