"""The cross-family validation's choice (benchmarks/cross_family.py): chosen on one family by
the geometric mean over statistics mapping, ties within the evidence to fewer rules."""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.cross_family import choices, family_of, family_scores, tied  # noqa: E402


@dataclass(frozen=True)
class _Scored:
    error: float
    failed: bool = False


def _results(ratios: dict[str, dict[str, list[float]]]) -> dict:
    """Folds -> method -> score, from per family per method the errors over statistics mapping's
    (statistics mapping's error 1, the input's 1.25)."""
    results = {}
    for family, methods in ratios.items():
        n = len(next(iter(methods.values())))
        for k in range(n):
            fold = {"statsmap": _Scored(1.0), "identity": _Scored(1.25)}
            fold.update({m: _Scored(r[k]) for m, r in methods.items()})
            results[f"{family} action{k} (others)"] = fold
    return results


def test_folds_are_told_apart_by_family():
    assert family_of("xia-childlike jump (others)") == "xia"
    assert family_of("xia-old walk (last 40%)") == "xia"
    assert family_of("bandai dash (others)") == "bandai"


def test_a_difference_within_its_standard_error_is_a_tie_that_goes_to_fewer_rules():
    """Known answer: on Xia the package (``translated``) is 2 % better on the geometric mean but
    loses one fold of four (the difference within its standard error): the variant with a rule fewer
    is chosen and scored on Bandai. On Bandai the variant is worse on every fold: the package."""
    results = _results({
        "xia": {"translated": [0.90, 0.90, 0.95, 0.90], "no-body-vote": [0.97, 0.86, 0.97, 0.93]},
        "bandai": {"translated": [0.80, 0.85, 0.90, 0.85], "no-body-vote": [0.90, 0.95, 0.97, 0.92]},
    })  # fmt: skip
    assert tied(results, "no-body-vote", "translated", "xia")
    assert not tied(results, "no-body-vote", "translated", "bandai")
    assert choices(results, ["translated", "no-body-vote"]) == [
        ("xia", "bandai", "no-body-vote"),
        ("bandai", "xia", "translated"),
    ]
    xia = family_scores(results, "translated", "xia")
    assert xia["x_statsmap"] == pytest.approx(np.exp(np.mean(np.log([0.90, 0.90, 0.95, 0.90]))))
    assert xia["x_input"] == pytest.approx(xia["x_statsmap"] / 1.25)
    assert xia["worst"] == pytest.approx(0.95) and xia["above"] == 0


def test_failed_folds_are_not_scored_and_are_counted():
    results = _results({"xia": {"translated": [0.9, 0.9]}, "bandai": {"translated": [0.9, 0.9]}})
    results["xia action0 (others)"]["translated"] = _Scored(0.0, failed=True)
    scores = family_scores(results, "translated", "xia")
    assert scores["failed"] == 1 and scores["x_statsmap"] == pytest.approx(0.9)
