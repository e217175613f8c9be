"""Style translation: learn adult -> child from aligned pairs, translate new adult motion.

The fit / translate pattern (scikit-learn style): :meth:`Translator.fit` aligns every
training pair (:func:`explorer.align.motions.align_motions`) and identifies a linear
time-invariant state-space model per group of channels (:mod:`explorer.sysid.subspace`);
learned state ends in ``_``; :meth:`Translator.translate` runs a new adult motion through the
models. Local coordinates are causal, so streaming equals batch. The translator works on one
rig; :mod:`explorer.rig.translate` takes other rigs through the canonical body.

Design notes: docs/notes/translator_and_guard.md.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import replace
from functools import partial
from typing import Literal

import numpy as np

from explorer.align.imw import WarpParams
from explorer.align.motions import MotionAlignment
from explorer.errors import NotFittedError, check_choice
from explorer.ik.footik import keep_contacts
from explorer.ik.planted import PlantedFeet
from explorer.motion.cycles import timing_ratio
from explorer.motion.local import (
    DEFAULT_FLOOR_FRACTION,
    DEFAULT_HEADING_SMOOTHING,
    ROOT_CHANNELS,
    LocalMotion,
    to_local,
    to_world,
)
from explorer.motion.motion import Motion
from explorer.motion.resample import resample
from explorer.style.channel_model import model_outputs
from explorer.style.guard.blend import guarded_channels
from explorer.style.guard.novelty import Novelty
from explorer.style.guard.refits import FullFit
from explorer.style.guard.validation import fit_guard
from explorer.style.identify import IdentifySettings, identify_groups, reordered_models
from explorer.style.model_file import load_translator, save_translator
from explorer.style.settings import PARAM_NAMES, POSTER_SETTINGS, TIMING_MODES, check_translator_settings
from explorer.style.smoothing import training_smoothing
from explorer.style.timing import (
    chosen_timing,
    constant_times,
    input_frames,
    rate_rule,
    retime,
    times_from_rate,
)
from explorer.style.training import (
    RIG_HINT,
    Mapper,
    Pair,
    align_pair,
    aligned_pairs,
    along_paths,
    check_pairs,
    check_structure,
    group_experiments,
    model_groups,
    output_skeleton,
    training_data,
)
from explorer.style.translation import Translation
from explorer.threads import fixed_blas_threads

__all__ = ["Translator", "Pairs"]

Timing = Literal["constant", "learned", "reference", "input"]
ModelMode = Literal["per-joint", "whole-body"]
TimeBase = Literal["input", "child"]
Pairs = Sequence[Pair]


class Translator:
    """Adult -> child style translation by per-joint linear time-invariant models.

    Parameters
    ----------
    order
        Model order; None chooses it per group from the data (the identification's
        rule: the largest order the distinct frames support and the singular values
        justify), capped at ``max_order``.
    block_rows
        Hankel block rows; None for the identification's default.
    mode
        ``"per-joint"`` (default) or ``"whole-body"``.
    repeat
        Tile each training pair this many times (the poster used 28).
    feedthrough
        Estimate D (default) or keep it zero.
    warp
        Time warp of the alignment: ``"shared"`` (default: one warp keeps the body in
        sync) or ``"per-joint"`` (the poster's).
    warp_params
        Alignment settings; None for ``WarpParams.for_frame_rate`` of the data.
    timing
        Default timing of :meth:`translate`: ``"constant"`` (default), ``"learned"``,
        ``"reference"`` or ``"input"``.
    time_base
        ``"input"`` (train in the adult's time, learn the warp rate) or ``"child"``
        (train on the aligned input in the child's time, as the poster did).
    output_skeleton
        ``"child"``: the training child's skeleton (when it has the adult's
        structure); ``"scaled"``: the adult's scaled by the child/adult height ratio.
    max_order
        Cap of the data-chosen order (default 8).
    max_time_constant
        Seconds; poles slower than this are pulled in (see
        :func:`explorer.sysid.equilibrium.limit_poles`); None for no limit.
    residual
        Learn the residual ``y - u`` of each channel in normalized coordinates, so that
        a model that has learned nothing reduces to statistics mapping (in normalized
        coordinates statistics mapping is ``y = u``); False learns ``y`` itself, as the
        poster did. Without a ridge both give the same model when D is estimated.
    ridge
        Shrinkage of B and D (see :func:`explorer.sysid.equilibrium.equilibrium_bd`):
        toward statistics mapping with ``residual=True``.
    components
        Whole-body mode: principal components kept on each side.
    floor_fraction, heading_smoothing
        Local coordinates and normalization (method.md section 2).
    guard
        Validate by leaving each pair out and fall back, per joint, toward the simpler
        outputs on unfamiliar input (:mod:`explorer.style.guard.validation`).
    foot_cleanup
        Keep the input's foot contacts planted in the output (the :class:`Translation`'s
        ``contacts`` say which, for the BVH writer to keep them through the export:
        :func:`explorer.export.planted.planted_bvh`).
    progress
        Show a progress bar while fitting (None: only on a terminal).
    """

    def __init__(
        self,
        order: int | None = None,
        *,
        block_rows: int | None = None,
        mode: ModelMode = "per-joint",
        repeat: int = 1,
        feedthrough: bool = True,
        warp: str = "shared",
        warp_params: WarpParams | None = None,
        timing: Timing = "constant",
        time_base: TimeBase = "input",
        output_skeleton: str = "child",
        max_order: int = 8,
        max_time_constant: float | None = 0.2,
        residual: bool = True,
        ridge: float = 0.1,
        components: int = 8,
        floor_fraction: float = DEFAULT_FLOOR_FRACTION,
        heading_smoothing: float = DEFAULT_HEADING_SMOOTHING,
        guard: bool = True,
        foot_cleanup: bool = True,
        progress: bool | None = None,
    ) -> None:
        self.order = order
        self.block_rows = block_rows
        self.mode = mode
        self.repeat = repeat
        self.feedthrough = feedthrough
        self.warp = warp
        self.warp_params = warp_params
        self.timing = timing
        self.time_base = time_base
        self.output_skeleton = output_skeleton
        self.max_order = max_order
        self.max_time_constant = max_time_constant
        self.residual = residual
        self.ridge = ridge
        self.components = components
        self.floor_fraction = floor_fraction
        self.heading_smoothing = heading_smoothing
        self.guard = guard
        self.foot_cleanup = foot_cleanup
        self.progress = progress
        check_translator_settings(self)  # bad settings fail here, before any work

    @classmethod
    def poster(cls, **overrides) -> Translator:
        """The Eurographics 2018 poster's setting: per joint, order 40, each pair repeated
        28 times, per-joint warps, trained in the child's time, reference timing."""
        return cls(**{**POSTER_SETTINGS, **overrides})

    def get_params(self) -> dict:
        """The constructor parameters a model file keeps (``warp_params`` as a plain dict)."""
        params = {n: getattr(self, n) for n in PARAM_NAMES}
        params["warp_params"] = None if self.warp_params is None else vars(self.warp_params).copy()
        return params

    def clone(self, **changes) -> Translator:
        """A new, unfitted translator with these settings, ``changes`` applied (for example
        ``clone(order=4)``); like scikit-learn's ``clone`` followed by ``set_params``."""
        params = {n: getattr(self, n) for n in PARAM_NAMES}
        return type(self)(**{**params, "warp_params": self.warp_params, "progress": self.progress, **changes})

    def _aligner(self, fps: float) -> Callable[[Pair], MotionAlignment]:
        """Aligns an (adult, child) pair with this translator's settings at ``fps`` (picklable)."""
        params = self.warp_params if self.warp_params is not None else WarpParams.for_frame_rate(fps)
        return partial(align_pair, params=params, warp=self.warp, floor_fraction=self.floor_fraction)

    # ------------------------------------------------------------------ fitting
    @fixed_blas_threads
    def fit(
        self,
        pairs: Pairs,
        alignments: Sequence[MotionAlignment] | None = None,
        *,
        mapper: Mapper | None = None,
    ) -> Translator:
        """Align every pair and identify the models.

        Parameters
        ----------
        pairs
            Sequence of (adult Motion, child Motion), all of one skeleton structure.
        alignments
            Alignments of these pairs computed before (one per pair, as
            :func:`~explorer.align.motions.align_motions` returns them), to skip the
            alignment stage; the explorer's session passes its cached ones.
        mapper
            ``mapper(function, items)`` returning the results in order, like the
            built-in ``map`` (the default); the pairs are aligned and the joints
            identified through it, so an executor's ``map`` (for example
            :meth:`explorer.batch.executors.Executor.map`) runs them in parallel with
            results identical to the serial fit. ``function`` and the items are picklable.

        Returns
        -------
        Translator
            ``self``, fitted.

        Raises
        ------
        SkeletonMismatchError
            Pairs on different skeletons (:func:`explorer.rig.translate.fit_on_rigs` takes them).
        IdentificationError
            Too little data for the order (the message names the joint, the frames
            needed and a ``repeat`` that would do).
        """
        check_translator_settings(self)
        pairs = check_pairs(pairs, RIG_HINT)
        mapper = map if mapper is None else mapper
        align = self._aligner(pairs[0][0].fps)
        pairs, alignments = aligned_pairs(pairs, alignments, align, mapper, self.progress)
        self._fit_aligned(pairs, alignments, mapper)
        return self

    def _fit_aligned(
        self,
        pairs: list[Pair],
        alignments: list[MotionAlignment],
        mapper: Mapper,
        full: FullFit | None = None,
    ) -> None:
        """:meth:`fit` of checked pairs at one frame rate and their alignments; ``full``: what a
        left-out fit of the guard reuses of the full fit (:mod:`explorer.style.guard.refits`)."""
        adult0, fps = pairs[0][0], pairs[0][0].fps
        known = () if full is None else full.known
        data = training_data(
            pairs, alignments, self.heading_smoothing, self.floor_fraction, self.time_base, known
        )
        adults, children, u_train, y_train = data.adults, data.children, data.inputs, data.outputs
        self.adult_stats_, self.child_stats_ = data.adult_stats, data.child_stats
        self.alignments_ = tuple(alignments)
        up = alignments[0].adult.up_axis
        self.skeleton_, self.fps_ = adult0.skeleton.with_up_axis(up), fps
        heights = [a.height for a, _ in pairs], [c.height for _, c in pairs]
        self.height_ratio_ = float(np.mean(heights[1]) / np.mean(heights[0]))
        self.output_skeleton_ = output_skeleton(pairs, self.output_skeleton, self.height_ratio_, up)
        self.n_channels_ = adults[0].channels.shape[1]
        self.has_rate_ = self.time_base == "input"
        if self.has_rate_:
            self.rate_stats_, self.rate_range_ = data.rate_stats, data.rate_range
        groups = model_groups(adults[0], u_train, self.n_channels_, self.has_rate_, self.mode)
        jobs = [
            group_experiments(name, i, o, u_train, y_train, self.residual, self.components)
            for name, i, o in groups
        ]
        settings = IdentifySettings.of(self, fps)
        if full is not None:
            jobs = full.with_dynamics(jobs, pairs, data, settings)
        self.models_, self.identifications_, self.experiments_ = identify_groups(
            settings, jobs, mapper, self.progress
        )
        frames = [a.n_frames for a, _ in pairs], [c.n_frames for _, c in pairs]
        ratio = timing_ratio if full is None else full.timing_ratio
        ratios = [ratio(*p) for p in zip(adults, children)]
        self.rate_rule_, self.rate_, _ = rate_rule(*frames, ratios)
        self.guard_ = None
        if self.guard and self.time_base == "input":
            targets = [self.child_stats_.denormalize(y[:, : self.n_channels_]) for y in y_train]
            self._fit_guard(pairs, alignments, adults, children, targets, ratios, mapper)

    def _fit_guard(
        self, pairs, alignments, adults, children, targets, ratios: Sequence[float], mapper: Mapper
    ) -> None:
        """The guard (:func:`~explorer.style.guard.validation.fit_guard`, validated on clones of
        this translator fitted without a guard) and its output smoothing."""

        full = FullFit.of(self, pairs, list(zip(adults, children)))

        def refit(train: list[Pair], aligned: list[MotionAlignment]) -> Translator:
            sub = self.clone(guard=False, progress=False)
            sub._fit_aligned(train, aligned, mapper, full)
            return sub

        self.guard_ = fit_guard(self, refit, pairs, alignments, adults, targets, ratios)
        self.guard_ = replace(self.guard_, smoothing=training_smoothing(self, pairs))

    def with_order(self, order: int | None) -> Translator:
        """A copy with models of another order, re-estimated from the kept factorizations
        (no new alignment, no new QR or SVD)."""
        self._check_fitted()
        if not getattr(self, "identifications_", None):
            raise NotFittedError("this translator was loaded from a file; fit it again to change the order")
        other = self.clone(order=order)
        other.__dict__.update({k: v for k, v in self.__dict__.items() if k.endswith("_")})
        settings = IdentifySettings.of(other, self.fps_)
        other.models_ = reordered_models(settings, self.models_, self.identifications_, self.experiments_)
        return other

    # ------------------------------------------------------------------ translation
    def _check_fitted(self) -> None:
        if not hasattr(self, "models_"):
            raise NotFittedError("this Translator is not fitted yet: call fit(pairs) first")

    def _check_input(self, motion: Motion) -> Motion:
        check_structure(motion, self.skeleton_, "the input", hint=RIG_HINT)
        if abs(motion.fps - self.fps_) > 1e-6 * self.fps_:
            motion = resample(motion, self.fps_)
        return motion

    def local_input(self, motion: Motion) -> LocalMotion:
        """The causal local coordinates translation uses for ``motion``."""
        return to_local(
            self._check_input(motion), self.skeleton_.up_axis, self.heading_smoothing, causal=True
        )

    def _model_outputs(self, u: np.ndarray, clamp: bool = True) -> np.ndarray:
        """Every model's normalized outputs for normalized adult channels ``u`` (T, C); with a
        guard the models see ``u`` clamped to the training range (the passed-through
        channels are not clamped)."""
        guard = getattr(self, "guard_", None) if clamp else None
        bounds = () if guard is None else (guard.input_low, guard.input_high)
        return model_outputs(self.models_, u, self.n_channels_ + (1 if self.has_rate_ else 0), *bounds)

    def novelty(self, motion: Motion) -> Novelty | None:
        """How unlike the training inputs ``motion`` is, per joint (None without a guard)."""
        self._check_fitted()
        if getattr(self, "guard_", None) is None:
            return None
        return self.guard_.assess(self.adult_stats_.normalize(self.local_input(motion).channels))

    def _respond_local(
        self, local: LocalMotion, u: np.ndarray, guard: bool
    ) -> tuple[np.ndarray, np.ndarray | None, Novelty | None]:
        """De-normalized output channels for the input's ``local`` coordinates (``u``: their
        normalized channels), the warp rate (None without one) and the novelty the guard
        assessed (None without a guard)."""
        out = self._model_outputs(u, clamp=guard)
        novelty = None
        if guard and getattr(self, "guard_", None) is not None:
            novelty = self.guard_.assess(u)
            channels = guarded_channels(
                self.guard_, self.models_, local.channels, out, self.adult_stats_, self.child_stats_, novelty
            )
        else:
            channels = self.child_stats_.denormalize(out[:, : self.n_channels_])
        rate = None
        if self.has_rate_:
            # the rate model extrapolates poorly on new inputs (spikes of 5x seen on held-out
            # Xia walk frames): keep it within the 2nd to 98th percentile of the training rates
            rate = np.clip(self.rate_stats_.denormalize(out[:, -1:])[:, 0], *self.rate_range_)
        return channels, rate, novelty

    def translate(
        self,
        motion: Motion,
        timing: Timing | None = None,
        reference: Motion | None = None,
        *,
        guard: bool = True,
        foot_cleanup: bool | None = None,
    ) -> Translation:
        """Translate an adult motion into a child-like one.

        Parameters
        ----------
        motion
            Adult motion on the training skeleton (other rigs: :mod:`explorer.rig.translate`).
        timing
            ``"constant"``, ``"learned"``, ``"reference"`` or ``"input"``; the
            constructor's by default. ``"learned"`` falls back to ``"constant"`` (with a
            warning) when it lost to it in the fit's validation.
        reference
            Child motion whose timing to follow (timing ``"reference"``).
        guard
            Use the fitted guard (False: the models alone, as the streaming translator).
        foot_cleanup
            Keep the input's foot contacts; the constructor's setting by default.

        Returns
        -------
        Translation
            The motion (on :attr:`output_skeleton_`, at the training frame rate) with the
            novelty, foot contacts and timing used. Nothing is stored on the
            translator, so one fitted model serves any number of threads. A warning is
            issued when the input is unlike the training pairs (:meth:`novelty`).
        """
        self._check_fitted()
        timing = self.timing if timing is None else timing
        check_choice("timing", timing, TIMING_MODES)
        motion = self._check_input(motion)
        guard_ = getattr(self, "guard_", None) if guard else None
        timing, notes = chosen_timing(timing, self.has_rate_, reference, guard_)
        local = to_local(motion, self.skeleton_.up_axis, self.heading_smoothing, causal=True)
        u = self.adult_stats_.normalize(local.channels)
        novelty, rate_used = None, None
        frames = np.arange(motion.n_frames, dtype=float)
        if timing == "reference" and self.time_base == "child":  # the models on the aligned input
            alignment = self._reference_alignment(motion, reference)
            x = along_paths(alignment, u, self.skeleton_groups())
            channels, frames = self.child_stats_.denormalize(self._model_outputs(x)), alignment.reference_path
        else:
            channels, rate, novelty = self._respond_local(local, u, guard)
            if timing in ("constant", "learned"):
                if timing == "constant":  # a novelty comes with a guard
                    rate_used = self.rate_ if novelty is None else guard_.rate_for(self.rate_, novelty)
                    times = constant_times(motion.n_frames, rate_used)
                else:
                    times = times_from_rate(rate)
                channels, frames = retime(channels, times), input_frames(times)
            elif timing == "reference":
                alignment = self._reference_alignment(motion, reference)
                channels = along_paths(alignment, channels, self.skeleton_groups())
                frames = alignment.reference_path
        if guard_ is not None:
            channels = guard_.finish(channels, self.fps_)
        if novelty is not None and novelty.is_novel:
            notes.append(f"{motion.name or 'input'}: {novelty.warning}")
            warnings.warn(notes[-1], stacklevel=2)
        world = self.local_to_motion(local, channels, f"{motion.name or 'input'} (translated)")
        contacts = None
        if self.foot_cleanup if foot_cleanup is None else foot_cleanup:
            world = keep_contacts(motion, world, frames)
            contacts = PlantedFeet(motion, frames)  # for the BVH writer (explorer.export.planted)
        rate_used = None if rate_used is None else float(rate_used)
        return Translation(world, timing, rate_used, novelty, contacts, tuple(notes))

    def local_to_motion(self, local: LocalMotion, channels: np.ndarray, name: str | None = None) -> Motion:
        """World motion on :attr:`output_skeleton_` of output ``channels`` (T', C), starting
        at the start point and heading of the input's ``local``."""
        out = local.with_channels(channels, name=name)
        return to_world(
            LocalMotion(
                self.output_skeleton_, out.fps, out.joints, out.root, local.start, local.start_yaw, out.name
            )
        )

    def _reference_alignment(self, motion: Motion, reference: Motion) -> MotionAlignment:
        if abs(reference.fps - self.fps_) > 1e-6 * self.fps_:
            reference = resample(reference, self.fps_)
        return self._aligner(self.fps_)((motion, reference))

    def skeleton_groups(self) -> dict[str, np.ndarray]:
        """Channel columns of every joint (fixed ones too) and of the root."""
        n = 3 * self.skeleton_.n_joints
        groups = {name: np.arange(3 * j, 3 * j + 3) for j, name in enumerate(self.skeleton_.names)}
        groups["root"] = np.arange(n, n + len(ROOT_CHANNELS))
        return groups

    # ------------------------------------------------------------------ files
    def save(self, path) -> None:
        """Write the fitted translator to one ``.npz`` file (arrays plus a JSON header; no pickle)."""
        save_translator(self, path)

    @classmethod
    def load(cls, path) -> Translator:
        """Read a translator written by :meth:`save` (``allow_pickle=False``)."""
        return load_translator(path, cls)
