"""New-action folds trained on a few pairs: what the guard does where a left-out pair is a large share.

    nice -n 10 python benchmarks/few_pairs.py [--shared ../shared/data] [--pairs 2] [--per-action 3]

Every action of a data family is left out and translated by a model of ``--pairs`` of the other
actions: every choice on Xia (childlike and old: 3 of 3 choices for 2 pairs), ``--per-action``
choices sampled (seed 0) on Bandai. Prints, per family and in all, the geometric means of the
translation's error over statistics mapping's and over the input's, and the worst fold. With 2
pairs each left-out fit of the guard is trained on one pair and keeps the dynamics of a fit that
includes the pair it is scored on (docs/notes/translator_and_guard.md).
"""

from __future__ import annotations

import argparse
import itertools
import random
import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.bench_quality import VARIANTS, method  # noqa: E402
from explorer.evaluate.datasets import bandai_pairs, xia_pairs  # noqa: E402
from explorer.evaluate.protocols import BASELINES, Case, run_cases, summarize  # noqa: E402


def few_pair_cases(shared: Path, pairs: int, per_action: int) -> list[Case]:
    """The folds: every action left out, trained on ``pairs`` others (at most ``per_action``
    choices of them, sampled with seed 0)."""
    families = {f"xia-{style}": xia_pairs(shared, style) for style in ("childlike", "old")}
    families["bandai"] = bandai_pairs(shared)
    rng = random.Random(0)
    cases = []
    for family, by_action in families.items():
        for test in by_action:
            others = [action for action in by_action if action != test]
            choices = list(itertools.combinations(others, pairs))
            if len(choices) > per_action:
                choices = rng.sample(choices, per_action)
            for train in choices:
                name = f"{family} {test} <- {'+'.join(train)}"
                cases.append(Case(name, tuple(by_action[a] for a in train), *by_action[test]))
    return cases


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shared", type=Path, default=ROOT.parent / "shared" / "data")
    parser.add_argument("--pairs", type=int, default=2, help="training pairs per fold")
    parser.add_argument("--per-action", type=int, default=3, help="most training choices per action")
    args = parser.parse_args()
    if not (args.shared / "xia").is_dir():
        print(f"no shared data at {args.shared}: nothing to measure")
        return 0
    cases = few_pair_cases(args.shared, args.pairs, args.per_action)
    methods = {"translated": method(VARIANTS["translated"]), **BASELINES}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        results = run_cases(cases, methods)
    print("| family | folds | x statsmap | x input | worst x statsmap |\n|---|---:|---:|---:|---:|")
    families = sorted({name.split(" ")[0] for name in results}) + ["all"]
    for family in families:
        chosen = {n: r for n, r in results.items() if family == "all" or n.split(" ")[0] == family}
        row = summarize(chosen)["translated"]
        print(
            f"| {family} | {len(chosen)} | {row['x_statsmap']:.3f} | {row['x_input']:.3f} | "
            f"{row['worst_x_statsmap']:.3f} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
