"""Training data of the translator: pair checks, alignment, paths per group, pooled statistics."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from explorer.align.motions import MotionAlignment, align_motions
from explorer.align.pair import CONSTANT_RANGE
from explorer.errors import MotionDataError, SettingsError, SkeletonMismatchError
from explorer.motion.cycles import cover_loops
from explorer.motion.local import ROOT_CHANNELS, ChannelStats, LocalMotion, to_local
from explorer.motion.motion import Motion
from explorer.motion.resample import interpolate_frames, resample
from explorer.motion.skeleton import Skeleton
from explorer.style.timing import smooth_inverse_warp, warp_rate
from explorer.sysid.statespace import StateSpace

__all__ = [
    "GroupJob",
    "Pair",
    "Mapper",
    "CONVERT_HINT",
    "RIG_HINT",
    "align_pair",
    "aligned_pairs",
    "along_paths",
    "check_pairs",
    "group_experiments",
    "check_structure",
    "path_for",
    "pooled_stats",
    "principal_basis",
    "still_frames",
    "training_channels",
    "TrainingData",
    "training_data",
    "output_skeleton",
    "RATE_FLOOR",
    "model_groups",
    "STATIC_SPEED",
]


Pair = tuple[Motion, Motion]
Mapper = Callable[[Callable, Iterable], Iterator]

CONVERT_HINT = "map both onto one joint list (for example Kinect joints with `explorer convert IN OUT.csv`)"
"""What a skeleton mismatch's message suggests."""
RIG_HINT = (
    f"{CONVERT_HINT}, or go through the canonical body with explorer.rig.translate (fit_on_rigs "
    "for pairs on different rigs, translate_from_rig or translate_on_rig for an input on another rig)"
)
"""What the translator's skeleton mismatch suggests: the rig layer around it."""


def check_pairs(pairs: Sequence[Pair], hint: str = CONVERT_HINT) -> list[Pair]:
    """Validate training pairs: a non-empty sequence of (adult, child) motions on one skeleton.

    Parameters
    ----------
    pairs
        ``[(adult, child), ...]``.
    hint
        What the message of a skeleton mismatch suggests.

    Returns
    -------
    list of (Motion, Motion)

    Raises
    ------
    MotionDataError
        No pairs, or something that is not a pair of motions.
    SkeletonMismatchError
        A motion whose skeleton structure differs from the first adult's.
    """
    if isinstance(pairs, tuple) and len(pairs) == 2 and all(isinstance(m, Motion) for m in pairs):
        raise MotionDataError("fit takes a sequence of (adult, child) pairs; wrap a single pair in a list")
    out = []
    for k, pair in enumerate(pairs):
        if not (
            isinstance(pair, (tuple, list)) and len(pair) == 2 and all(isinstance(m, Motion) for m in pair)
        ):
            raise MotionDataError(f"training pair {k} is not an (adult Motion, child Motion) pair")
        out.append((pair[0], pair[1]))
    if not out:
        raise MotionDataError("no training pairs: give at least one (adult, child) pair")
    reference = out[0][0]
    for k, (adult, child) in enumerate(out):
        for motion, role in ((adult, "adult"), (child, "child")):
            check_structure(motion, reference.skeleton, f"training pair {k}, {role}", reference.name, hint)
    return out


def check_structure(
    motion: Motion, skeleton: Skeleton, what: str, reference: str = "", hint: str = CONVERT_HINT
) -> None:
    """Raise :class:`SkeletonMismatchError` unless ``motion`` has ``skeleton``'s structure;
    the message names ``what`` and the joints that differ, and ends with ``hint``."""
    if motion.skeleton.same_structure(skeleton):
        return
    only_m = sorted(set(motion.skeleton.names) - set(skeleton.names))
    only_s = sorted(set(skeleton.names) - set(motion.skeleton.names))
    detail = "same joints, different parents"
    if only_m or only_s:
        detail = (
            f"only in it: {', '.join(only_m[:6]) or '-'}; "
            f"only in the training skeleton: {', '.join(only_s[:6]) or '-'}"
        )
    raise SkeletonMismatchError(
        f"{what} ({motion.name or 'motion'}) has a different skeleton from the training data"
        f"{' (' + reference + ')' if reference else ''}: {detail}; {hint}"
    )


