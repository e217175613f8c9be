"""Timing of a new one-shot action: which rule predicts the child's duration, by validation.

    nice -n 10 python benchmarks/bench_timing.py [--shared ../shared/data] [--no-fit]
        [--write-docs docs/_generated/timing.md]

A one-shot action (a kick, a bow, a wave goodbye, a jump) has no inner period
(:func:`explorer.motion.cycles.cycle`), so the period ratio the translator times a cyclic
action by does not exist for it, and the constant rate learned from walks and runs need not
carry over. Every fold of the ``cross-action`` protocol of bench_quality (leave one action
out, Xia neutral -> childlike and -> old, Bandai normal -> childish) predicts the held-out
pair's child/adult duration ratio from the training pairs with each candidate rule:

``input``       the input's own timing (ratio 1)
``all-pairs``   the translator's constant rate: the rule of
                :func:`explorer.style.timing.rate_rule` on every training pair's timing ratio
``one-shot``    the same on the one-shot training pairs' duration ratios only (all pairs when
                there is none)
``validated``   the input's timing or the all-pairs rate, whichever had the smaller median
                |log| duration error on the training pairs left out in turn (the one-shot
                ones, all when there is none)
``speed``       a rate that depends on the input's pose speed (slow parts stretching more or
                less than fast ones): per frame, log warp rate = a + b log speed, fitted on
                the training pairs' warps, integrated over the input
``speed-1s``    the same fitted on the one-shot training pairs only
``learned``     the translator's learned warp rate, integrated (needs a fit)
``blend-valid`` the all-pairs rate pulled toward ``validated`` by the input's unfamiliarity
                (needs a fit)
``today``       the translator's constant timing as it is (needs a fit): the training pairs'
                rate pulled toward the input's own timing by the input's unfamiliarity
                (:meth:`explorer.style.guard.blend.Guard.rate_for`)

Printed: per fold the truth and each rule's duration over the child's; per rule the mean
of |log(duration / child's)| (the log of the geometric mean factor a duration is off by) on
the one-shot folds, per family and in all, and on all new-action folds (cyclic folds timed
as today); the rule chosen by leave-one-action-out (the rule with the least error on the
other actions' one-shot folds, scored on the held one) and across families (chosen on Xia,
scored on Bandai, and back). Ties (within 1e-3) go to the simpler rule, in the order above.
Same-action folds (bench_quality's ``same-action``) are printed for the
rules, with the classification of each input (a held-out 40 % of a Xia walk holds
less than 1.5 of its cycles: one-shot by this test).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.bench_quality import cached_alignment  # noqa: E402
from benchmarks.cross_family import FAMILIES, family_of  # noqa: E402
from benchmarks.doc_tables import Recorder, add_write_docs, markdown_table, write_docs  # noqa: E402
from explorer.evaluate.datasets import cross_action_cases, poster_cases  # noqa: E402
from explorer.motion.cycles import cycle, timing_ratio  # noqa: E402
from explorer.motion.local import to_local  # noqa: E402
from explorer.rig.translate import fit_on_rigs, translate_from_rig  # noqa: E402
from explorer.style.timing import duration_ratios, rate_rule, warp_rate  # noqa: E402
from explorer.style.training import still_frames  # noqa: E402
from explorer.style.translator import Translator  # noqa: E402

RULES = (
    "input",
    "all-pairs",
    "one-shot",
    "validated",
    "speed",
    "speed-1s",
    "learned",
    "blend-valid",
    "today",
)
"""Candidate rules, simplest first (ties go to the earlier)."""
FITTED = ("learned", "blend-valid", "today")
SPEED_FLOOR = 0.02
"""Heights per second below which a pose speed counts as this (log of a still pose)."""
TIE = 1e-3


def pose_speed(motion) -> np.ndarray:
    """Per frame speed of the root-relative joints over the standing height, heights/s, (T,)."""
    local = to_local(motion)
    joints = local.joints.reshape(local.n_frames, -1) / max(local.height, 1e-9)
    step = np.linalg.norm(np.diff(joints, axis=0), axis=1) / np.sqrt(local.joints.shape[1]) * local.fps
    return np.maximum(np.concatenate([step[:1], step]), SPEED_FLOOR)


def one_shot(motion) -> bool:
    """No inner period (:func:`explorer.motion.cycles.cycle`)."""
    return cycle(motion).period is None


def speed_fit(train) -> tuple[float, float]:
    """(a, b) of log warp rate = a + b log speed, each training pair weighing the same."""
    xs, ys, ws = [], [], []
    for adult, child in train:
        path = cached_alignment(adult, child).reference_path
        rate = warp_rate(path, adult.n_frames, adult.fps, still=still_frames(to_local(adult)))
        xs.append(np.log(pose_speed(adult)))
        ys.append(np.log(np.maximum(rate, 1e-3)))
        ws.append(np.full(adult.n_frames, 1.0 / adult.n_frames))
    x, y, w = np.concatenate(xs), np.concatenate(ys), np.concatenate(ws)
    if len(train) < 2 or np.ptp(x) < 1e-9:
        return float(np.sum(w * y) / np.sum(w)), 0.0
    b, a = np.polyfit(x, y, 1, w=np.sqrt(w))
    return float(a), float(b)


def speed_ratio(fit: tuple[float, float], adult) -> float:
    a, b = fit
    return float(np.mean(np.exp(a + b * np.log(pose_speed(adult)))))


def constant(train, ratios) -> float:
    frames = [a.n_frames for a, _ in train], [c.n_frames for _, c in train]
    return rate_rule(*frames, ratios)[1]


def validated(train) -> float:
    """The input's timing (1) or the all-pairs rate, by the left-out duration errors of the
    one-shot training pairs (all pairs when none is one-shot)."""
    timing = [timing_ratio(a, c) for a, c in train]
    rate = constant(train, timing)
    held = [k for k, p in enumerate(train) if one_shot(p[0])] or list(range(len(train)))
    if len(train) < 2:
        return rate
    left = [
        constant([p for i, p in enumerate(train) if i != k], [t for i, t in enumerate(timing) if i != k])
        for k in held
    ]
    truth = np.array([timing[k] for k in held])
    e_const = np.median(np.abs(np.log(np.array(left) / truth)))
    e_input = np.median(np.abs(np.log(truth)))
    return 1.0 if e_input < e_const else rate


def predictions(train, adult, fit: bool) -> dict[str, float]:
    """Each rule's child/adult duration ratio for ``adult`` from the pairs ``train``."""
    shots = [p for p in train if one_shot(p[0])]
    timing = [timing_ratio(a, c) for a, c in train]
    out = {"input": 1.0, "all-pairs": constant(train, timing)}
    if shots:
        ratios = duration_ratios([a.n_frames for a, _ in shots], [c.n_frames for _, c in shots])
        out["one-shot"] = constant(shots, ratios)
    else:
        out["one-shot"] = out["all-pairs"]
    out["speed"] = speed_ratio(speed_fit(train), adult)
    out["speed-1s"] = speed_ratio(speed_fit(shots), adult) if shots else out["speed"]
    out["validated"] = validated(train)
    if fit:
        translator = Translator(progress=False)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fit_on_rigs(translator, list(train), [cached_alignment(a, c) for a, c in train])
            today_t = translate_from_rig(translator, adult)
            today = today_t.motion
            learned = translate_from_rig(translator, adult, timing="learned", guard=False).motion
        out["today"] = (today.n_frames - 1) / (adult.n_frames - 1)
        s = float(np.mean(today_t.novelty.familiarity))
        out["blend-valid"] = float(np.exp(s * np.log(translator.rate_) + (1 - s) * np.log(out["validated"])))
        out["learned"] = (learned.n_frames - 1) / (adult.n_frames - 1)
    return out


