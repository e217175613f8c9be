"""What the guard's left-out fits reuse of the full fit: its dynamics, and no new pass over the data.

Each left-out fit (:mod:`explorer.style.guard.validation`) fits every joint again on some of
the pairs (all but one, or one pair's first half with the others), normalized by those pairs'
pooled statistics. It keeps the full fit's dynamics, the A and C of each joint's model (C in its
own output coordinates), and estimates B and D, how the inputs drive them, on its pairs alone.
With A fixed, the normal equations of B and D are sums over the pairs of products of filtered
inputs and outputs (:mod:`explorer.sysid.signal_moments`), and a pair's experiment in the
left-out fit's coordinates is an affine map of the same experiment in the full fit's: the
channels are renormalized (``u' = a u + b`` per channel) and the residual outputs ``y - u``
follow. So :class:`FullFit` computes each pair's moments once, from the full fit's experiments,
maps them into every left-out fit's coordinates and gives each job its system; a left-out fit
then identifies nothing, except the jobs :meth:`FullFit.with_dynamics` leaves as they are (a
repeated pair, principal bases, columns that differ from the full fit's, no pair of the full
fit). A pair that is not one of the full fit's (the first half of a pair, in the half-split
validation) adds its own moments. The local coordinates and timing ratios of the full fit's
pairs are kept too. Why the dynamics are shared, and what it costs the validation:
docs/notes/translator_and_guard.md.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from explorer.motion.cycles import timing_ratio
from explorer.motion.local import ChannelStats, LocalMotion
from explorer.motion.motion import Motion
from explorer.style.channel_model import ChannelModel
from explorer.style.training import GroupJob
from explorer.sysid.equilibrium import equilibrium_bd
from explorer.sysid.signal_moments import SignalMoments, equilibrium_bd_from_moments
from explorer.sysid.statespace import StateSpace

__all__ = ["FullFit"]


@dataclass(eq=False)
class FullFit:
    """What a fitted translator's left-out fits reuse of its fit.

    Attributes
    ----------
    pairs
        The full fit's training pairs, in its order (matched by the identity of both motions).
    known
        ``(motion, local coordinates)`` of every training adult and child
        (:func:`~explorer.style.training.training_data`'s ``known``).
    adult_stats, child_stats, rate_stats
        The full fit's normalization (``rate_stats``: of the warp-rate output).
    experiments
        The full fit's experiments per group name, one ``(u, y)`` per pair.
    models
        The full fit's models per group name.
    """

    pairs: list[tuple[Motion, Motion]]
    known: list[tuple[Motion, LocalMotion]]
    adult_stats: ChannelStats
    child_stats: ChannelStats
    rate_stats: ChannelStats
    experiments: dict[str, list[tuple[np.ndarray, np.ndarray]]]
    models: dict[str, ChannelModel]
    _moments: dict[str, list[SignalMoments | None]] = field(default_factory=dict)
    _ratios: dict[tuple[int, int], float] = field(default_factory=dict)

    @classmethod
    def of(
        cls,
        translator,
        pairs: Sequence[tuple[Motion, Motion]],
        locals_: Sequence[tuple[LocalMotion, LocalMotion]],
    ) -> FullFit:
        """What a fitted ``translator`` (input time base) keeps of its fit on ``pairs``, whose
        local coordinates are ``locals_`` (one (adult, child) per pair)."""
        t = translator
        known = [
            (motion, local)
            for pair, local_pair in zip(pairs, locals_)
            for motion, local in zip(pair, local_pair)
        ]
        models = {m.name: m for m in t.models_}
        return cls(
            list(pairs),
            known,
            t.adult_stats_,
            t.child_stats_,
            t.rate_stats_,
            dict(t.experiments_),
            models,
        )

    def timing_ratio(self, adult: LocalMotion, child: LocalMotion) -> float:
        """:func:`~explorer.motion.cycles.timing_ratio` of a pair's local coordinates, computed
        once for the full fit's (kept alive by :attr:`known`, so their ids stay theirs)."""
        key = (id(adult), id(child))
        if key not in self._ratios:
            ratio = timing_ratio(adult, child)
            if not {id(local) for _, local in self.known} >= set(key):
                return ratio
            self._ratios[key] = ratio
        return self._ratios[key]

    def with_dynamics(
        self, jobs: list[GroupJob], pairs: Sequence[tuple[Motion, Motion]], data, settings
    ) -> list[GroupJob]:
        """``jobs`` of a fit on ``pairs`` (its
        :class:`~explorer.style.training.TrainingData` ``data``, its
        :class:`~explorer.style.identify.IdentifySettings`), each with its ``system`` where the
        full fit has a model of the group with the same columns: that model's A and C, and B
        and D of these experiments. No principal bases, no repetition."""
        # by both motions: pairs may share an adult (two children imitating one clip)
        index = {(id(a), id(c)): i for i, (a, c) in enumerate(self.pairs)}
        places = [index.get((id(a), id(c))) for a, c in pairs]
        if int(settings.repeat) != 1 or all(place is None for place in places):
            return jobs
        u_map = _affine(self.adult_stats, data.adult_stats)
        y_map = _affine(
            _joined(self.child_stats, self.rate_stats), _joined(data.child_stats, data.rate_stats)
        )
        return [self._job_with_system(job, places, u_map, y_map, settings) for job in jobs]

    def _job_with_system(self, job: GroupJob, places, u_map, y_map, settings) -> GroupJob:
        """``job`` with the full fit's A and C of its group, C in this fit's output coordinates
        (``y_map``: :func:`_affine`), and B and D from the moments of its experiments: the full
        fit's pairs (``places``: their indices, None for another pair) summed and mapped by
        ``u_map`` and ``y_map``, the other pairs' own moments added."""
        model = self.models.get(job.name)
        if (
            not job.experiments
            or job.in_basis is not None
            or model is None
            or model.system is None
            or not np.array_equal(model.inputs, job.inputs)
            or not np.array_equal(model.outputs, job.outputs)
        ):
            return job
        A = model.system.A
        C = y_map[0][job.outputs][:, None] * model.system.C
        if job.name not in self._moments:
            self._moments[job.name] = _each_moments(A, self.experiments[job.name])
        # the full fit's pairs, in its coordinates (summed, then mapped once), and the other
        # pairs, in this fit's
        kept = [self._moments[job.name][place] for place in places if place is not None]
        own = [experiment for place, experiment in zip(places, job.experiments) if place is None]
        if kept[0] is None:  # A (nearly) defective: the regressors
            B, D = equilibrium_bd(A, C, job.experiments, settings.feedthrough, settings.ridge)
        else:
            moments = [SignalMoments.total(kept).mapped(*_experiment_map(job, u_map, y_map))]
            if own:
                moments.append(SignalMoments.of(A, own, like=kept[0]))
            total = SignalMoments.total(moments)
            B, D = equilibrium_bd_from_moments(C, total, settings.feedthrough, settings.ridge)
        return replace(job, system=StateSpace(A, B, C, D, dt=model.system.dt))


def _each_moments(
    A: np.ndarray, experiments: list[tuple[np.ndarray, np.ndarray]]
) -> list[SignalMoments | None]:
    """:meth:`SignalMoments.of` each experiment for A (one eigenbasis), all None when A has none."""
    first = SignalMoments.of(A, experiments[:1])
    if first is None:
        return [None] * len(experiments)
    return [first] + [SignalMoments.of(A, [experiment], like=first) for experiment in experiments[1:]]


def _joined(channels: ChannelStats, rate: ChannelStats) -> ChannelStats:
    """The child's channel statistics with the warp rate's appended (the outputs' columns)."""
    return ChannelStats(
        np.concatenate([channels.mean, rate.mean]),
        np.concatenate([channels.std, rate.std]),
        np.concatenate([channels.constant, rate.constant]),
    )


def _affine(full: ChannelStats, sub: ChannelStats) -> tuple[np.ndarray, np.ndarray]:
    """``(a, b)`` with ``sub.normalize(x) = a * full.normalize(x) + b`` for every channel."""
    return full.std / sub.std, (full.mean - sub.mean) / sub.std


def _experiment_map(job: GroupJob, u_map, y_map) -> tuple[np.ndarray, np.ndarray]:
    """``(W, b)`` taking a frame ``z = [u, y]`` of the job's experiments in the full fit's
    coordinates to the left-out fit's: inputs and outputs renormalized, and a residual output
    ``y - u`` (``job.passthrough``) keeping its input's part ``(a_y - a_u) u``."""
    (a_u, b_u), (a_y, b_y) = u_map, y_map
    m, p = job.inputs.size, job.outputs.size
    W = np.zeros((m + p, m + p))
    W[np.arange(m), np.arange(m)] = a_u[job.inputs]
    W[m + np.arange(p), m + np.arange(p)] = a_y[job.outputs]
    b = np.concatenate([b_u[job.inputs], b_y[job.outputs]])
    if job.passthrough is not None:
        position = {c: i for i, c in enumerate(job.inputs.tolist())}
        for o, source in enumerate(job.passthrough.tolist()):
            if source >= 0:
                W[m + o, position[source]] = a_y[job.outputs[o]] - a_u[source]
                b[m + o] -= b_u[source]
    return W, b