def align_pair(pair: Pair, **settings) -> MotionAlignment:
    """:func:`~explorer.align.motions.align_motions` of ``(adult, child)`` with ``settings``
    (module level, so that a ``functools.partial`` of it pickles for an executor)."""
    return align_motions(pair[0], pair[1], **settings)


def aligned_pairs(
    pairs: list[Pair],
    alignments: Sequence[MotionAlignment] | None,
    align: Callable[[Pair], MotionAlignment],
    mapper: Mapper,
    progress: bool | None,
) -> tuple[list[Pair], list[MotionAlignment]]:
    """The pairs at the first adult's frame rate and their alignments: ``alignments`` when
    given (one per pair), else each pair (its loops covered:
    :func:`~explorer.motion.cycles.cover_loops`) aligned by ``align`` through ``mapper``."""
    from tqdm.auto import tqdm

    fps = pairs[0][0].fps
    pairs = [
        (a if a.fps == fps else resample(a, fps), c if c.fps == fps else resample(c, fps)) for a, c in pairs
    ]
    if alignments is None:
        pairs = cover_loops(pairs)
        disable = None if progress is None else not progress
        aligned = mapper(align, pairs)
        alignments = list(tqdm(aligned, total=len(pairs), desc="aligning", disable=disable, leave=False))
    elif len(alignments) != len(pairs):
        raise SettingsError(f"got {len(alignments)} alignments for {len(pairs)} pairs")
    return pairs, list(alignments)


def along_paths(alignment: MotionAlignment, values: np.ndarray, groups: dict[str, np.ndarray]) -> np.ndarray:
    """``values`` (T, C) in input time put on the reference child's frames, each group's
    columns (``groups``: name -> columns) along its own path (:func:`path_for`)."""
    out = np.empty((alignment.frames_output, values.shape[1]))
    for name, cols in groups.items():
        out[:, cols] = values[path_for(alignment, name)][:, cols]
    return out


def path_for(alignment: MotionAlignment, name: str) -> np.ndarray:
    """The path a group's channels follow: its own per joint, else the reference path."""
    if alignment.warp == "per-joint" and name in alignment.group_names:
        return alignment.path(name)
    return alignment.reference_path


STATIC_SPEED = 0.2
"""A frame whose joints move slower than this fraction of the clip's median speed is still."""


def still_frames(motion: LocalMotion) -> np.ndarray:
    """Frames where the joints move slower than :data:`STATIC_SPEED` of the clip's median
    speed (standing before and after a jump), shape (T,) bool."""
    speed = np.linalg.norm(np.diff(motion.joints, axis=0), axis=2).mean(axis=1)
    speed = np.concatenate([speed[:1], speed])
    return speed < STATIC_SPEED * np.median(speed)


def pooled_stats(locals_: list[LocalMotion], floor_fraction: float) -> ChannelStats:
    channels = np.concatenate([m.channels for m in locals_])
    floors = np.mean([m.channel_floors(floor_fraction) for m in locals_], axis=0)
    return ChannelStats.fit(channels, floors)


def principal_basis(x: np.ndarray, k: int) -> np.ndarray:
    """The leading ``k`` principal directions of (T, d) data (columns, orthonormal).

    Not centred: the data are normalized channels whose means are (near) zero, and an
    uncentred basis keeps ``x @ basis @ basis.T`` an exact projection."""
    _, s, vt = np.linalg.svd(x, full_matrices=False)
    k = max(1, min(k, int(np.sum(s > 1e-9 * s[0]))))
    return vt[:k].T


