"""Contact-preserving clean-up: planted feet stay where they were put down.

Three steps on joint positions: the whole body travels on its planted feet
(:func:`travel_correction`); every contact stretch of a foot joint is pinned horizontally,
faded in and out over ``fade`` seconds; the knee is placed by two-bone IK
(:func:`explorer.ik.two_bone.place_leg`) towards the pinned ankle.

Design notes: docs/notes/export_and_ik.md.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import gaussian_filter1d

from explorer.errors import MotionDataError, SkeletonMismatchError
from explorer.ik.two_bone import leg_lengths, place_leg
from explorer.motion.contacts import (
    CONTACT_HEIGHT,
    CONTACT_SOFTNESS,
    SKATE_SPEED,
    FootContacts,
    Leg,
    contact_weights,
    foot_heights,
    legs,
    soft_below,
)
from explorer.motion.local import detect_up_axis
from explorer.motion.motion import Motion
from explorer.motion.skeleton import Skeleton

__all__ = [
    "clean_feet",
    "follow_feet",
    "keep_contacts",
    "travel_correction",
]

FADE = 0.067
"""Seconds over which a pin fades in and out (two frames at 30 fps). Chosen on the quality
benchmark's same-action folds (issue 8, raw, with the single-pair guard weights of
:mod:`explorer.style.guard.blend`): against 0.1 s the error went from 0.450 to 0.443 times the
input's, skate from 0.0019 to 0.0015 heights/s and the largest jitter from 1.38 to 1.28
times the child's; 0.033 s was as accurate (0.441) but jerkier (1.56), 0.2 s worse on all
three (0.469, 0.0126, 1.53); across actions 0.889 -> 0.887. A long fade blends the pin into
frames where the translated foot was already moving, and moves the leg away from the
translation there."""
FOLLOW_FADE = 0.1
"""Seconds over which :func:`follow_feet` fades the written feet back to the cleaned ones.
Longer than :data:`FADE`: at 0.067 s the written Xia childlike walk (same action) was 1.12
times as jerky as its plain export (1.51 against 1.35 times the child's), at 0.1 s 1.09
(1.47)."""
TRAVEL_SMOOTHING = 0.05
"""Seconds: the Gaussian that smooths the travel correction (step 1). Unsmoothed, the
models' foot noise went into the body's path and from there, through the pins, into the
local foot positions."""
KNEE_PLANE_SMOOTHING = 0.2
"""Seconds: the Gaussian over which the clean-up's knee takes its bend plane
(:func:`explorer.ik.two_bone.knee_bend`). Measured with the knee off its own hip-ankle line
(mean |log jerk / child's| over the same- and new-action folds, Xia / Bandai; unsmoothed
0.432 / 0.759, the offset from the solved axis before 0.459 / 0.761): 0.05 s 0.394 / 0.756,
0.1 s 0.378 / 0.752, 0.2 s 0.376 / 0.751; each family chooses 0.2 s and the other agrees;
error within 0.1 %, skate unchanged. The arms' swivel (:data:`explorer.ik.reach.SWIVEL_SMOOTHING`)
is smoothed over the same 0.2 s."""
LEG_SOFTNESS = 0.01
"""Fraction of the leg's length over which the ankle's reach eases out before full extension
(:func:`explorer.ik.two_bone.soft_reach`), on every frame: near full extension the solved knee
moves much faster than the hip-ankle distance, and a pinned ankle there made the knees pop
(the Xia childlike walk as a new action: its knees 8-14 times the jerk of the uncleaned
translation). Chosen across families (mean |log| of the jerk over the child's, local body
joints, on the same- and new-action folds; error within 0.1 % of none's on every family): Xia
chose 0.005 (0.401 against 0.488 without), which scored Bandai 0.771 (0.791 without); Bandai
chose 0.02 (0.747), which scored Xia 0.420. 0.01, between them: Xia 0.409, Bandai 0.760; skate at
most the input's on every fold, as before."""
PASSES = 3
""":func:`keep_contacts` cleans up to this many times, adding the contacts found on the
cleaned motion (feet slowed down by a pin may become planted by the skate measure's test)."""


def _segments(mask: np.ndarray) -> list[tuple[int, int]]:
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)))


def _smoothstep(n: int) -> np.ndarray:
    """Weights of the ``n`` frames after a pin ends (before it starts, mirrored): 1 -> 0,
    with zero slope at both ends."""
    w = 1.0 - np.arange(1, n + 1) / (n + 1)
    return w * w * (3.0 - 2.0 * w)


