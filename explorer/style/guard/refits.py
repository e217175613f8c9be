"""What the guard's left-out fits reuse of the full fit: no new pass over the training data.

Each left-out fit (:mod:`explorer.style.guard.validation`) identifies every joint again on
all pairs but one, normalized by those pairs' pooled statistics. Its Hankel Gram matrix is
the sum of the kept pairs' ones, and a pair's experiment in the left-out fit's coordinates
is an affine map of the same experiment in the full fit's: the channels are renormalized
(``u' = a u + b`` per channel) and the residual outputs ``y - u`` follow. So
:class:`FullFit` computes each pair's window moments once, from the full fit's experiments,
maps them into every left-out fit's coordinates and gives each job its ``gram``
(:mod:`explorer.sysid.moments`); the identification then factors it without reading the
data (docs/notes/identification.md). A pair that is not one of the full fit's (the first
half of a pair, in the half-split validation) is summed from its own experiment. The local
coordinates and timing ratios of the full fit's pairs are kept too.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from explorer.errors import IdentificationError
from explorer.motion.cycles import timing_ratio
from explorer.motion.local import ChannelStats, LocalMotion
from explorer.motion.motion import Motion
from explorer.style.training import GroupJob
from explorer.sysid.moments import WindowMoments, summed_gram
from explorer.sysid.order_rule import choose_block_rows

__all__ = ["FullFit"]


@dataclass(eq=False)
class FullFit:
    """What a fitted translator's left-out fits reuse of its fit.

    Attributes
    ----------
    adults
        The full fit's training adults, in the order of its pairs (matched by identity).
    known
        ``(motion, local coordinates)`` of every training adult and child
        (:func:`~explorer.style.training.training_data`'s ``known``).
    adult_stats, child_stats, rate_stats
        The full fit's normalization (``rate_stats``: of the warp-rate output).
    experiments
        The full fit's experiments per group name, one ``(u, y)`` per pair.
    inputs
        The full fit's input columns per group name.
    """

    adults: list[Motion]
    known: list[tuple[Motion, LocalMotion]]
    adult_stats: ChannelStats
    child_stats: ChannelStats
    rate_stats: ChannelStats
    experiments: dict[str, list[tuple[np.ndarray, np.ndarray]]]
    inputs: dict[str, np.ndarray]
    _moments: dict[tuple[str, int, int], WindowMoments] = field(default_factory=dict)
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
        inputs = {m.name: m.inputs for m in t.models_}
        return cls(
            [a for a, _ in pairs],
            known,
            t.adult_stats_,
            t.child_stats_,
            t.rate_stats_,
            dict(t.experiments_),
            inputs,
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

    def with_grams(self, jobs: list[GroupJob], adults: list[Motion], data, settings) -> list[GroupJob]:
        """``jobs`` of a fit on the pairs of ``adults`` (its
        :class:`~explorer.style.training.TrainingData` ``data``, its
        :class:`~explorer.style.identify.IdentifySettings`), each with its ``gram`` where the
        full fit's moments give it: the same input columns, no principal bases, no repetition."""
        index = {id(a): i for i, a in enumerate(self.adults)}
        places = [index.get(id(a)) for a in adults]
        if int(settings.repeat) != 1 or all(place is None for place in places):
            return jobs
        u_map = _affine(self.adult_stats, data.adult_stats)
        y_map = _affine(
            _joined(self.child_stats, self.rate_stats), _joined(data.child_stats, data.rate_stats)
        )
        out = []
        for job in jobs:
            known = self.inputs.get(job.name)
            if (
                not job.experiments
                or job.in_basis is not None
                or known is None
                or not np.array_equal(known, job.inputs)
                or job.name not in self.experiments
            ):
                out.append(job)
                continue
            out.append(self._job_with_gram(job, places, u_map, y_map, settings))
        return out

    def _job_with_gram(self, job: GroupJob, places, u_map, y_map, settings) -> GroupJob:
        """``job`` with its Gram matrix at the block rows its fit will choose: the full fit's
        pairs (``places``: their indices, None for another pair) summed and mapped by
        ``u_map`` and ``y_map`` (:func:`_affine`), the other pairs' own moments added."""
        lengths = [u.shape[0] for u, _ in job.experiments]
        m, p = job.experiments[0][0].shape[1], job.experiments[0][1].shape[1]
        try:
            k = choose_block_rows(
                lengths, m, p, block_rows=settings.block_rows, max_order=settings.order,
                order_cap=settings.max_order,
            )  # fmt: skip
        except IdentificationError:
            return job  # the fit raises it
        kept = []  # the full fit's pairs, in its coordinates: summed, then mapped once
        moments = []  # the other pairs, in this fit's
        for place, (u, y) in zip(places, job.experiments):
            if place is None:
                moments.append(WindowMoments.of(u, y, k))
                continue
            key = (job.name, place, k)
            if key not in self._moments:
                self._moments[key] = WindowMoments.of(*self.experiments[job.name][place], k)
            kept.append(self._moments[key])
        if kept:
            moments.append(WindowMoments.total(kept).mapped(*_experiment_map(job, u_map, y_map)))
        return replace(job, gram=summed_gram(moments))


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