@dataclass
class GroupJob:
    """What the identification of one model needs (picklable, for parallel fits).

    Attributes
    ----------
    name
        Joint name, ``"root"`` or ``"body"``.
    inputs, outputs
        The model's columns (see :class:`~explorer.style.channel_model.ChannelModel`).
    experiments
        One (u, y) per training pair, in the model's coordinates; empty for a group
        whose inputs carry no signal.
    in_basis, out_basis, passthrough
        As in :class:`~explorer.style.channel_model.ChannelModel`.
    system
        The model's system when known before identification, else None: the guard's
        left-out fits keep the full fit's A and C, with B and D of their own experiments
        (:mod:`explorer.style.guard.refits`).
    """

    name: str
    inputs: np.ndarray
    outputs: np.ndarray
    experiments: list[tuple[np.ndarray, np.ndarray]]
    in_basis: np.ndarray | None = None
    out_basis: np.ndarray | None = None
    passthrough: np.ndarray | None = None
    system: StateSpace | None = None


def group_experiments(
    name: str,
    inputs: np.ndarray,
    outputs: np.ndarray,
    u_train: list[np.ndarray],
    y_train: list[np.ndarray],
    residual: bool,
    components: int,
) -> GroupJob:
    """One model's experiments: its columns of every pair, the residual ``y - u`` taken
    (``residual``) and, for the whole-body model, the principal bases applied."""
    if inputs.size == 0:
        return GroupJob(name, inputs, outputs, [])
    u_parts = [u[:, inputs] for u in u_train]
    passthrough = None
    if residual:
        passthrough = np.array([c if c in set(inputs.tolist()) else -1 for c in outputs], dtype=np.intp)
    y_parts = [y[:, outputs] for y in y_train]
    if passthrough is not None:
        used = passthrough >= 0
        for y, u in zip(y_parts, u_train):
            y[:, used] -= u[:, passthrough[used]]
    in_basis = out_basis = None
    if name == "body":
        in_basis = principal_basis(np.concatenate(u_parts), components)
        out_basis = principal_basis(np.concatenate(y_parts), components)
        u_parts = [u @ in_basis for u in u_parts]
        y_parts = [y @ out_basis for y in y_parts]
    return GroupJob(name, inputs, outputs, list(zip(u_parts, y_parts)), in_basis, out_basis, passthrough)


def training_channels(
    adults: list[LocalMotion],
    children: list[LocalMotion],
    alignments: list[MotionAlignment],
    adult_stats: ChannelStats,
    child_stats: ChannelStats,
    time_base: str,
) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray]]:
    """Normalized (input, output) channels per pair in the chosen time base (``"input"``:
    the child resampled along the inverse warp; ``"child"``: the adult along the warp),
    and the warp rates (input time base only)."""
    u_all, y_all, rates = [], [], []
    groups = adults[0].groups(include_fixed=True)
    for adult, child, alignment in zip(adults, children, alignments):
        u = adult_stats.normalize(adult.channels)
        v = child_stats.normalize(child.channels)
        n_adult = u.shape[0]
        if time_base == "input":
            y = np.empty_like(u)
            for path, cols in _columns_by_path(alignment, groups):
                y[:, cols] = interpolate_frames(v[:, cols], smooth_inverse_warp(path, n_adult, adult.fps))
            u_all.append(u)
            y_all.append(y)
            rates.append(warp_rate(alignment.reference_path, n_adult, adult.fps, still=still_frames(adult)))
        else:
            x = np.empty_like(v)
            for name, cols in groups.items():
                x[:, cols] = u[path_for(alignment, name)][:, cols]
            u_all.append(x)
            y_all.append(v)
    return u_all, y_all, rates


def _columns_by_path(
    alignment: MotionAlignment, groups: dict[str, np.ndarray]
) -> list[tuple[np.ndarray, np.ndarray]]:
    """``(path, columns)`` for each distinct path the groups follow (:func:`path_for`): one for a
    shared warp, so its inverse warp is smoothed once and not once per joint."""
    found: dict[int, tuple[np.ndarray, list[np.ndarray]]] = {}
    for name, cols in groups.items():
        path = path_for(alignment, name)
        found.setdefault(id(path), (path, []))[1].append(cols)
    return [(path, np.concatenate(cols)) for path, cols in found.values()]


RATE_FLOOR = 0.05
"""Deviation floor of the warp-rate channel (child frames per input frame)."""


