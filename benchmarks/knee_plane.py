"""The foot clean-up's knee bend plane: which hint, smoothed how much (error, skate, jerk).

    nice -n 10 python benchmarks/knee_plane.py [--shared ../shared/data]

Every same-action and new-action fold of bench_quality is fitted once and cleaned with each
variant: ``solved-axis`` (the given knee's offset from the solved hip-ankle axis, before
2026-12-25), ``own-line`` (its offset from its own hip-ankle line), and that smoothed over
0.05, 0.1 and 0.2 s (``KNEE_PLANE_SMOOTHING``). Per family (Xia, Bandai) over both protocols:
the geometric mean of the error over the first variant's, the mean |log jerk / child's jerk|
(bench_contribution's jerk of the body joints), the folds whose skate is at most the input's.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import warnings
from pathlib import Path
from unittest import mock

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.bench_contribution import _body, _jerk  # noqa: E402
from benchmarks.cross_family import family_of  # noqa: E402
from explorer.evaluate.datasets import cross_action_cases, poster_cases  # noqa: E402
from explorer.evaluate.metrics import compare  # noqa: E402
from explorer.ik import footik, two_bone  # noqa: E402
from explorer.rig.translate import fit_on_rigs, translate_from_rig  # noqa: E402
from explorer.style.translator import Translator  # noqa: E402

VARIANTS = {
    "solved-axis": None,
    "own-line": 0.0,
    "own-line 0.05 s": 0.05,
    "own-line 0.1 s": 0.1,
    "own-line 0.2 s": 0.2,
}


@contextlib.contextmanager
def variant(seconds: float | None):
    """The clean-up with the knee's hint of a variant (None: the offset from the solved axis)."""
    if seconds is None:
        with mock.patch.object(two_bone, "knee_bend", lambda hip, knee, ankle, *args: knee - hip):
            yield
    else:
        with mock.patch.object(footik, "KNEE_PLANE_SMOOTHING", seconds):
            yield


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shared", type=Path, default=ROOT.parent / "shared" / "data")
    args = parser.parse_args()
    if not (args.shared / "xia").is_dir():
        print(f"no shared data at {args.shared}: nothing to measure")
        return 0
    rows = []
    for case in poster_cases(args.shared) + cross_action_cases(args.shared):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            translator = Translator(progress=False)
            fit_on_rigs(translator, list(case.train))
            outputs = {}
            for name, seconds in VARIANTS.items():
                with variant(seconds):
                    outputs[name] = translate_from_rig(translator, case.adult).motion
        scores = compare({**outputs, "input": case.adult}, case.child)
        up = case.child.skeleton.up_axis
        child_jerk = _jerk(*_body(case.child, up))
        family = family_of(case.name)
        for name, motion in outputs.items():
            s = scores[name]
            rows.append(
                (
                    family,
                    case.name,
                    name,
                    s.error,
                    _jerk(*_body(motion, up)) / child_jerk,
                    s.skate <= scores["input"].skate,
                )
            )
    print("| family | variant | error / solved-axis | jerk \\|log\\| | skate <= input's |")
    print("|---|---|---:|---:|---:|")
    for family in ("xia", "bandai"):
        base = {
            fold: error for fam, fold, name, error, _, _ in rows if fam == family and name == "solved-axis"
        }
        for name in VARIANTS:
            mine = [r for r in rows if r[0] == family and r[2] == name]
            error = np.exp(np.mean([np.log(r[3] / base[r[1]]) for r in mine]))
            jerk = np.mean([abs(np.log(r[4])) for r in mine])
            print(f"| {family} | {name} | {error:.4f} | {jerk:.3f} | {sum(r[5] for r in mine)}/{len(mine)} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
