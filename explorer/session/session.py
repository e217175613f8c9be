"""The visual explorer's state: motions, parameters and results cached by stage.

A :class:`Session` is the front ends' single source of truth (the window, the Jupyter panel,
scripts); it imports no GUI toolkit. Each stage (alignment, identification, model,
translation: :mod:`explorer.session.stages`) is computed on first access and cached; a
change drops the stage it touches and every later one. Observers (:meth:`Session.observe`)
get a :class:`~explorer.session.params.Change` after every successful update; a bad update
raises an :class:`~explorer.errors.ExplorerError` and leaves the session as it was
(:meth:`Session.try_update` and :meth:`Session.try_load` return the message instead).

Design notes: docs/notes/session_and_batch.md.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType

import numpy as np

from explorer.align.imw import WarpParams
from explorer.align.motions import MotionAlignment
from explorer.align.pair import PreparedPair
from explorer.errors import ExplorerError, check_choice
from explorer.motion.local import DEFAULT_FLOOR_FRACTION
from explorer.motion.motion import Motion
from explorer.rig.translate import on_adult_rig
from explorer.session import stages
from explorer.session.joint_choice import default_joint
from explorer.session.params import ROLES, Change, SessionParams, check_motion, dropped_stages, validated
from explorer.session.recompute import Recompute, Results, Snapshot
from explorer.session.stages import STAGES, StageInputs
from explorer.style.translation import Translation
from explorer.style.translator import Translator

__all__ = ["Session"]


class Session:
    """Training pair, input, parameters and cached results of one exploration.

    Parameters
    ----------
    adult, child
        The training pair (same skeleton structure).
    input
        The adult motion to translate; the training adult when None.
    scale_smoothness, offset_smoothness
        F and G weights; by default ``WarpParams.for_frame_rate(adult.fps)``'s.
    warp, deletions, order, timing, joint, frame
        See :class:`~explorer.session.params.SessionParams`.
    band
        DTW band of the alignment (:class:`~explorer.align.imw.WarpParams`):
        ``"auto"`` (default), None (full matrix) or a half-width in adult frames.
    translator_options
        Other :class:`~explorer.style.translator.Translator` parameters (for
        example ``max_order``); ``order``, ``warp`` and ``warp_params`` come from
        the session.

    Examples
    --------
    >>> session = Session.from_files("adult_jump.bvh", "child_jump.bvh")  # doctest: +SKIP
    >>> session.update(order=4).stages  # doctest: +SKIP
    frozenset({'model', 'translation'})
    >>> session.translated.n_frames  # doctest: +SKIP
    """

    def __init__(
        self,
        adult: Motion,
        child: Motion,
        input: Motion | None = None,
        *,
        scale_smoothness: float | None = None,
        offset_smoothness: float | None = None,
        warp: str = "per-joint",
        deletions: bool = True,
        order: int | None = None,
        timing: str = "learned",
        joint: str | None = None,
        frame: int = 0,
        translator_options: dict | None = None,
        band: int | str | None = "auto",
    ) -> None:
        defaults = WarpParams.for_frame_rate(adult.fps, band=band)
        self._band = band
        self._motions: dict[str, Motion | None] = {}
        for role, motion in (("adult", adult), ("child", child), ("input", input)):
            if motion is not None:
                motion = on_adult_rig(role, motion, adult)
                check_motion(role, motion, adult)
            self._motions[role] = motion
        self._options = dict(translator_options or {})
        for key in ("order", "warp", "warp_params"):
            if key in self._options:
                raise ExplorerError(f"translator_options must not set {key!r}: it is a session parameter")
        self._cache: dict[str, object] = {}
        self._joint_cache: dict[str, MotionAlignment] = {}
        self._prepared: PreparedPair | None = None
        self._observers: list[Callable[[Change], None]] = []
        self._joints_of: PreparedPair | None = None
        self._joint_list: tuple[tuple[str, ...], np.ndarray] = ((), np.zeros(0))
        self._params = SessionParams(
            scale_smoothness=defaults.scale_smoothness if scale_smoothness is None else scale_smoothness,
            offset_smoothness=defaults.offset_smoothness if offset_smoothness is None else offset_smoothness,
        )
        self._params = self._validated(
            dict(warp=warp, deletions=deletions, order=order, timing=timing, frame=frame)
        )
        self.paths: dict[str, Path | None] = {role: None for role in ROLES}
        self.compute_counts: dict[str, int] = {stage: 0 for stage in (*STAGES, "joint_alignment")}
        self.notes: tuple[str, ...] = ()
        """Warnings of the last model estimate (order above what the data support, stabilization)."""
        if joint is not None:
            self._params = self._validated({"joint": joint})

    @classmethod
    def from_files(
        cls,
        adult: str | Path,
        child: str | Path,
        input: str | Path | None = None,
        *,
        fps: float = 30.0,
        max_gap: float | None = None,
        **params,
    ) -> Session:
        """A session on motion files (``.bvh`` or Kinect ``.csv``, resampled to ``fps``;
        ``max_gap``: the longest gap between Kinect rows that is interpolated)."""
        from explorer.formats.io import load_motion

        paths = {"adult": adult, "child": child, "input": input}
        load = lambda p: load_motion(p, fps=fps, max_gap=max_gap)  # noqa: E731
        motions = {r: None if p is None else load(p) for r, p in paths.items()}
        session = cls(motions["adult"], motions["child"], motions["input"], **params)
        session.paths = {r: None if p is None else Path(p) for r, p in paths.items()}
        return session

    # ------------------------------------------------------------------ state
    @property
    def params(self) -> SessionParams:
        """The current parameters."""
        return self._params

    @property
    def adult(self) -> Motion:
        """The training adult."""
        return self._motions["adult"]

    @property
    def child(self) -> Motion:
        """The training child."""
        return self._motions["child"]

    @property
    def input(self) -> Motion:
        """The motion translated (the training adult unless another was given)."""
        return self._motions["input"] or self._motions["adult"]

    @property
    def warp_params(self) -> WarpParams:
        """The alignment settings from F, G and ``deletions``."""
        p = self._params
        return WarpParams(
            scale_smoothness=float(p.scale_smoothness),
            offset_smoothness=float(p.offset_smoothness),
            deletions=bool(p.deletions),
            band=self._band,
        )

    @property
    def joint(self) -> str:
        """The selected joint (until one is chosen, :func:`default_joint`: the most moving hand or foot)."""
        if self._params.joint is None:
            names, spread = self._joint_info()
            self._params = replace(self._params, joint=default_joint(names, spread))
        return self._params.joint

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joints with a warp of their own (the choices of the joint selector)."""
        return self._joint_info()[0]

    def _joint_info(self) -> tuple[tuple[str, ...], np.ndarray]:
        """Warped joints of the adult (those whose local channels move, as the prepared pair
        found them) and how much each moves."""
        pair = self.prepared
        if self._joints_of is not pair:
            names = tuple(name for name in pair.groups if name != "root")
            if not names:
                raise ExplorerError(
                    f"{self.adult.name or 'adult'}: no joint moves; there is nothing to align"
                )
            joints, sk = pair.adult.joints, pair.adult.skeleton
            spread = np.array([joints[:, sk.index(n)].std(axis=0).sum() for n in names])
            self._joints_of, self._joint_list = pair, (names, spread)
        return self._joint_list

    def is_cached(self, stage: str) -> bool:
        """True when ``stage`` is computed and valid."""
        check_choice("stage", stage, STAGES)
        return stage in self._cache

    # ------------------------------------------------------------------ observers
    def observe(self, callback: Callable[[Change], None]) -> Callable[[], None]:
        """Call ``callback(change)`` after every successful update; returns a function that stops it."""
        self._observers.append(callback)

        def stop() -> None:
            if callback in self._observers:
                self._observers.remove(callback)

        return stop

    def _notify(self, change: Change) -> None:
        if change.params:
            for callback in list(self._observers):
                callback(change)

    # ------------------------------------------------------------------ updates
    def update(self, **changes) -> Change:
        """Set parameters (names of :class:`~explorer.session.params.SessionParams`); drop what
        depends on them.

        A new ``order`` is estimated at once (from the kept factorization), so an
        order the data cannot support raises here.

        Returns
        -------
        Change
            What changed (empty when every value was already set).

        Raises
        ------
        ExplorerError
            A bad value; the session is left unchanged.
        """
        new = self._validated(changes)
        changed = frozenset(name for name in changes if getattr(new, name) != getattr(self._params, name))
        if not changed:
            return Change(frozenset(), frozenset())
        return self._apply(changed, lambda: setattr(self, "_params", new))

    def set_motion(self, role: str, motion: Motion | None) -> Change:
        """Replace the adult, child or input motion (``None`` as input: the training adult)."""
        check_choice("role", role, ROLES)
        if motion is None and role != "input":
            raise ExplorerError(f"the {role} motion is required")
        if motion is not None:
            motion = on_adult_rig(role, motion, self.adult if role != "adult" else motion)
            check_motion(role, motion, self.adult if role != "adult" else motion)
            if role == "adult":
                for other in ("child", "input"):
                    if self._motions[other] is not None:
                        check_motion(other, self._motions[other], motion)

        def commit() -> None:
            self._motions[role] = motion

        return self._apply(frozenset({role}), commit)

    def load(self, role: str, path: str | Path, fps: float = 30.0, max_gap: float | None = None) -> Change:
        """Load a motion file as the adult, child or input; unchanged session when it fails."""
        from explorer.formats.io import load_motion

        motion = load_motion(path, fps=fps, max_gap=max_gap)
        change = self.set_motion(role, motion)
        self.paths[role] = Path(path)
        return change

    def try_update(self, **changes) -> str | None:
        """:meth:`update`, returning the error message (None on success) instead of raising."""
        try:
            self.update(**changes)
        except ExplorerError as exc:
            return str(exc)
        return None

    def try_load(self, role: str, path: str | Path, fps: float = 30.0) -> str | None:
        """:meth:`load`, returning the error message (None on success) instead of raising."""
        try:
            self.load(role, path, fps)
        except ExplorerError as exc:
            return str(exc)
        return None

    def try_translated(self) -> tuple[Motion | None, str | None]:
        """:attr:`translated`, or None and the error message when it cannot be computed."""
        try:
            return self.translated, None
        except ExplorerError as exc:
            return None, f"translation failed: {exc}"

    def _apply(self, changed: frozenset[str], commit: Callable[[], None]) -> Change:
        """Commit, drop the stages that depend on the change; roll back on an error."""
        dropped = dropped_stages(changed)
        saved = (self._params, dict(self._motions), dict(self._cache), dict(self._joint_cache), self.notes)
        try:
            commit()
            for stage in dropped:
                self._cache.pop(stage, None)
            if "alignment" in dropped:
                self._joint_cache.clear()
            if "order" in changed and "identification" in self._cache:
                self.model  # noqa: B018 - estimate now: a bad order must fail here
        except ExplorerError:
            self._params, self._motions, self._cache, self._joint_cache, self.notes = saved
            raise
        change = Change(changed, dropped)
        self._notify(change)
        return change

    def _validated(self, changes: dict) -> SessionParams:
        """The parameters with ``changes`` (:func:`~explorer.session.params.validated`)."""
        order_limit = lambda: self.order_limit if "identification" in self._cache else None  # noqa: E731
        return validated(self._params, changes, order_limit, lambda: self.joint_names)

    # ------------------------------------------------------------------ stages
    def _inputs(self) -> StageInputs:
        p = self._params
        floor = float(self._options.get("floor_fraction", DEFAULT_FLOOR_FRACTION))
        options = MappingProxyType(dict(self._options))
        return StageInputs(
            self.adult, self.child, self.input, p.warp, p.order, p.timing, self.warp_params, floor, options
        )

    def _stage(self, stage: str) -> object:
        """The cached value of ``stage``, computed first with the missing stages before it."""
        if stage not in self._cache:
            inputs = self._inputs()
            align = lambda: stages.align(inputs, self.prepared)  # noqa: E731
            for name in stages.missing(self._cache, stage):
                self._cache[name] = stages.compute(name, inputs, self._cache, align)
                self._computed(name)
        return self._cache[stage]

    def _computed(self, stage: str) -> None:
        self.compute_counts[stage] += 1
        if stage == "model":
            self.notes = self._cache["model"].notes

    @property
    def alignment(self) -> MotionAlignment:
        """The full alignment of the training pair (every joint)."""
        return self._stage("alignment")

    def joint_alignment(self, joint: str | None = None) -> MotionAlignment:
        """The alignment of one joint (the selected one by default).

        The full alignment when it is cached or the warp is shared; otherwise only
        that joint is warped (the same result as its part of the full alignment).
        """
        if "alignment" in self._cache or self._params.warp == "shared":
            return self.alignment
        joint = self.joint if joint is None else joint
        if joint not in self._joint_cache:
            self._joint_cache[joint] = stages.align(self._inputs(), self.prepared, [joint])
            self.compute_counts["joint_alignment"] += 1
        return self._joint_cache[joint]

    @property
    def prepared(self) -> PreparedPair:
        """The training pair in normalized local coordinates (computed once per pair:
        a change of F, G or the warp mode only warps)."""
        self._prepared = stages.prepared_pair(self._inputs(), self._prepared)
        return self._prepared

    @property
    def translator(self) -> Translator:
        """The translator fitted on the cached alignment, order chosen from the data
        (its factorizations are kept for :attr:`model`)."""
        return self._stage("identification")

    @property
    def order_limit(self) -> int:
        """The highest order every joint's factorization allows (at most the settings' cap)."""
        from explorer.style.settings import MAX_ORDER

        idents = self.translator.identifications_
        return min(MAX_ORDER, *(ident.max_order for ident in idents.values()))

    @property
    def model(self) -> Translator:
        """The translator at the chosen order (re-estimated from the kept factorization)."""
        return self._stage("model").model

    @property
    def translation(self) -> Translation:
        """The input translated with the chosen timing (reference: the training child), with
        its novelty and foot contacts."""
        return self._stage("translation")

    @property
    def translated(self) -> Motion:
        """The translated motion (:attr:`translation`'s)."""
        return self.translation.motion

    def refresh(self) -> None:
        """Compute every stage now (a plain script's way to see errors early)."""
        self.translated  # noqa: B018

    # ------------------------------------------------------------------ background
    def recompute(self) -> Recompute:
        """The missing stages as a :class:`~explorer.session.recompute.Recompute` job on a
        snapshot of this session: ``job.run()`` in a worker thread, ``job.install()`` back on
        this session's thread (see :mod:`explorer.session.recompute`)."""
        p = self._params
        warped_one = p.warp == "per-joint" and "alignment" not in self._cache
        joint = p.joint if warped_one and p.joint not in self._joint_cache else None
        cached = MappingProxyType({name: self._cache[name] for name in STAGES if name in self._cache})
        return Recompute(
            Snapshot(self._inputs_key(), self._inputs(), self._prepared, cached, joint), self.install
        )

    def _inputs_key(self) -> tuple:
        """What the stages depend on: the motions (by identity) and every parameter but joint and frame."""
        motions = tuple(id(self._motions[role]) for role in ROLES)
        return (*motions, replace(self._params, joint=None, frame=0))

    def install(self, results: Results) -> bool:
        """Cache what a :class:`~explorer.session.recompute.Recompute` job computed, on this
        session's thread: the stages it lacks, or the selected joint's alignment the job
        computed ahead of the rest.

        Returns
        -------
        bool
            False, installing nothing, when the session's motions or parameters (but the joint
            and the frame) changed since the job's snapshot, or when the results are a joint's
            alignment that the session has already (its own or the full one); else True.
        """
        if results.key != self._inputs_key():
            return False
        if not results.stages:  # the selected joint's alignment alone
            fresh = "alignment" not in self._cache and results.joint not in self._joint_cache
            if fresh:
                self._joint_cache[results.joint] = results.joint_alignment
                self.compute_counts["joint_alignment"] += 1
            return fresh
        if results.prepared is not None and results.prepared.is_of(self.adult, self.child):
            self._prepared = results.prepared
        for stage in STAGES:
            if stage not in self._cache and stage in results.stages:
                self._cache[stage] = results.stages[stage]
        if "model" in results.computed:
            self.notes = results.stages["model"].notes
        for stage in results.computed:
            self.compute_counts[stage] += 1
        return True

    @property
    def n_frames(self) -> int:
        """Frames of the longest of adult, child and (when computed) translated motion."""
        counts = [self.adult.n_frames, self.child.n_frames, self.input.n_frames]
        if "translation" in self._cache:
            counts.append(self._cache["translation"].motion.n_frames)
        return max(counts)

    def __repr__(self) -> str:
        cached = ", ".join(s for s in STAGES if s in self._cache) or "nothing"
        return f"Session({self.adult.name or 'adult'} -> {self.child.name or 'child'}; cached: {cached})"