def folds(root: Path):
    """(family, fold name, action key, training pairs, adult, child) of bench_quality's
    cross-action protocol (:func:`~explorer.evaluate.datasets.cross_action_cases`)."""
    for case in cross_action_cases(root):
        name = case.name.removesuffix(" (others)")
        family = family_of(case.name)
        yield family, name, f"{family} {name.split(' ', 1)[1]}", list(case.train), case.adult, case.child


def _error(values) -> float:
    return float(np.mean(np.abs(np.log(values)))) if len(values) else float("nan")


def _off(rows, rule: str) -> list[float]:
    """Each fold's predicted duration over the child's under ``rule``."""
    return [r["pred"][rule] / r["truth"] for r in rows]


def _best(rows, rules) -> str:
    """The rule with the least error on ``rows``, the earliest within :data:`TIE`."""
    errors = {rule: _error(_off(rows, rule)) for rule in rules}
    low = min(errors.values())
    return next(r for r in rules if errors[r] <= low + TIE)


def report(rows, rules, out) -> None:
    """The per-rule errors, the leave-one-action-out choice and the cross-family choices."""
    shots = [r for r in rows if r["one_shot"]]
    cyclic = [r for r in rows if not r["one_shot"]]
    kept = "today" if "today" in rules else "all-pairs"
    table = []
    for rule in rules:
        every = _off(shots, rule) + _off(cyclic, kept)
        table.append(
            [rule] + [f"{_error(_off([r for r in shots if r['family'] == f], rule)):.3f}" for f in FAMILIES]
        )
        table[-1] += [f"{_error(_off(shots, rule)):.3f}", f"{_error(every):.3f}"]
    out(
        "Mean |log(duration / child's)| on the one-shot new-action folds, and on all of them with the "
        f"cyclic folds timed by `{kept}` (log 1.15 = {np.log(1.15):.3f}):\n"
    )
    out(
        markdown_table(["rule", "one-shot Xia", "one-shot Bandai", "one-shot all", f"all {len(rows)}"], table)
    )
    nested = []
    for r in shots:
        chosen = _best([o for o in shots if o["action"] != r["action"]], rules)
        nested.append([r["name"], chosen, f"{r['pred'][chosen] / r['truth']:.2f}"])
    error = _error([r["pred"][c] / r["truth"] for r, (_, c, _) in zip(shots, nested)])
    out("\nLeave one action out: the rule with the least error on the other actions' one-shot folds:\n")
    out(markdown_table(["held-out fold", "chosen", "duration / child's"], nested))
    out(f"\nError of the rules so chosen: {error:.3f}.")
    out("\nAcross families: the rule chosen on one family's one-shot folds, scored on the other's:\n")
    lines = []
    for source, target in (FAMILIES, FAMILIES[::-1]):
        chosen = _best([r for r in shots if r["family"] == source], rules)
        where = [_error(_off([r for r in shots if r["family"] == f], chosen)) for f in (source, target)]
        lines.append([f"{source} -> {target}", chosen, f"{where[0]:.3f}", f"{where[1]:.3f}"])
    out(markdown_table(["direction", "chosen", "error where chosen", "error where scored"], lines))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shared", type=Path, default=ROOT.parent / "shared" / "data")
    parser.add_argument("--no-fit", action="store_true", help="skip the rules that need a translator fit")
    add_write_docs(parser)
    args = parser.parse_args()
    if not (args.shared / "xia").is_dir():
        print(f"no shared data at {args.shared}: nothing to measure")
        return 0
    out = Recorder()
    rules = [r for r in RULES if not (args.no_fit and r in FITTED)]
    rows = []
    for family, name, action, train, adult, child in folds(args.shared):
        pred = predictions(train, adult, not args.no_fit)
        truth = float(duration_ratios([adult.n_frames], [child.n_frames])[0])
        rows.append(
            dict(family=family, name=name, action=action, one_shot=one_shot(adult), truth=truth, pred=pred)
        )
    shown = [r for r in rules if r in rows[0]["pred"]]
    out("### New action (leave one action out): duration / child's duration per fold\n")
    out(
        markdown_table(
            ["fold", "kind", "child / adult", *shown],
            [
                [r["name"], "one-shot" if r["one_shot"] else "cyclic", f"{r['truth']:.3f}"]
                + [f"{r['pred'][k] / r['truth']:.2f}" for k in shown]
                for r in rows
            ],
        )
    )
    out("")
    report(rows, rules, out)
    out("\n### Same action: duration / child's duration per fold\n")
    same = []
    for case in poster_cases(args.shared):
        pred = predictions(list(case.train), case.adult, not args.no_fit)
        truth = float(duration_ratios([case.adult.n_frames], [case.child.n_frames])[0])
        kind = "one-shot" if one_shot(case.adult) else "cyclic"
        same.append([case.name, kind, f"{truth:.3f}"] + [f"{pred[k] / truth:.2f}" for k in shown])
    out(markdown_table(["fold", "kind", "child / adult", *shown], same))
    write_docs(args.write_docs, out.text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
