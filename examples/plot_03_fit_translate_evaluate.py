"""
Fit, translate and evaluate against the baselines
=================================================

The main job (``explorer demo``): fit a translator on an adult/child pair, translate the
adult's second take, and score the result against the child beside three baselines: the input
itself, the input scaled to the child's size, and statistics mapping (each channel moved to
the child's mean and spread). The command-line equivalents are ``explorer fit``,
``explorer translate`` and ``explorer evaluate``.
"""

# %%
# Fit on the training pair
# ------------------------

import tempfile
import warnings
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from _paths import SAMPLES  # data_samples/ and ../shared/data (examples/_paths.py)

from explorer.evaluate import compare, format_table
from explorer.evaluate.baselines import baseline_translations
from explorer.export.write import write_motion
from explorer.formats.bvh import read_bvh
from explorer.style.translator import Translator

OUT = Path(tempfile.mkdtemp(prefix="explorer-gallery-"))

adult, child, adult2 = (
    read_bvh(SAMPLES / name).to_motion() for name in ("adult_jump.bvh", "child_jump.bvh", "adult2_jump.bvh")
)
with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # one short training pair: the guard warns it validates little
    translator = Translator().fit([(adult, child)])
print(f"{len(translator.models_)} per-joint models, timing {translator.timing!r}")

# %%
# Translate the adult's second take
# ---------------------------------
# The result is a :class:`~explorer.style.translation.Translation`: the motion, its timing,
# how unlike the training adults the input was (novelty) and the planted feet.

translation = translator.translate(adult2)
out = translation.motion
print(f"{adult2.n_frames} frames -> {out.n_frames} frames ({translation.timing} timing)")
if translation.novelty is not None:
    print(translation.novelty.describe())
print(write_motion(out, OUT / "adult2_childlike.bvh", feet=translation.contacts))

# %%
# Evaluate beside the baselines
# -----------------------------
# Error is the mean local joint position error after a time warp, relative to the child's
# height; ``x input`` and ``x statsmap`` divide it by the input's and statistics mapping's.
# Here the "child" is the training child: the sample has no second child take. Its arms
# lead its legs by 87 ms, which the dynamic models follow and statistics mapping cannot.

methods = {"translated": out, **baseline_translations([(adult, child)], adult2)}
results = compare(methods, child)
print(format_table(results))

# %%
# The same numbers as bars, and per joint:

names = list(results)
fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4), layout="constrained")
left.bar(names, [results[n].error for n in names], color=["tab:blue", "tab:green", "0.7", "0.5"])
left.set(ylabel="error (x child height)", title="error against the child")
joints = sorted(results["translated"].per_joint, key=results["identity"].per_joint.get)[-10:]
y = np.arange(len(joints))
for k, (name, color) in enumerate(
    (("identity", "tab:green"), ("statsmap", "0.5"), ("translated", "tab:blue"))
):
    errors = [results[name].per_joint[j] for j in joints]
    right.barh(y + 0.27 * (k - 1), errors, height=0.27, label=name, color=color)
right.set(
    yticks=y, yticklabels=joints, xlabel="error (x child height)", title="the 10 joints the input misses most"
)
right.legend()
plt.show()

# %%
# The left hand's path, seen from the side, for the input, the child and the translation:

fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
for motion, label, color in (
    (adult2, "input adult", "tab:green"),
    (child, "child", "tab:red"),
    (out, "translated", "tab:blue"),
):
    hand = motion.positions[:, motion.skeleton.index("LeftHand")]
    ax.plot(hand[:, 2] - hand[0, 2], hand[:, 1], color=color, label=label)
ax.set(aspect="equal", xlabel="forward (cm)", ylabel="up (cm)", title="LeftHand")
ax.legend()
plt.show()
