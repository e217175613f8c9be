"""Quality of the translation against the three baselines, on the real pairs.

    python benchmarks/bench_quality.py [--shared ../shared/data] [--variants default,poster,...]

Prints, for the poster's protocol (same action, held-out performance) and for
cross-action (leave one action out), each case's error (mean per-joint local
position error / child height), its ratio to the input's ("x input"), the duration
ratio and the jitter, then a summary per method (geometric mean of "x input").
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from explorer.evaluate.datasets import cross_action_cases, poster_cases  # noqa: E402
from explorer.evaluate.metrics import format_table  # noqa: E402
from explorer.evaluate.protocols import BASELINES, run_cases, summarize  # noqa: E402
from explorer.style.translator import Translator  # noqa: E402

VARIANTS = {
    "default": dict(),
    "input-timing": dict(timing="input"),
    "order4": dict(max_order=4),
    "order2": dict(max_order=2),
    "whole-body": dict(mode="whole-body"),
    "shared-warp": dict(warp="shared"),
    "no-feedthrough": dict(feedthrough=False),
    "no-residual": dict(residual=False),
    "order1": dict(max_order=1),
    "poster": "poster",
}


def method(settings):
    def run(train, adult, child):
        translator = Translator.poster() if settings == "poster" else Translator(**settings)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            translator.fit(list(train))
            return translator.translate(adult, reference=child)

    return run


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shared", type=Path, default=ROOT.parent / "shared" / "data")
    parser.add_argument("--variants", default="default,poster", help=f"comma list of {', '.join(VARIANTS)}")
    parser.add_argument("--protocols", default="poster,cross-action")
    parser.add_argument("--cases", action="store_true", help="print every case's table")
    args = parser.parse_args()
    if not (args.shared / "xia").is_dir():
        print(f"no shared data at {args.shared}: nothing to measure")
        return 0
    methods = {name: method(VARIANTS[name]) for name in args.variants.split(",")}
    methods.update(BASELINES)
    protocols = {"poster": poster_cases, "cross-action": cross_action_cases}
    for protocol in args.protocols.split(","):
        cases = protocols[protocol](args.shared)
        start = time.perf_counter()
        results = run_cases(cases, methods)
        seconds = time.perf_counter() - start
        print(f"\n=== {protocol} protocol: {len(cases)} cases, {seconds:.1f} s ===")
        if args.cases:
            for name, result in results.items():
                print(f"\n{name}\n{format_table(result)}")
        summary = summarize(results)
        head = f"{'method':<16}{'mean error':>11}{'x input (geo)':>15}{'duration':>10}{'jitter':>9}"
        print(f"\n{head}{'failed':>8}")
        for name, row in summary.items():
            print(
                f"{name:<16}{row['error']:>11.4f}{row['x_input']:>15.3f}"
                f"{row['duration_ratio']:>10.3f}{row['jitter']:>9.2f}{row['failed']:>8}"
            )
        print("\nper case, x input:")
        header = "".join(f"{m[:12]:>13}" for m in methods)
        print(f"{'case':<28}{header}")
        for name, result in results.items():
            ratios = "".join(
                f"{result[m].error / result['identity'].error:>13.3f}" if result[m] else f"{'failed':>13}"
                for m in methods
            )
            print(f"{name[:28]:<28}{ratios}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
