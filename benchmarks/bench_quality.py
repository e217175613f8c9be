"""Quality of the translation against the three baselines, on every real pair in ../shared/data.

    nice -n 10 python benchmarks/bench_quality.py [--shared ../shared/data] [--variants translated,...]
        [--protocols same-action,cross-action] [--only SUBSTRING] [--export] [--tables]
        [--write-docs docs/_generated/quality.md]

Protocols: ``same-action`` (the poster's: the last 40 % of each long periodic clip
held out, Xia walk to childlike and to old, Bandai walks and wave; Bandai's second
walk take translated by a model of the first) and ``cross-action`` (leave one action
out: Xia neutral -> childlike and neutral -> old over 4 actions, Bandai normal ->
childish over 8: 16 folds). For every fold: error (mean per-joint local position
error / child height), x input, x statsmap, timing (the ratio of the cycle periods
where both clips repeat, else of the durations; both are printed), jitter (over the
child's) and foot skate (heights per second); then per method the geometric means
and the acceptance figures of issue 8. Every method is scored raw, or with
``--export`` every one through the BVH export round trip (the translations as the BVH
writer writes them, feet kept through the export: explorer.export.planted). Alignments of the
training pairs are computed once and shared by all folds. ``--write-docs PATH`` also writes
the summary and per-fold tables as Markdown (docs/quality.md includes them).
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks import cross_family  # noqa: E402
from benchmarks.doc_tables import add_write_docs, markdown_table, write_docs  # noqa: E402
from explorer.align.imw import WarpParams  # noqa: E402
from explorer.align.motions import align_motions  # noqa: E402
from explorer.evaluate.datasets import cross_action_cases, poster_cases  # noqa: E402
from explorer.evaluate.fairness import through_export  # noqa: E402
from explorer.evaluate.metrics import format_table  # noqa: E402
from explorer.evaluate.protocols import BASELINES, run_cases, scored, summarize  # noqa: E402
from explorer.export.planted import planted_bvh  # noqa: E402
from explorer.rig.translate import fit_on_rigs, translate_from_rig  # noqa: E402
from explorer.style.translator import Translator  # noqa: E402

VARIANTS = {
    "translated": dict(),
    "learned-timing": dict(timing="learned"),
    "input-timing": dict(timing="input"),
    "no-guard": dict(guard=False),
    "no-feet": dict(foot_cleanup=False),
    "poster": "poster",
    "predicted-stats": "predicted-stats",
    "regressed-stats": "regressed-stats",
}

_ALIGNMENTS: dict = {}


def cached_alignment(adult, child):
    """The pair's shared-warp alignment, computed once per run (every fold and method reuses it)."""
    key = (id(adult), id(child))
    if key not in _ALIGNMENTS:
        params = WarpParams.for_frame_rate(adult.fps)
        _ALIGNMENTS[key] = (adult, child, align_motions(adult, child, params, warp="shared"))
    return _ALIGNMENTS[key][2]


def method(settings, written: bool = False):
    """The method of a variant; ``written``: its output as the BVH writer puts it on file
    (the foot contacts kept through the export, explorer.export.planted)."""
    if settings in ("predicted-stats", "regressed-stats"):
        from benchmarks.predicted_stats import PredictedStatsBaseline, RegressedStatsBaseline

        cls = PredictedStatsBaseline if settings == "predicted-stats" else RegressedStatsBaseline
        return lambda train, adult, child: cls().fit(list(train)).translate(adult)

    def run(train, adult, child):
        translator = Translator.poster() if settings == "poster" else Translator(progress=False, **settings)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            cached = None if settings == "poster" else [cached_alignment(a, c) for a, c in train]
            fit_on_rigs(translator, list(train), cached)
            translation = translate_from_rig(translator, adult, reference=child)
            out = translation.motion
            if written and out.skeleton.channels is not None:
                out = planted_bvh(out, out.skeleton, translation.contacts).to_motion()
            return out

    return run


def _fold_table(results, methods) -> str:
    head = f"{'fold':<30}" + "".join(f"{m[:14]:>15}" for m in methods)
    lines = [head + "   (x input | x statsmap | timing: the period ratio where both repeat, else duration)"]
    for name, result in results.items():
        cells = []
        for m in methods:
            r = result.get(m)
            if r is None:
                cells.append(f"{'not fitted':>15}")
            elif r.failed:
                cells.append(f"{'fail d' + format(r.duration_ratio, '.2f'):>15}")
            else:
                x_in = r.error / result["identity"].error
                sm = result.get("statsmap")
                x_sm = r.error / sm.error if scored(sm) else np.nan
                cells.append(f"{x_in:>5.2f}|{x_sm:>4.2f}|{r.timing_ratio:>4.2f}")
        lines.append(f"{name[:30]:<30}" + "".join(cells))
    first = methods[0]
    lines += [
        "",
        f"{'fold':<30}{first[:12] + ' jitter':>20}{'skate':>8}{'input skate':>13}{'child dur/input':>17}"
        f"{'duration':>10}{'per cycle':>11}",
    ]
    for name, result in results.items():
        r, base = result.get(first), result["identity"]
        if r is not None:
            lines.append(
                f"{name[:30]:<30}{r.jitter:>20.2f}{r.skate:>8.3f}{base.skate:>13.3f}"
                f"{1 / base.duration_ratio:>17.2f}{r.duration_ratio:>10.2f}{r.tempo_ratio:>11.2f}"
            )
    return "\n".join(lines)


