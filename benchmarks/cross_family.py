"""Cross-family validation of the guard's rules: choose on one data family, score on the other.

The leave-one-action-out folds (``cross-action``) fall into two families: Xia (neutral to
childlike and to old, 8 folds) and Bandai (normal to childish, 8 folds). Every variant of
:mod:`benchmarks.guard_variants` (the guard with one rule or constant changed) is scored on
every fold; then, for each direction, the variant with the lowest geometric mean error over
statistics mapping's on the family it is chosen on (ties, within the evidence, to the one with
fewer rules) is scored on the other family. A rule earns its place when its variant's
benefit (``translated`` against the variant without it) holds on both families.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np

from benchmarks.doc_tables import markdown_table
from benchmarks.guard_variants import SIMPLICITY, VARIANTS, cached_refits, variant
from explorer.evaluate.protocols import BASELINES, Case, run_cases, scored

__all__ = ["FAMILIES", "tied", "family_of", "run_variants", "family_scores", "choices", "text", "markdown"]

FAMILIES = ("xia", "bandai")


def family_of(case_name: str) -> str:
    """``xia`` or ``bandai`` from a fold's name (``xia-old punch (others)``, ``bandai dash (others)``)."""
    return "xia" if case_name.startswith("xia") else "bandai"


def run_variants(
    cases: Sequence[Case], names: Sequence[str], method: Callable, transform=None
) -> dict[str, dict[str, dict]]:
    """Fold -> method -> evaluation for the baselines and every variant in ``names``
    (``method()``: the translated method, run inside each variant's patches)."""

    def under(name: str):
        run = method()

        def apply(train, adult, child):
            with variant(name):
                return run(train, adult, child)

        return apply

    results = run_cases(cases, BASELINES, transform)
    with cached_refits():
        for name in names:
            for fold, scores in run_cases(cases, {name: under(name)}, transform).items():
                results[fold].update(scores)
    return results


def family_scores(results: Mapping[str, Mapping], name: str, family: str) -> dict[str, float]:
    """Over one family's folds: geometric means of ``name``'s error over statistics mapping's
    and over the input's, the worst fold over statistics mapping and the folds above 1.03 of it."""
    rows = [r for fold, r in results.items() if family_of(fold) == family]
    ok = [r for r in rows if scored(r.get(name)) and scored(r.get("statsmap"))]
    to_sm = np.array([r[name].error / r["statsmap"].error for r in ok])
    to_in = np.array([r[name].error / r["identity"].error for r in ok])
    if not ok:
        return {"x_statsmap": np.nan, "x_input": np.nan, "worst": np.nan, "above": 0, "failed": len(rows)}
    return {
        "x_statsmap": float(np.exp(np.log(to_sm).mean())),
        "x_input": float(np.exp(np.log(to_in).mean())),
        "worst": float(to_sm.max()),
        "above": int(np.sum(to_sm > 1.03)),
        "failed": len(rows) - len(ok),
    }


def _fold_logs(results: Mapping[str, Mapping], name: str, family: str) -> np.ndarray:
    """Per fold of ``family``, log(error / statistics mapping's error) of ``name`` (nan: not scored)."""
    rows = [r for fold, r in results.items() if family_of(fold) == family]
    return np.array([
        np.log(r[name].error / r["statsmap"].error) if scored(r.get(name)) and scored(r.get("statsmap"))
        else np.nan
        for r in rows
    ])  # fmt: skip


def tied(results: Mapping[str, Mapping], name: str, best: str, family: str) -> bool:
    """Whether ``name`` is no worse than ``best`` on ``family`` beyond the evidence: the mean over
    the folds of log(error / best's error) at most its standard error (a handful of folds
    cannot tell a smaller difference from chance)."""
    d = _fold_logs(results, name, family) - _fold_logs(results, best, family)
    d = d[np.isfinite(d)]
    if d.size < 2:
        return d.size == 1 and d[0] <= 0
    return float(d.mean()) <= float(d.std(ddof=1) / np.sqrt(d.size))


def against(results: Mapping[str, Mapping], name: str, reference: str, family: str) -> tuple[float, float]:
    """``name``'s geometric mean error over ``reference``'s on ``family``'s folds, and the
    standard error of its log (over the folds)."""
    d = _fold_logs(results, name, family) - _fold_logs(results, reference, family)
    d = d[np.isfinite(d)]
    if d.size < 2:
        return (float(np.exp(d.mean())) if d.size else np.nan), np.nan
    return float(np.exp(d.mean())), float(d.std(ddof=1) / np.sqrt(d.size))


def _verdict(ratio: float, se: float) -> str:
    """What the package's rule did against its variant: ``bought`` (the variant worse by more
    than the standard error), ``cost`` (better by more), else ``tie``."""
    if not np.isfinite(ratio) or not np.isfinite(se):
        return "-"
    log = np.log(ratio)
    return "bought" if log > se else "cost" if log < -se else "tie"