@dataclass(frozen=True, eq=False)
class TrainingData:
    """The training pairs as the models see them (:func:`training_data`): causal local
    coordinates of the ``adults`` and ``children``, their pooled statistics, each pair's
    normalized ``inputs`` and ``outputs`` in the time base (:func:`training_channels`; the
    outputs end with the normalized warp rate when there is one), and the warp rate's
    statistics and 2nd to 98th percentile (None in the child's time base)."""

    adults: list[LocalMotion]
    children: list[LocalMotion]
    adult_stats: ChannelStats
    child_stats: ChannelStats
    inputs: list[np.ndarray]
    outputs: list[np.ndarray]
    rate_stats: ChannelStats | None = None
    rate_range: tuple[float, float] | None = None


def training_data(
    pairs: Sequence[Pair],
    alignments: Sequence[MotionAlignment],
    heading_smoothing: float,
    floor_fraction: float,
    time_base: str,
    known: Sequence[tuple[Motion, LocalMotion]] = (),
) -> TrainingData:
    """The pairs in causal local coordinates (up axis of the first alignment), normalized,
    in ``time_base`` (``"input"``: with the warp rate as one more output). ``known``: motions
    whose local coordinates were computed before with these settings (the guard's refits
    reuse the full fit's)."""
    up = alignments[0].adult.up_axis

    def local(motion: Motion) -> LocalMotion:
        found = next((coords for seen, coords in known if seen is motion), None)
        return to_local(motion, up, heading_smoothing, causal=True) if found is None else found

    adults = [local(a) for a, _ in pairs]
    children = [local(c) for _, c in pairs]
    adult_stats, child_stats = pooled_stats(adults, floor_fraction), pooled_stats(children, floor_fraction)
    u, y, rates = training_channels(adults, children, list(alignments), adult_stats, child_stats, time_base)
    if time_base != "input":
        return TrainingData(adults, children, adult_stats, child_stats, u, y)
    pooled = np.concatenate(rates)
    rate_stats = ChannelStats.fit(pooled[:, None], RATE_FLOOR)
    rate_range = (float(np.percentile(pooled, 2)), float(np.percentile(pooled, 98)))
    y = [np.hstack([v, rate_stats.normalize(r[:, None])]) for v, r in zip(y, rates)]
    return TrainingData(adults, children, adult_stats, child_stats, u, y, rate_stats, rate_range)


def output_skeleton(pairs: Sequence[Pair], choice: str, height_ratio: float, up_axis: int) -> Skeleton:
    """The skeleton of the translations (``choice``, see the translator's ``output_skeleton``):
    the first child's where it is ``"child"`` and has the adult's structure, else the first
    adult's scaled by ``height_ratio``; with ``up_axis``."""
    adult, child = pairs[0][0].skeleton, pairs[0][1].skeleton
    if choice == "child" and child.same_structure(adult):
        return child.with_up_axis(up_axis)
    return adult.scaled(height_ratio).with_up_axis(up_axis)


def model_groups(
    local: LocalMotion, u_train: list[np.ndarray], n_channels: int, has_rate: bool, mode: str
) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(name, input columns, output columns) of each model: per joint and the root, or
    ``"body"`` and ``"root"`` in whole-body mode; the root's outputs end with the warp
    rate (column ``n_channels``) when there is one. Inputs are the moving channels."""
    pooled = np.concatenate(u_train)
    moving = np.ptp(pooled, axis=0) > CONSTANT_RANGE
    c = n_channels
    rate = [c] if has_rate else []
    if mode == "whole-body":
        body = np.arange(c - len(ROOT_CHANNELS))
        root = np.arange(c - len(ROOT_CHANNELS), c)
        return [
            ("body", body[moving[body]], body),
            ("root", root[moving[root]], np.concatenate([root, rate]).astype(np.intp)),
        ]
    out = []
    for name, cols in local.groups().items():
        extra = rate if name == "root" else []
        out.append((name, cols[moving[cols]], np.concatenate([cols, extra]).astype(np.intp)))
    return out