def _fade(mask: np.ndarray, fade: int) -> np.ndarray:
    """(T, K) 0/1 contacts widened by a smoothstep fade of ``fade`` frames on each side."""
    weight = mask.astype(float)
    for k, w in enumerate(_smoothstep(fade), start=1):
        if k >= mask.shape[0]:
            break
        weight[k:] = np.maximum(weight[k:], w * mask[:-k])
        weight[:-k] = np.maximum(weight[:-k], w * mask[k:])
    return weight


def _rotate(v: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """(T, ..., 2) vectors turned by ``angle`` (T,) radians in their plane."""
    c = np.cos(angle).reshape((-1,) + (1,) * (v.ndim - 2))
    s = np.sin(angle).reshape(c.shape)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def travel_correction(
    positions: np.ndarray,
    joints: np.ndarray,
    mask: np.ndarray,
    flat: list[int],
    fps: float,
    height: float,
    fade: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """Whole-body turn (T,) and horizontal shift (T, 2) that keep planted foot joints still.

    Frame to frame, the body is moved back by the rigid motion of the foot joints in
    contact (``mask`` (T, K) over ``joints``, 0/1 or contact weights, legs ordered as
    :func:`legs`, faded over ``fade`` frames; a joint's weight falls to 0 between 0.5 and 1 x
    :data:`SKATE_SPEED`, so a swinging foot does not pull the body): their weighted mean step, and, while
    both feet are down, their weighted turn about the vertical (a body that spins on two
    planted feet; on one foot the turn is left alone, so that walks still turn). The
    steps are smoothed over :data:`TRAVEL_SMOOTHING` seconds and composed; frame 0 is
    unchanged. Apply with ``R(turn[t]) @ p + shift[t]`` on the horizontal coordinates.
    """
    x = positions[:, joints][..., flat]
    n = x.shape[0]
    if n < 2:
        return np.zeros(n), np.zeros((n, 2))
    step = np.diff(x, axis=0)  # (T-1, K, 2)
    weight = _fade(mask, fade)
    weight = np.minimum(weight[1:], weight[:-1])
    speed = np.linalg.norm(step, axis=-1) * fps / height
    weight = weight * np.clip(2.0 - 2.0 * speed / SKATE_SPEED, 0.0, 1.0)
    total = weight.sum(axis=1)
    norm = np.maximum(total, 1e-12)[:, None]
    before = (weight[..., None] * x[:-1]).sum(axis=1) / norm  # weighted centroids
    after = (weight[..., None] * x[1:]).sum(axis=1) / norm
    p, q = x[1:] - after[:, None], x[:-1] - before[:, None]
    cross = (weight * (p[..., 0] * q[..., 1] - p[..., 1] * q[..., 0])).sum(axis=1)
    dot = (weight * (p * q).sum(axis=-1)).sum(axis=1)
    legs_down = weight.reshape(n - 1, -1, 2).max(axis=2)
    both = legs_down.min(axis=1) if legs_down.shape[1] == 2 else np.zeros(n - 1)
    turn = np.arctan2(cross, dot) * both
    reach = total / np.maximum(total, 1.0)
    move = after - _rotate(after, turn) + reach[:, None] * (before - after)
    sigma = TRAVEL_SMOOTHING * fps
    if sigma > 0 and n > 3:
        turn = gaussian_filter1d(turn, sigma, mode="nearest")
        move = gaussian_filter1d(move, sigma, axis=0, mode="nearest")
    angle = np.concatenate([[0.0], np.cumsum(turn)])
    shift = np.concatenate([np.zeros((1, 2)), np.cumsum(_rotate(move, angle[:-1]), axis=0)])
    return angle, shift


def _joined_means(x: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Per frame and column of ``x`` (T, K, D) with ``weight`` (T, K) in [0, 1]: the mean of ``x``
    over the frames joined to it, frame ``s`` counted for frame ``t`` by the product of the
    weights from ``s`` to ``t`` (both included); 0 where the weight is 0.

    A stretch of weight 1 gets its plain mean on every frame; a frame of weight 0 cuts two
    stretches apart, and one of a small weight joins them by as little, so the means change
    by little with the weights. The sums run both ways (``run_t = a_t (v_t + run_{t-1})``
    and back, :func:`_decaying_sums`) and the count rides along as a last column of ones."""
    values = np.concatenate([x, np.ones(x.shape[:-1] + (1,))], axis=-1)
    weighted = weight[..., None] * values
    left = _decaying_sums(weighted, weight)
    right = _decaying_sums(weighted[::-1], weight[::-1])[::-1]
    total = left + right - weighted
    count = total[..., -1:]
    return np.where(count > 0, total[..., :-1] / np.maximum(count, 1e-300), 0.0)


_BLOCK = 8
"""Frames per block of :func:`_decaying_sums` (its factor matrices hold ``T x _BLOCK`` entries per
column of ``d``)."""


def _decaying_sums(e: np.ndarray, d: np.ndarray) -> np.ndarray:
    """``c_t = e_t + d_t c_{t-1}`` (``c_{-1} = 0``) over the frames of ``e`` (T, K, V), with
    factors ``d`` (T, K) in [0, 1], vectorized over frames.

    Within each block of :data:`_BLOCK` frames, ``c`` is a lower triangular matrix of the
    products ``d_{s+1} ... d_t`` (from sums of logs, all at most 0, so nothing overflows; a
    zero factor cuts the product) times ``e``; the blocks' last values then follow the same
    recurrence one level up, with each block's whole product as the factor, and carry into
    the next block. Meant for finite ``e``: a non-finite value spreads to its whole block."""
    T, K = d.shape
    if T == 0:
        return e.copy()
    n = -(-T // _BLOCK)
    pad = n * _BLOCK - T
    # blocks as (n, K, B): the frames of a block last, so that the element-wise work runs along them
    e_blocks = np.concatenate([e, np.zeros((pad,) + e.shape[1:])]).reshape(n, _BLOCK, K, -1)
    e_blocks = e_blocks.transpose(0, 2, 1, 3)  # (n, K, B, V)
    d_blocks = np.concatenate([d, np.ones((pad, K))]).reshape(n, _BLOCK, K).transpose(0, 2, 1)
    cut = d_blocks == 0
    logs = np.cumsum(np.log(np.where(cut, 1.0, d_blocks)), axis=-1)  # (n, K, B)
    cuts = np.cumsum(cut, axis=-1)
    joined = np.tri(_BLOCK, dtype=bool) & (cuts[..., :, None] == cuts[..., None, :])  # (n, K, t, s)
    factors = np.exp(np.where(joined, logs[..., :, None] - logs[..., None, :], -np.inf))
    c = factors @ e_blocks  # (n, K, B, V)
    if n > 1:
        whole = np.where(cuts[..., -1] == 0, np.exp(logs[..., -1]), 0.0)  # (n, K)
        carried = _decaying_sums(c[:, :, -1], whole)  # each block's last value, (n, K, V)
        so_far = np.where(cuts == 0, np.exp(logs), 0.0)  # d from the block's start to t
        c[1:] += so_far[1:, :, :, None] * carried[:-1, :, None]
    return c.transpose(0, 2, 1, 3).reshape((n * _BLOCK,) + e.shape[1:])[:T]


def _pins(x: np.ndarray, weight: np.ndarray, fade: int) -> tuple[np.ndarray, np.ndarray]:
    """Per frame: the pinned positions of joints ``x`` (T, K, D) with contact weights ``weight``
    (T, K), and the pins' weights (T, K) in [0, 1].

    Each contact stretch is pinned at the joint's mean position over it (weighted, see
    :func:`_joined_means`), faded in and out over ``fade`` frames (:func:`_fade`); where
    the fades of stretches overlap, their pins are averaged by weight."""
    mean = _joined_means(x, weight)
    num, den = weight[..., None] * mean, weight.copy()
    for k, w in enumerate(_smoothstep(fade), start=1):
        if k >= x.shape[0]:
            break
        num[k:] += w * weight[:-k, :, None] * mean[:-k]
        num[:-k] += w * weight[k:, :, None] * mean[k:]
        den[k:] += w * weight[:-k]
        den[:-k] += w * weight[k:]
    goal = np.where(den[..., None] > 0, num / np.maximum(den, 1e-300)[..., None], x)
    return goal, np.minimum(_fade(weight, fade), 1.0)


def clean_feet(motion: Motion, contacts: FootContacts, fade: float = FADE) -> Motion:
    """``motion`` with its feet pinned during ``contacts`` (same skeleton, frames, rate).

    Parameters
    ----------
    motion
        Joint positions (T, J, 3).
    contacts
        Contacts on ``motion``'s frames (for a translation: its own and the input's carried
        over by the timing, see :func:`keep_contacts`), by their weights
        (:attr:`~explorer.motion.contacts.FootContacts.weights`): the cleaned motion changes
        by little with them.
    fade
        Seconds over which a pin fades in before and out after a contact.

    Returns
    -------
    Motion
        A new motion; the input is not modified.
    """
    pos = np.array(motion.positions)
    if contacts.mask.shape[0] != motion.n_frames or not contacts.mask.any():
        return motion
    weight = contacts.weights
    up = detect_up_axis(motion)
    flat = [a for a in range(3) if a != up]
    n_fade = max(0, int(round(fade * motion.fps)))
    height = motion.height
    if motion.n_frames > 1:
        turn, shift = travel_correction(pos, contacts.joints, weight, flat, motion.fps, height, n_fade)
        pos[..., flat] = _rotate(pos[..., flat], turn) + shift[:, None, :]
    base = pos.copy()
    goal, pinned = _pins(pos[:, contacts.joints], weight, n_fade)
    plans = []
    for k, leg in enumerate(legs(motion.skeleton)):
        ankle_weight = pinned[:, 2 * k]
        target = pos[:, leg.ankle].copy()
        target[:, flat] += ankle_weight[:, None] * (goal[:, 2 * k][:, flat] - target[:, flat])
        plans.append((leg, target, goal[:, 2 * k + 1], pinned[:, 2 * k + 1], leg_lengths(base, leg)))
    for leg, target, toe_goal, toe_weight, lengths in plans:  # every target before any leg moves
        place_leg(
            pos, motion.skeleton, leg, target, None, lengths, toe_goal, toe_weight, flat, LEG_SOFTNESS,
            motion.fps, KNEE_PLANE_SMOOTHING,
        )  # fmt: skip
    return motion.with_positions(pos)


def _carried_contacts(
    source: Motion, output: Motion, frames: np.ndarray
) -> tuple[FootContacts, np.ndarray] | None:
    """The contacts :func:`keep_contacts` pins on ``output`` (weights) and, of them, the weights
    of those carried over from ``source`` (``held``, (T_out, K)); None where either has no
    recognisable legs."""
    try:
        contacts = contact_weights(source, speed=SKATE_SPEED)
        heights = foot_heights(output)
    except (SkeletonMismatchError, MotionDataError):
        return None
    frames = np.asarray(frames, float)
    if frames.shape[0] != output.n_frames:
        frames = np.interp(np.linspace(0, 1, output.n_frames), np.linspace(0, 1, frames.shape[0]), frames)
    held = contacts.resampled(frames).weights * soft_below(heights, CONTACT_HEIGHT, CONTACT_SOFTNESS)
    weight = np.maximum(contact_weights(output, speed=SKATE_SPEED).weights, held)
    return FootContacts(contacts.joints, weight > 0, weight), held


def follow_feet(
    written: Motion, cleaned: Motion, source: Motion, frames: np.ndarray, fade: float = FOLLOW_FADE
) -> Motion:
    """``written`` (a cleaned motion after the BVH export) with its feet put back, horizontally,
    where ``cleaned`` had them on their contacts.

    Parameters
    ----------
    written
        ``cleaned`` as the export wrote it (same joints and frames, the template's bones).
    cleaned
        The motion before the export, its feet cleaned (:func:`keep_contacts`).
    source, frames
        As in :func:`keep_contacts`: the contacts pinned are those of ``cleaned`` and of
        ``written`` (the skate measure's test) and ``source``'s carried over by ``frames``.
    fade
        Seconds over which the correction fades in and out around each contact.

    Returns
    -------
    Motion
        A new motion: on every contact (faded) the ankle is put over ``cleaned``'s ankle by
        two-bone IK on ``written``'s bones, and the toe (with what hangs below it) over
        ``cleaned``'s toe; the heights stay ``written``'s, but where ankle and toe are both
        planted the toe is held at its stretch's mean height over the ankle
        (:func:`_hold_foot_pitch`). The feet are not pinned afresh:
        ``cleaned``'s feet are already planted, and only the export moved them (by at most
        1.4 % of the height on Bandai walk take 2, 5 % on the Xia childlike walk). Pinning
        the exported feet anew (:func:`keep_contacts`, how the writer did it before) moved
        the knees by up to 19 % of the height and took the written jitter of Bandai walk
        take 2 from 1.55 to 2.01 times the child's (Xia-old walk across actions: 1.55 ->
        2.11).
    """
    found = _carried_contacts(source, cleaned, frames)
    if found is None or written.n_frames != cleaned.n_frames:
        return written
    contact = np.maximum(found[0].weights, contact_weights(written, speed=SKATE_SPEED).weights)
    if not contact.any():
        return written
    fade_frames = max(0, int(round(fade * written.fps)))
    weight = _fade(contact, fade_frames)
    pos = np.array(written.positions)
    goal = cleaned.positions
    up = detect_up_axis(written)
    flat = [a for a in range(3) if a != up]
    skeleton = written.skeleton
    for k, leg in enumerate(legs(skeleton)):
        ankle_weight = weight[:, 2 * k]
        target = pos[:, leg.ankle].copy()
        target[:, flat] += ankle_weight[:, None] * (goal[:, leg.ankle][:, flat] - target[:, flat])
        place_leg(
            pos, skeleton, leg, target, ankle_weight > 0, leg_lengths(pos, leg), goal[:, leg.toe],
            weight[:, 2 * k + 1], flat, fps=written.fps, bend_smoothing=KNEE_PLANE_SMOOTHING,
        )  # fmt: skip
        flat_foot = np.minimum(contact[:, 2 * k], contact[:, 2 * k + 1])
        _hold_foot_pitch(pos, skeleton, leg, flat_foot, fade_frames, up)
    return written.with_positions(pos)


def _hold_foot_pitch(
    pos: np.ndarray, skeleton: Skeleton, leg: Leg, flat_foot: np.ndarray, fade: int, up: int
) -> None:
    """In place on ``pos``: on the frames where ankle and toe are both planted
    (``flat_foot``, the smaller of their contact weights, faded over ``fade`` frames), the
    toe (with what hangs below it) moved vertically to its stretch's mean height over the ankle.

    With both horizontally pinned, the foot then keeps one direction over the stretch, and
    the export, which keeps the direction from ankle to toe and restores the foot's length,
    puts the toe on one spot: before, the toe's own height went up and down against the
    ankle's and the export slid it along the foot (the written Bandai wave's toes at 0.0007
    heights/s, its ankles at 0)."""
    if not flat_foot.any():
        return
    rel = pos[:, leg.toe, up] - pos[:, leg.ankle, up]
    goal, weight = _pins(rel[:, None, None], flat_foot[:, None], fade)
    lift = weight[:, 0] * (goal[:, 0, 0] - rel)
    pos[:, list(skeleton.subtree(leg.toe)), up] += lift[:, None]


def keep_contacts(source: Motion, output: Motion, frames: np.ndarray) -> Motion:
    """``output`` with the foot contacts of ``source`` kept.

    Parameters
    ----------
    source
        The motion whose contacts count (a translation's adult input).
    output
        The motion to clean (same skeleton structure).
    frames
        Fractional ``source`` frame of every ``output`` frame, shape (T_out,) (the timing).

    Returns
    -------
    Motion
        ``output`` cleaned; unchanged when the skeleton has no recognisable legs.

    Notes
    -----
    The contacts pinned are those the skate measure sees on ``output``
    (:func:`~explorer.motion.contacts.contact_weights` with the speed limit
    :data:`~explorer.motion.contacts.SKATE_SPEED`), together with those of ``source``
    carried over by ``frames`` on the frames where ``output``'s foot joint is low (within
    :data:`~explorer.motion.contacts.CONTACT_HEIGHT`); the latter hold however far the
    output's foot strays, so a standing input gives standing feet. All are weights, so the
    cleaned motion changes by little with ``output`` (a translation computed in another
    process, whose last bits differ, is cleaned alike). Up to :data:`PASSES`
    times, contacts found on the cleaned motion are added and ``output`` cleaned again.
    Before (pins on the ankle only, moving the whole foot, corrections smoothed):
    skate above the input's on the Xia walks (0.36 and 0.26 against 0.09 heights/s)
    and the Bandai wave (0.19 against 0.0001); after: at most the input's in every
    fold of ``benchmarks/bench_quality.py``.
    """
    found = _carried_contacts(source, output, frames)
    if found is None:
        return output
    contacts = found[0]
    weight = contacts.weights
    cleaned = clean_feet(output, contacts)
    for _ in range(PASSES - 1):
        grown = np.maximum(weight, contact_weights(cleaned, speed=SKATE_SPEED).weights)
        if np.array_equal(grown, weight):
            break
        weight = grown
        cleaned = clean_feet(output, FootContacts(contacts.joints, weight > 0, weight))
    return cleaned