def _summary(summary) -> str:
    head = (
        f"{'method':<16}{'error':>8}{'x input':>9}{'x stats':>9}{'worst xs':>9}{'dur':>7}{'dur err':>8}"
        f"{'tim err':>8}{'<=10%':>7}{'(dur)':>7}{'jitter min-max':>16}{'skate':>7}{'<=input':>8}{'failed':>7}"
    )
    lines = [head]
    for name, row in summary.items():
        lo, hi = row["jitter_range"]
        lines.append(
            f"{name:<16}{row['error']:>8.4f}{row['x_input']:>9.3f}{row['x_statsmap']:>9.3f}"
            f"{row['worst_x_statsmap']:>9.3f}{row['duration_ratio']:>7.2f}{row['duration_log_error']:>8.3f}"
            f"{row['timing_log_error']:>8.3f}"
            f"{row['within_10pct']:>4}/{row['cases']:<2}{row['durations_within_10pct']:>4}/{row['cases']:<2}"
            f"{lo:>8.2f}-{hi:<7.2f}{row['skate']:>7.3f}"
            f"{row['skate_le_input']:>5}/{row['cases']:<2}{row['failed']:>7}"
        )
    return "\n".join(lines)


ACCEPTED = 1.03
"""Issue 8: across actions, every fold at most this many times statistics mapping's error."""


def _above_bound(results, methods) -> str:
    """Per method, the folds above :data:`ACCEPTED` times statistics mapping's error."""
    lines = []
    for m in methods:
        worse = [
            f"{name} {r[m].error / r['statsmap'].error:.3f}"
            for name, r in results.items()
            if scored(r.get(m)) and scored(r.get("statsmap")) and r[m].error > ACCEPTED * r["statsmap"].error
        ]
        lines.append(
            f"{m}: {len(worse)} fold(s) above {ACCEPTED} x statsmap"
            + (": " if worse else "")
            + ", ".join(worse)
        )
    return "\n".join(lines)


PROTOCOL_TITLES = {
    "same-action": "Same action (held-out take or the later part of a long periodic clip)",
    "cross-action": "New action (leave one action out)",
}


def _number(value: float, digits: int) -> str:
    return f"{value:.{digits}f}" if np.isfinite(value) else "-"


def _summary_markdown(summary) -> str:
    columns = [
        "method", "error", "x input", "x statsmap", "worst x statsmap", "duration", "duration error",
        "timing error", "timing within 10 %",
        "duration within 10 %", "jitter min-max", "skate", "skate <= input's", "failed",
    ]  # fmt: skip
    rows = []
    for name, row in summary.items():
        lo, hi = row["jitter_range"]
        n = row["cases"]
        rows.append([
            name, _number(row["error"], 4), _number(row["x_input"], 3), _number(row["x_statsmap"], 3),
            _number(row["worst_x_statsmap"], 3), _number(row["duration_ratio"], 2),
            _number(row["duration_log_error"], 3), _number(row["timing_log_error"], 3),
            f"{row['within_10pct']}/{n}", f"{row['durations_within_10pct']}/{n}",
            f"{_number(lo, 2)}-{_number(hi, 2)}", _number(row["skate"], 3), f"{row['skate_le_input']}/{n}",
            row["failed"],
        ])  # fmt: skip
    return markdown_table(columns, rows)


def _fold_markdown(results, methods) -> str:
    """Per fold: every method's error over the input's and over statsmap's, and its timing; then the
    first method's jitter, skate and durations."""
    shown = [m for m in methods if m != "identity"]
    scores = []
    for name, result in results.items():
        cells = [name, _number(result["identity"].error, 4)]
        for m in shown:
            r = result.get(m)
            if r is None:
                cells.append("not fitted")
            elif r.failed:
                cells.append(f"failed (duration {r.duration_ratio:.2f})")
            else:
                sm = result.get("statsmap")
                x_sm = r.error / sm.error if scored(sm) else np.nan
                cells.append(
                    f"{r.error / result['identity'].error:.2f} / {_number(x_sm, 2)} / {r.timing_ratio:.2f}"
                )
        scores.append(cells)
    first = methods[0]
    motion = []
    for name, result in results.items():
        r, base = result.get(first), result["identity"]
        if r is not None:
            motion.append([
                name, f"{r.jitter:.2f}", f"{r.skate:.3f}", f"{base.skate:.3f}",
                f"{1 / base.duration_ratio:.2f}", f"{r.duration_ratio:.2f}", _number(r.tempo_ratio, 2),
            ])  # fmt: skip
    motion_columns = [
        "fold",
        "jitter",
        "skate",
        "input skate",
        "child / input duration",
        "duration",
        "per cycle",
    ]
    return (
        "Each cell: error / the input's error (x input), / statistics mapping's error (x statsmap), and the "
        "timing (the period ratio where both motions repeat, else the duration ratio).\n\n"
        + markdown_table(["fold", "input error", *shown], scores)
        + f"\n\nThe `{first}` method's motion per fold:\n\n"
        + markdown_table(motion_columns, motion)
    )