def _evidence_rows(results, names) -> list[list[str]]:
    rows = []
    for name in names:
        if name == "translated":
            continue
        cells = [name]
        for family in FAMILIES:
            ratio, se = against(results, name, "translated", family)
            cells += [f"{ratio:.3f}", f"{se:.3f}", _verdict(ratio, se)]
        rows.append(cells)
    return rows


EVIDENCE_COLUMNS = [
    "variant", "Xia / translated", "Xia s.e. (log)", "Xia: the rule", "Bandai / translated",
    "Bandai s.e. (log)", "Bandai: the rule",
]  # fmt: skip


def choices(results: Mapping[str, Mapping], names: Sequence[str]) -> list[tuple[str, str, str]]:
    """Per direction (chosen on, scored on): the variant chosen, the simplest of those tied
    (:func:`tied`) with the best geometric mean on the family chosen on."""
    out = []
    for chosen_on, scored_on in (FAMILIES, FAMILIES[::-1]):
        score = {n: family_scores(results, n, chosen_on)["x_statsmap"] for n in names}
        finite = [n for n in names if np.isfinite(score[n])]
        if not finite:  # nothing to choose on where the family has no folds (``--only``)
            continue
        best = min(finite, key=score.get)
        candidates = [n for n in finite if tied(results, n, best, chosen_on)]
        out.append((chosen_on, scored_on, min(candidates, key=lambda n: (SIMPLICITY.get(n, 1), score[n]))))
    return out


def _rows(results, names) -> list[list[str]]:
    rows = []
    for name in [*names, "identity", "scaling"]:
        cells = [name]
        for family in FAMILIES:
            s = family_scores(results, name, family)
            cells += [f"{s['x_statsmap']:.3f}", f"{s['x_input']:.3f}", f"{s['worst']:.3f}", str(s["above"])]
        rows.append(cells)
    return rows


COLUMNS = [
    "variant", "Xia x statsmap", "Xia x input", "Xia worst", "Xia > 1.03",
    "Bandai x statsmap", "Bandai x input", "Bandai worst", "Bandai > 1.03",
]  # fmt: skip


def _choice_rows(results, names) -> list[list[str]]:
    rows = []
    for chosen_on, scored_on, name in choices(results, names):
        s = family_scores(results, name, scored_on)
        rows.append([
            f"{chosen_on} -> {scored_on}", name, f"{s['x_statsmap']:.3f}", f"{s['x_input']:.3f}",
            f"{s['worst']:.3f}", str(s["above"]),
        ])  # fmt: skip
    return rows


CHOICE_COLUMNS = ["direction", "variant chosen", "x statsmap", "x input", "worst x statsmap", "folds > 1.03"]


def text(results: Mapping[str, Mapping], names: Sequence[str], choose: bool = True) -> str:
    """The variant table (geometric means per family) and, with ``choose``, the two choices, as
    plain text."""
    lines = ["".join(f"{c[:17]:>18}" for c in COLUMNS)]
    lines += ["".join(f"{c[:17]:>18}" for c in row) for row in _rows(results, names)]
    if "translated" in names:
        lines += ["", "".join(f"{c[:19]:>20}" for c in EVIDENCE_COLUMNS)]
        lines += ["".join(f"{c[:19]:>20}" for c in row) for row in _evidence_rows(results, names)]
    if not choose:
        return "\n".join(lines)
    lines += ["", "".join(f"{c[:17]:>18}" for c in CHOICE_COLUMNS)]
    lines += ["".join(f"{c[:17]:>18}" for c in row) for row in _choice_rows(results, names)]
    return "\n".join(lines)


def markdown(results: Mapping[str, Mapping], names: Sequence[str], title: str) -> str:
    """The same tables as Markdown, for the docs' quality page (the choices where the folds are
    new actions: the cross-family question)."""
    table = markdown_table(COLUMNS, _rows(results, names))
    if "translated" in names:
        table += (
            "\n\nEach variant's geometric mean error over the package's (`translated`) per family, the "
            "standard error of its log over the folds, and what the package's choice did against the "
            "variant (the rule the variant removes kept, or the one it adds left out): `bought` (the "
            "variant worse by more than the standard error), `cost` (better by more), `tie`.\n\n"
            + markdown_table(EVIDENCE_COLUMNS, _evidence_rows(results, names))
        )
    if not title.startswith(PROTOCOL_NEW_ACTION):
        return f"### Variants per family: {title}\n\n{table}"
    return (
        f"### Cross-family validation: {title}\n\n"
        "Every variant of the guard (one rule or constant changed) on the leave-one-action-out folds, "
        "geometric means per family of the error over statistics mapping's and over the input's; then the "
        "variant chosen on one family (the one with the fewest rules among those whose mean log error "
        "over the best variant's is within its standard error over the folds) scored on the other.\n\n"
        + table
        + "\n\n"
        + markdown_table(CHOICE_COLUMNS, _choice_rows(results, names))
    )


PROTOCOL_NEW_ACTION = "New action"


ALL = tuple(VARIANTS)
