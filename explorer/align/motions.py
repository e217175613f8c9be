"""Alignment of two motions: local coordinates, normalization, then iterative motion warping.

This is the correspondence stage as the rest of explorer uses it: it turns an adult
and a child :class:`~explorer.motion.motion.Motion` into normalized local channels
(method.md section 2), groups them per joint (or shares one time warp over all of
them) and runs :func:`explorer.align.imw.imw_groups` on them.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

import explorer.align.cost_view as cost_views
from explorer.align.band import memory_budget
from explorer.align.cost_view import CostView
from explorer.align.dtw import frame_costs
from explorer.align.imw import WarpParams, WarpResult, imw_groups
from explorer.align.pair import PreparedPair, prepare_pair
from explorer.align.settings import WARP_MODES
from explorer.align.spacewarp import apply_warp
from explorer.errors import AlignmentError, check_choice
from explorer.motion.local import DEFAULT_FLOOR_FRACTION, ChannelStats, LocalMotion
from explorer.motion.motion import Motion

__all__ = ["MotionAlignment", "align_motions", "WarpMode"]

WarpMode = Literal["per-joint", "shared"]
ROOT_GROUP = "root"


@dataclass(frozen=True, eq=False)
class MotionAlignment:
    """The correspondence of an adult and a child motion.

    Attributes
    ----------
    prepared
        The pair in normalized local coordinates (:class:`~explorer.align.pair.PreparedPair`); its
        ``adult``, ``child``, ``adult_stats``, ``child_stats``, ``u`` and ``v`` are
        also attributes of the alignment.
    warp
        ``"per-joint"`` (one time warp per joint and one for the root channels) or
        ``"shared"`` (one for all).
    group_names
        Name of each warped group: joint names and ``"root"``; ``("shared",)``.
    group_columns
        Columns of ``u``/``v`` in each group.
    results
        One :class:`WarpResult` per group.
    params
        The warping settings used.
    """

    prepared: PreparedPair
    warp: WarpMode
    group_names: tuple[str, ...]
    group_columns: tuple[np.ndarray, ...]
    results: tuple[WarpResult, ...]
    params: WarpParams

    @classmethod
    def merge(cls, parts: Sequence[MotionAlignment]) -> MotionAlignment:
        """One per-joint alignment from alignments of a few joints each (``align_motions(...,
        joints=...)``, one prepared pair, the same settings): the same as aligning them all at
        once, as the groups are independent. The groups come in the prepared pair's order.

        Raises
        ------
        AlignmentError
            No parts, a shared warp, or parts of other pairs or settings.
        """
        if not parts:
            raise AlignmentError("no alignments to merge")
        first = parts[0]
        same = (
            p.warp == "per-joint" and p.prepared is first.prepared and p.params == first.params for p in parts
        )
        if not all(same):
            raise AlignmentError("only per-joint alignments of one prepared pair and setting merge")
        groups = {}
        for part in parts:
            groups.update(zip(part.group_names, zip(part.group_columns, part.results)))
        names = tuple(name for name in first.prepared.groups if name in groups)
        columns = tuple(groups[name][0] for name in names)
        return cls(
            first.prepared, "per-joint", names, columns, tuple(groups[n][1] for n in names), first.params
        )

    def head(self, adult_frames: int, child_frames: int, source: tuple[Motion, Motion]) -> MotionAlignment:
        """This correspondence on the first ``adult_frames`` and ``child_frames`` of the pair.

        ``source`` is those frames as motions. Every path is cut to the child's first frames
        and clipped to the adult's, the scales and offsets to the adult's frames: the whole
        pair's alignment seen on its first frames, not the one they would get on their own
        (the guard's half-split validation, which scores the later half against this
        alignment's targets, takes it so; :mod:`explorer.style.guard.validation`).

        Raises
        ------
        AlignmentError
            Frame counts outside the pair's.
        """
        ta, tc = int(adult_frames), int(child_frames)
        if not (0 < ta <= self.frames_input and 0 < tc <= self.frames_output):
            raise AlignmentError(
                f"cannot cut {ta} adult and {tc} child frames from an alignment of "
                f"{self.frames_input} and {self.frames_output}"
            )
        p = self.prepared
        u, v = p.u[:ta], p.v[:tc]
        first = lambda local, n: replace(local, joints=local.joints[:n], root=local.root[:n])  # noqa: E731
        prepared = replace(p, source=source, adult=first(p.adult, ta), child=first(p.child, tc), u=u, v=v)
        results = []
        for cols, result in zip(self.group_columns, self.results):
            path = np.minimum(result.path[:tc], ta - 1)
            scale, offset = result.scale[:ta], result.offset[:ta]
            warped = apply_warp(u[:, cols], path, scale, offset)
            results.append(replace(result, path=path, scale=scale, offset=offset, warped=warped))
        return replace(self, prepared=prepared, results=tuple(results))

    # ------------------------------------------------------------------ the pair
    @property
    def adult(self) -> LocalMotion:
        """The adult in local coordinates."""
        return self.prepared.adult

    @property
    def child(self) -> LocalMotion:
        """The child in local coordinates (resampled to the adult's rate if it differed)."""
        return self.prepared.child

    @property
    def adult_stats(self) -> ChannelStats:
        """Normalization statistics of the adult."""
        return self.prepared.adult_stats

    @property
    def child_stats(self) -> ChannelStats:
        """Normalization statistics of the child."""
        return self.prepared.child_stats

    @property
    def u(self) -> np.ndarray:
        """Normalized adult channels, shape (T, C)."""
        return self.prepared.u

    @property
    def v(self) -> np.ndarray:
        """Normalized child channels, shape (T', C)."""
        return self.prepared.v

    # ------------------------------------------------------------------ lookup
    @property
    def frames_input(self) -> int:
        """Adult frames T."""
        return self.u.shape[0]

    @property
    def frames_output(self) -> int:
        """Child frames T'."""
        return self.v.shape[0]

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joints that were warped: joints whose local channels are all constant (the hip
        centre, zero-length offsets from it, a rigid pelvis) are left out."""
        warped = set(np.concatenate(self.group_columns).tolist())
        groups = self.adult.groups(include_fixed=True)
        return tuple(n for n, cols in groups.items() if n != ROOT_GROUP and warped & set(cols.tolist()))

    def _group_of(self, joint: str | None) -> int:
        if self.warp == "shared" or joint is None:
            return 0
        try:
            return self.group_names.index(joint)
        except ValueError:
            raise AlignmentError(
                f"no warp for joint {joint!r}; warped joints are: {', '.join(self.group_names)}"
            ) from None

    def columns_of(self, joint: str) -> np.ndarray:
        """Channel columns of a joint (or ``"root"``)."""
        groups = self.adult.groups(include_fixed=True)
        if joint not in groups:
            raise AlignmentError(f"no joint {joint!r}; joints are: {', '.join(groups)}")
        return groups[joint]

    def path(self, joint: str | None = None) -> np.ndarray:
        """Adult frame of every child frame, shape (T',); per joint, or the shared one."""
        return self.results[self._group_of(joint)].path

    @property
    def reference_path(self) -> np.ndarray:
        """The path that channels without a warp of their own follow: the shared one, or
        the root channels' one per joint."""
        if self.warp == "per-joint" and ROOT_GROUP in self.group_names:
            return self.path(ROOT_GROUP)
        return self.results[0].path

    def scale(self) -> np.ndarray:
        """Scale a of every channel, shape (T, C); 1 where a channel is not warped."""
        return self._assemble("scale", 1.0, self.frames_input)

    def offset(self) -> np.ndarray:
        """Offset b of every channel, shape (T, C); 0 where a channel is not warped."""
        return self._assemble("offset", 0.0, self.frames_input)

    def warped(self) -> np.ndarray:
        """The warped adult channels ``a[p] u[p] + b[p]`` on the child's frames, shape (T', C).

        Channels that are not warped hold the adult channel along the shared (or
        root) path.
        """
        out = self.u[self.reference_path].copy()
        for cols, result in zip(self.group_columns, self.results):
            out[:, cols] = result.warped
        return out

    def _assemble(self, field: str, fill: float, n: int) -> np.ndarray:
        out = np.full((n, self.u.shape[1]), fill)
        for cols, result in zip(self.group_columns, self.results):
            out[:, cols] = getattr(result, field)
        return out

    def _warped_group(self, joint: str | None) -> tuple[np.ndarray, np.ndarray]:
        g = self._group_of(joint)
        cols = self.group_columns[g]
        result = self.results[g]
        return result.scale * self.u[:, cols] + result.offset, self.v[:, cols]

    def cost_matrix(self, joint: str | None = None) -> np.ndarray:
        """Frame distances of the final warp for a joint's group, shape (T', T).

        Raises
        ------
        AlignmentError
            When the matrix would exceed the alignment memory budget (long clips): use
            :meth:`cost_view`, which decimates it.
        """
        need = self.frames_input * self.frames_output * 8
        if need > memory_budget(self.params.memory_budget):
            raise AlignmentError(
                f"the {self.frames_output} x {self.frames_input} cost matrix ({need / 2**30:.1f} GiB) "
                "exceeds the memory budget; use cost_view(), which keeps every k-th frame"
            )
        return frame_costs(*self._warped_group(joint))

    def cost_view(self, joint: str | None = None, max_side: int | None = None) -> CostView:
        """Frame distances of the final warp for a joint's group, for display: the whole
        matrix where it fits the memory budget, else every k-th frame of both clips
        (at most ``max_side`` a side, default :data:`explorer.align.cost_view.MAX_SIDE`),
        with the frames of its rows and columns (:func:`explorer.align.cost_view.cost_view`)."""
        warped, v = self._warped_group(joint)
        side = cost_views.MAX_SIDE if max_side is None else max_side
        return cost_views.cost_view(warped, v, max_side=side, budget=self.params.memory_budget)

    # ------------------------------------------------------------------ summary
    @property
    def cost_history(self) -> np.ndarray:
        """Total E per round, summed over groups (a group that stopped keeps its last value)."""
        longest = max(len(r.cost_history) for r in self.results)
        padded = [
            np.pad(r.cost_history, (0, longest - len(r.cost_history)), mode="edge") for r in self.results
        ]
        return np.sum(padded, axis=0)

    @property
    def iterations(self) -> int:
        """Most rounds any group took."""
        return max(r.iterations for r in self.results)

    @property
    def converged(self) -> bool:
        """True when every group converged before the iteration cap."""
        return all(r.converged for r in self.results)

    def summary(self) -> dict:
        """The JSON document of ``explorer align --json`` (keys are a contract)."""
        doc: dict = {
            "adult": self.adult.name,
            "child": self.child.name,
            "frames_input": self.frames_input,
            "frames_output": self.frames_output,
            "fps": self.adult.fps,
            "warp": self.warp,
        }
        if self.warp == "shared":
            doc["path"] = self.results[0].path.tolist()
        else:
            doc["paths"] = {name: r.path.tolist() for name, r in zip(self.group_names, self.results)}
        doc["cost_history"] = [float(c) for c in self.cost_history]
        doc["iterations"] = self.iterations
        doc["converged"] = self.converged
        doc["band"] = self.results[0].band  # the band used (None: full matrix); params.band is the setting
        scale, offset = self.scale(), self.offset()
        joints = {}
        for name in (*self.joint_names, ROOT_GROUP):
            cols = self.columns_of(name)
            joints[name] = {
                "scale": _stats(scale[:, cols]),
                "offset": _stats(offset[:, cols]),
            }
        doc["joints"] = joints
        p = self.params
        doc["params"] = {
            "scale_smoothness": p.scale_smoothness,
            "offset_smoothness": p.offset_smoothness,
            "deletions": p.deletions,
            "max_repeats": p.max_repeats,
            "band": p.band,
            "memory_budget": p.memory_budget,
            "drift": p.drift,
            "max_iter": p.max_iter,
            "tol": p.tol,
        }
        return doc


def _stats(values: np.ndarray) -> dict[str, float]:
    return {"mean": float(values.mean()), "min": float(values.min()), "max": float(values.max())}


def align_motions(
    adult: Motion,
    child: Motion,
    params: WarpParams | None = None,
    warp: WarpMode = "per-joint",
    *,
    joint_map: Mapping[str, str] | None = None,
    floor_fraction: float = DEFAULT_FLOOR_FRACTION,
    joints: Sequence[str] | None = None,
    prepared: PreparedPair | None = None,
) -> MotionAlignment:
    """Align an adult and a child motion by iterative motion warping.

    Parameters
    ----------
    adult
        Input motion (T frames).
    child
        Output motion (T' frames); resampled to the adult's frame rate if needed.
    params
        Warp settings; by default ``WarpParams.for_frame_rate(adult.fps)``, which
        keeps the smoothing length at about 0.26 s whatever the frame rate.
    warp
        ``"per-joint"`` (default, the poster's choice) or ``"shared"`` (Hsu's).
    joint_map
        Adult joint name to child joint name, for different skeletons.
    floor_fraction
        Deviation floor for normalization, a fraction of skeleton height.
    joints
        Per joint only: warp just these groups (joint names or ``"root"``); the
        result holds their warps only, each the same as in a full alignment (the
        groups are independent). The explorer uses it to redraw the selected
        joint's warp first. None (default) warps every group.
    prepared
        The pair's :func:`~explorer.align.pair.prepare_pair` (same motions, ``floor_fraction`` and
        ``joint_map``), to skip local coordinates and normalization: only the
        warp runs. The result is the same as without it.

    Returns
    -------
    MotionAlignment

    Raises
    ------
    AlignmentError
        Bad settings or clips, or ``prepared`` made from another pair or settings.

    Examples
    --------
    >>> result = align_motions(adult, child, warp="shared")  # doctest: +SKIP
    >>> result.path()[:5], result.converged  # doctest: +SKIP
    """
    check_choice("warp", warp, WARP_MODES, AlignmentError)
    if prepared is None:
        prepared = prepare_pair(adult, child, floor_fraction, joint_map=joint_map)
    else:
        prepared.check(adult, child, floor_fraction, joint_map)
    params = WarpParams.for_frame_rate(prepared.adult.fps) if params is None else params
    groups = dict(prepared.groups)
    if joints is not None and warp == "per-joint":
        unknown = [j for j in joints if j not in groups]
        if unknown:
            raise AlignmentError(
                f"no warp for joint(s) {', '.join(map(repr, unknown))}; "
                f"warped joints are: {', '.join(groups)}"
            )
        groups = {name: cols for name, cols in groups.items() if name in set(joints)}
        if not groups:
            raise AlignmentError("joints is empty: name at least one joint to warp, or pass None for all")
    if warp == "shared":
        names: tuple[str, ...] = ("shared",)
        columns: tuple[np.ndarray, ...] = (np.concatenate(list(groups.values())),)
    else:
        names = tuple(groups)
        columns = tuple(groups.values())
    results = imw_groups(prepared.u, prepared.v, columns, params, channel_names=prepared.adult.channel_names)
    return MotionAlignment(prepared, warp, names, columns, results, params)