def _protocol_markdown(protocol, n_cases, seconds, scoring, results, methods) -> str:
    summary = _summary_markdown(summarize(results))
    bound = _above_bound(results, [m for m in methods if m not in BASELINES]).replace("\n", "\n\n")
    return (
        f"### {PROTOCOL_TITLES[protocol]}, {scoring}\n\n"
        f"`{protocol}`: {n_cases} folds, {seconds:.0f} s, every method scored {scoring}.\n\n"
        f"{summary}\n\n{bound}\n\n#### Per fold ({protocol}, {scoring})\n\n{_fold_markdown(results, methods)}"
    )


def _cross_family(shared: Path, args, transform, scoring: str) -> str:
    """Run and print the cross-family validation (benchmarks/cross_family.py) on the new-action
    folds, and the same variants per family on the same-action folds; their Markdown."""
    names = list(cross_family.ALL) if args.guard_variants == "all" else args.guard_variants.split(",")
    sections = []
    for protocol, cases in (
        ("cross-action", cross_action_cases(shared)),
        ("same-action", poster_cases(shared)),
    ):
        cases = [c for c in cases if args.only in c.name]
        start = time.perf_counter()
        results = cross_family.run_variants(
            cases, names, lambda: method(VARIANTS["translated"], written=args.export), transform
        )
        seconds = time.perf_counter() - start
        print(
            f"\n=== cross-family, {protocol}: {len(cases)} folds x {len(names)} variants, {seconds:.0f} s ==="
        )
        print()
        print(_fold_table(results, [*names, *BASELINES]))
        print()
        print(cross_family.text(results, names, choose=protocol == "cross-action"))
        sections.append(cross_family.markdown(results, names, f"{PROTOCOL_TITLES[protocol]}, {scoring}"))
    return "\n\n".join(sections)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shared", type=Path, default=ROOT.parent / "shared" / "data")
    parser.add_argument("--variants", default="translated", help=f"comma list of {', '.join(VARIANTS)}")
    parser.add_argument("--protocols", default="same-action,cross-action", help="also cross-family")
    parser.add_argument("--only", default="", help="run only the folds whose name contains this")
    parser.add_argument(
        "--export", action="store_true",
        help="score every method after the BVH export (the translations as the BVH writer writes them)",
    )  # fmt: skip
    parser.add_argument("--tables", action="store_true", help="print every fold's full table")
    parser.add_argument(
        "--guard-variants", default="all",
        help="cross-family: comma list of benchmarks/guard_variants.py VARIANTS, or all",
    )  # fmt: skip
    add_write_docs(parser)
    args = parser.parse_args()
    if not (args.shared / "xia").is_dir():
        print(f"no shared data at {args.shared}: nothing to measure")
        return 0
    methods = {name: method(VARIANTS[name], written=args.export) for name in args.variants.split(",")}
    methods.update(BASELINES)
    protocols = {
        "same-action": poster_cases,
        "cross-action": cross_action_cases,
    }
    transform = through_export if args.export else None
    scoring = "after the BVH export" if args.export else "raw"
    sections = []
    for protocol in args.protocols.split(","):
        if protocol == "cross-family":
            sections.append(_cross_family(args.shared, args, transform, scoring))
            continue
        cases = [c for c in protocols[protocol](args.shared) if args.only in c.name]
        if not cases:
            continue
        start = time.perf_counter()
        results = run_cases(cases, methods, transform)
        seconds = time.perf_counter() - start
        print(f"\n=== {protocol}: {len(cases)} folds, {seconds:.1f} s, every method scored {scoring} ===")
        if args.tables:
            for name, result in results.items():
                shown = {k: v for k, v in result.items() if v is not None}
                print(f"\n{name}\n{format_table(shown)}")
        print()
        print(_fold_table(results, list(methods)))
        print()
        print(_summary(summarize(results)))
        print()
        print(_above_bound(results, [m for m in methods if m not in BASELINES]))
        sections.append(_protocol_markdown(protocol, len(cases), seconds, scoring, results, list(methods)))
    if sections:
        write_docs(args.write_docs, "\n\n".join(sections))
    return 0


if __name__ == "__main__":
    sys.exit(main())
