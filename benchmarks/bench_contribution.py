"""What the translation changes on a new action: the posture, the speed, the jerk, measured.

    nice -n 10 python benchmarks/bench_contribution.py [--shared ../shared/data] [--write-docs PATH]

On every leave-one-action-out fold (bench_quality's ``cross-action``), the input, statistics
mapping and the translation are compared with the real child in local coordinates (root
relative, heading normalized; body joints only, in child heights):

- posture: how much of the way from the input's mean pose to the child's the output goes
  (1: the child's mean pose, 0: the input's, below 0: further away);
- speed and jerk: the mean joint speed and the mean third difference (per second cubed) over
  the child's (1: moves as fast, or as jerkily, as the child).

The summary gives the median posture recovered and, for speed and jerk, the mean of |log(ratio)|
(the log of the geometric-mean factor by which they are off; 0: the child's; the input's figure
is what doing nothing scores).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.bench_quality import VARIANTS, method  # noqa: E402
from benchmarks.doc_tables import Recorder, add_write_docs, markdown_table, write_docs  # noqa: E402
from explorer.evaluate.baselines import StatsMapBaseline  # noqa: E402
from explorer.evaluate.datasets import cross_action_cases  # noqa: E402
from explorer.motion.local import to_local  # noqa: E402

METHODS = ("input", "statsmap", "translated")


def _body(motion, up_axis) -> tuple[np.ndarray, float]:
    """Local body joint positions (T, K, 3) in heights, and the frame rate."""
    skeleton = motion.skeleton
    body = np.setdiff1d(np.arange(skeleton.n_joints), skeleton.anchors)
    return to_local(motion, up_axis).joints[:, body] / motion.height, motion.fps


def _speed(joints: np.ndarray, fps: float) -> float:
    return float(np.linalg.norm(np.diff(joints, axis=0), axis=-1).mean() * fps)


def _jerk(joints: np.ndarray, fps: float) -> float:
    return float(np.linalg.norm(np.diff(joints, n=3, axis=0), axis=-1).mean() * fps**3)


def measure(shared: Path) -> dict[str, dict[str, dict[str, float]]]:
    """Fold -> method -> {posture, speed, jerk} (posture recovered; speed, jerk over the child's)."""
    translate = method(VARIANTS["translated"])
    out = {}
    for case in cross_action_cases(shared):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            outputs = {
                "input": case.adult,
                "statsmap": StatsMapBaseline().fit(case.train).translate(case.adult),
                "translated": translate(case.train, case.adult, case.child),
            }
        up = case.child.skeleton.up_axis
        child, fps_c = _body(case.child, up)
        pose_c = child.mean(axis=0)
        gap = np.linalg.norm(_body(case.adult, up)[0].mean(axis=0) - pose_c)
        rows = {}
        for name, motion in outputs.items():
            joints, fps = _body(motion, up)
            rows[name] = {
                "posture": float(1.0 - np.linalg.norm(joints.mean(axis=0) - pose_c) / gap),
                "speed": _speed(joints, fps) / _speed(child, fps_c),
                "jerk": _jerk(joints, fps) / _jerk(child, fps_c),
            }
        out[case.name] = rows
    return out


def _tables(results) -> tuple[list[str], list[list[str]], list[str], list[list[str]]]:
    columns = ["fold"] + [f"{m} {q}" for q in ("posture", "speed", "jerk") for m in METHODS]
    rows = [
        [fold] + [f"{r[m][q]:.2f}" for q in ("posture", "speed", "jerk") for m in METHODS]
        for fold, r in results.items()
    ]
    summary_columns = ["method", "posture recovered (median)", "speed |log ratio|", "jerk |log ratio|"]
    summary = []
    for m in METHODS:
        posture = np.median([r[m]["posture"] for r in results.values()])
        logs = {q: np.mean([abs(np.log(r[m][q])) for r in results.values()]) for q in ("speed", "jerk")}
        summary.append([m, f"{posture:.2f}", f"{logs['speed']:.3f}", f"{logs['jerk']:.3f}"])
    return columns, rows, summary_columns, summary


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shared", type=Path, default=ROOT.parent / "shared" / "data")
    add_write_docs(parser)
    args = parser.parse_args()
    if not (args.shared / "xia").is_dir():
        print(f"no shared data at {args.shared}: nothing to measure")
        return 0
    columns, rows, summary_columns, summary = _tables(measure(args.shared))
    report = Recorder()
    report(markdown_table(summary_columns, summary))
    report("")
    report(markdown_table(columns, rows))
    write_docs(args.write_docs, report.text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
