"""One translator's models: identification of a group of channels, and re-estimation at
another order.

Functions of :class:`IdentifySettings` (the translator's ``order``, ``block_rows``,
``max_order``, ``feedthrough``, ``repeat``, ``ridge``, ``max_time_constant`` and the
training frame rate): the subspace step (:mod:`explorer.sysid.subspace`) gives A and C,
and B and D are refitted for a start at equilibrium (:mod:`explorer.sysid.equilibrium`),
which is how translation starts.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields
from functools import partial

from explorer.errors import IdentificationError
from explorer.style.channel_model import ChannelModel
from explorer.style.training import GroupJob, Mapper
from explorer.sysid.equilibrium import equilibrium_bd, limit_poles, pole_limit
from explorer.sysid.hankel import tile_experiment
from explorer.sysid.statespace import StateSpace
from explorer.sysid.subspace import SubspaceIdentification

__all__ = [
    "IdentifySettings",
    "identify_group",
    "identify_groups",
    "group_system",
    "group_order",
    "reordered_models",
]


@dataclass(frozen=True)
class IdentifySettings:
    """What the identification of a group reads of the translator's settings (picklable):
    those of the same names (see :class:`~explorer.style.translator.Translator`) and the
    training frame rate ``fps``."""

    order: int | None
    block_rows: int | None
    max_order: int
    feedthrough: bool
    repeat: int
    ridge: float
    max_time_constant: float | None
    fps: float

    @classmethod
    def of(cls, translator, fps: float) -> IdentifySettings:
        """The settings of ``translator`` (anything with these attributes) at frame rate ``fps``."""
        names = [f.name for f in fields(cls) if f.name != "fps"]
        return cls(**{name: getattr(translator, name) for name in names}, fps=fps)


def identify_group(
    settings: IdentifySettings, job: GroupJob
) -> tuple[ChannelModel, SubspaceIdentification | None]:
    """The model of one group, and its identification (None for a constant group)."""
    name, inputs, outputs, experiments = job.name, job.inputs, job.outputs, job.experiments
    if inputs.size == 0:
        return ChannelModel(name, inputs, outputs, None), None
    if job.system is not None:  # known before: nothing to identify
        model = ChannelModel(
            name, inputs, outputs, job.system, job.in_basis, job.out_basis, passthrough=job.passthrough
        )
        return model, None
    try:
        ident = SubspaceIdentification.fit(
            experiments,
            block_rows=settings.block_rows,
            max_order=settings.order,
            order_cap=settings.max_order,
            feedthrough=settings.feedthrough,
            repeat=int(settings.repeat),
            dt=1.0 / settings.fps,
        )
    except IdentificationError as exc:
        raise IdentificationError(f"joint {name}: {exc}") from None
    system = group_system(settings, ident, experiments, group_order(settings, ident))
    model = ChannelModel(
        name, inputs, outputs, system, job.in_basis, job.out_basis, ident.singular_values,
        ident.suggested_order, job.passthrough,
    )  # fmt: skip
    return model, ident


def identify_groups(
    settings: IdentifySettings, jobs: Sequence[GroupJob], mapper: Mapper, progress: bool | None
) -> tuple[tuple[ChannelModel, ...], dict[str, SubspaceIdentification], dict[str, list]]:
    """Every group's model (through ``mapper``, in order), and the identifications and
    experiments of the groups that have one, by name (kept for :func:`reordered_models`).
    Jobs whose system is known (the guard's left-out fits) are not sent through ``mapper``:
    there is nothing to identify, and a worker would only receive their experiments."""
    from tqdm.auto import tqdm

    models, identifications, experiments = [], {}, {}
    identify = partial(identify_group, settings)
    unknown = [job for job in jobs if job.system is None]
    found = iter(mapper(identify, unknown) if unknown else ())
    results = (next(found) if job.system is None else identify(job) for job in jobs)
    disable = None if progress is None else not progress
    for job, (model, ident) in tqdm(
        zip(jobs, results), total=len(jobs), desc="identifying", disable=disable, leave=False
    ):
        if ident is not None:
            identifications[job.name] = ident
            experiments[job.name] = job.experiments
        models.append(model)
    return tuple(models), identifications, experiments


def group_system(
    settings: IdentifySettings, ident: SubspaceIdentification, experiments: list, order: int
) -> StateSpace:
    """A and C from the subspace step; B and D refitted for a start at equilibrium."""
    A, C = ident.state_matrices(order)
    if settings.max_time_constant is not None:
        A = limit_poles(A, pole_limit(settings.max_time_constant, settings.fps))
    if int(settings.repeat) > 1:
        experiments = [tile_experiment(u, y, int(settings.repeat)) for u, y in experiments]
    B, D = equilibrium_bd(A, C, experiments, settings.feedthrough, settings.ridge)
    return StateSpace(A, B, C, D, dt=ident.dt)


def group_order(settings: IdentifySettings, ident: SubspaceIdentification) -> int:
    """The order of a group: ``settings.order``, else the data's suggestion capped at
    ``settings.max_order``."""
    if settings.order is not None:
        return int(settings.order)
    return max(1, min(ident.suggested_order, int(settings.max_order)))


def reordered_models(
    settings: IdentifySettings,
    models: Sequence[ChannelModel],
    identifications: dict[str, SubspaceIdentification],
    experiments: dict[str, list],
) -> tuple[ChannelModel, ...]:
    """``models`` re-estimated with ``settings`` (another order) from the kept
    factorizations (no new alignment, no new QR or SVD); a group without an identification
    keeps its model."""
    out = []
    for model in models:
        ident = identifications.get(model.name)
        if ident is None:
            out.append(model)
            continue
        system = group_system(settings, ident, experiments[model.name], group_order(settings, ident))
        out.append(
            ChannelModel(
                model.name, model.inputs, model.outputs, system, model.input_basis, model.output_basis,
                model.singular_values, model.supported_order, model.passthrough,
            )
        )  # fmt: skip
    return tuple(out)
