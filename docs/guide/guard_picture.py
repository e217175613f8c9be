"""Draw docs/guide/guard.png: how the guard's blend of one joint moves with the input's distance.

Fits a translator on the sample jump pair, then asks its guard for the weights of the four
candidate outputs of one joint at distances from the training frames running from 0 to
one and a half times the new-action distance. Run from the project root:

    python docs/guide/guard_picture.py
"""

from __future__ import annotations

import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from explorer.formats.io import load_motion  # noqa: E402
from explorer.style.guard.novelty import Novelty  # noqa: E402
from explorer.style.guard.weights import CANDIDATES  # noqa: E402
from explorer.style.translator import Translator  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
JOINT = "LeftLeg"
COLOURS = {"statsmap": "#d62728", "input": "#2ca02c", "offset": "#ff7f0e", "model": "#1f77b4"}
LABELS = {
    "statsmap": "statistics mapping",
    "input": "the input itself",
    "offset": "input + child-adult mean offset",
    "model": "the learned model",
}


def blend_by_distance(guard, joint: str, distances: np.ndarray) -> np.ndarray:
    """The joint's candidate weights (len(distances), 4) at each distance from the training frames."""
    k = guard.names.index(joint)
    familiar, novel = guard.reference.familiar[k], guard.reference.novel[k]
    rows = []
    for d in distances:
        dist = np.full(len(guard.names), d)
        familiarity = np.clip((novel - dist) / (novel - familiar), 0.0, 1.0)
        rows.append(guard.effective_weights(Novelty(guard.names, dist, familiarity))[k])
    return np.array(rows)


def main(out: Path = ROOT / "docs" / "guide" / "guard.png") -> Path:
    """Fit on the sample pair and draw the picture."""
    adult, child = (load_motion(ROOT / "data_samples" / f"{n}_jump.bvh") for n in ("adult", "child"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        guard = Translator().fit([(adult, child)]).guard_
    k = guard.names.index(JOINT)
    familiar, novel = guard.reference.familiar[k], guard.reference.novel[k]
    distances = np.linspace(0.0, 1.5 * novel, 400)
    weights = blend_by_distance(guard, JOINT, distances)
    fig, ax = plt.subplots(figsize=(8.5, 4.0), dpi=110)
    ax.stackplot(
        distances / novel,
        weights.T,
        colors=[COLOURS[c] for c in CANDIDATES],
        labels=[LABELS[c] for c in CANDIDATES],
        alpha=0.85,
    )
    marks = ((familiar / novel, "familiar\n(a trained action)"), (1.0, "new action"))
    for x, text in marks:
        ax.axvline(x, color="k", lw=0.8, ls="--")
        ax.text(x, 1.02, text, ha="center", va="bottom", fontsize=8)
    ax.set_xlim(0, distances[-1] / novel)
    ax.set_ylim(0, 1)
    ax.set_xlabel("the joint's distance from the training adults' frames (in new-action distances)")
    ax.set_ylabel("weight in the output")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=4, fontsize=8, frameon=False)
    ax.set_title(f"The guard's blend of {JOINT}, fitted on the sample jump pair", fontsize=10, pad=28)
    fig.tight_layout()
    fig.savefig(out)
    return out


if __name__ == "__main__":
    print(main())
