"""
Align a pair and plot the warp
==============================

Iterative motion warping matches an adult and a child performance of the same action: a
time warp by dynamic programming (which adult frame each child frame shows) and, per
channel, a smooth scale ``a`` and offset ``b``. ``explorer align ADULT CHILD --plot OUT.png``
draws the same figure.
"""

# %%
# Load the pair
# -------------

import json

import matplotlib.pyplot as plt
import numpy as np
from _paths import SAMPLES, SHARED  # data_samples/ and ../shared/data (examples/_paths.py)

from explorer.align.motions import align_motions
from explorer.formats.bvh import read_bvh
from explorer.view.plots_alignment import plot_cost_history, plot_cost_matrix, plot_scale_offset

adult = read_bvh(SAMPLES / "adult_jump.bvh").to_motion()
child = read_bvh(SAMPLES / "child_jump.bvh").to_motion()

# %%
# One warp for the whole body
# ---------------------------
# ``warp="shared"`` is Hsu's choice (one time warp keeps the body in sync); the default,
# ``"per-joint"``, gives each joint a warp of its own, as the poster did.

alignment = align_motions(adult, child, warp="shared")
print(f"{alignment.frames_input} adult frames -> {alignment.frames_output} child frames")
print(f"{alignment.iterations} rounds, converged: {alignment.converged}")

# %%
# The cost matrix with the DTW path (repeated adult frames red, deleted ones blue), the
# scale and offset curves of the left hand, and the cost per round. The plot functions of
# :mod:`explorer.view.plots_alignment` draw into any matplotlib axes.

fig = plt.figure(figsize=(11, 7), layout="constrained")
grid = fig.add_gridspec(2, 2)
plot_cost_matrix(alignment, "LeftHand", frame=80, ax=fig.add_subplot(grid[:, 0]))
sub = grid[0, 1].subgridspec(2, 1)
ax_a = fig.add_subplot(sub[0])
plot_scale_offset(alignment, "LeftHand", frame=80, axes=(ax_a, fig.add_subplot(sub[1], sharex=ax_a)))
plot_cost_history(alignment, "LeftHand", ax=fig.add_subplot(grid[1, 1]))
plt.show()

# %%
# Against the true warp
# ---------------------
# The samples are generated with a known phase correspondence of the legs, trunk and root
# (``true_warp.json``); the child's arms swing 87 ms (about 4.5 adult frames) ahead of it.
# One warp for the whole body compromises between the two, so the recovered path follows
# the true warp within a frame on most frames, not all, and the left hand's own warp runs
# ahead of it. Where the adult stands still (the first and last frames) any of its still
# poses fits the child equally well.

truth = json.loads((SAMPLES / "true_warp.json").read_text())
true_path = np.asarray(truth["child_to_adult_frame"])
found = alignment.path()
close = np.abs(found - true_path) <= 1
print(f"within one adult frame of the true warp: {close.sum()} of {len(close)} child frames")

fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
ax.plot(true_path, color="0.6", lw=4, label="true warp")
ax.plot(found, color="tab:blue", lw=1.5, label="recovered (shared)")
per_joint = align_motions(adult, child, joints=["LeftHand"])
ax.plot(per_joint.path("LeftHand"), color="tab:red", lw=1, ls="--", label="recovered (LeftHand's own)")
ax.set(xlabel="child frame", ylabel="adult frame", title="the time warp")
ax.legend()
plt.show()

# %%
# A real pair
# -----------
# With ``../shared/data`` present, align a Xia neutral walk with its childlike version
# (per joint, the default); elsewhere this part is skipped.

xia = SHARED / "xia"
if (xia / "neutral_01_000.bvh").is_file():
    walk = read_bvh(xia / "neutral_01_000.bvh").to_motion()
    childlike = read_bvh(xia / "childlike_01_000.bvh").to_motion()
    real = align_motions(walk, childlike, joints=["RightFoot"])
    fig, ax = plt.subplots(figsize=(5, 4), layout="constrained")
    plot_cost_matrix(real, "RightFoot", ax=ax)
    plt.show()
else:
    print(f"skipped: {xia} is not present")
