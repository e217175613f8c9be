"""What one translation gives back: a frozen value, so one fitted model serves any number of callers.

:meth:`Translator.translate <explorer.style.translator.Translator.translate>` returns a
:class:`Translation`; nothing is stored on the model by translating, so a model shared by
threads or Dask workers gives each caller its own novelty and contacts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from explorer.motion.motion import Motion

__all__ = ["Translation"]


@dataclass(frozen=True, eq=False)
class Translation:
    """One translated motion and what the translator decided on the way.

    Attributes
    ----------
    motion
        The child-like motion (on the translator's output skeleton, at its frame rate).
    timing
        The timing used: ``"constant"``, ``"learned"``, ``"reference"`` or ``"input"``
        (``"constant"`` where ``"learned"`` was asked for and lost in validation).
    rate
        Child frames per input frame of the constant timing (None for other timings).
    novelty
        How unlike the training inputs the input was, per joint (a
        :class:`~explorer.style.guard.novelty.Novelty`; None without a guard).
    contacts
        The input's foot contacts the clean-up kept (a
        :class:`~explorer.ik.planted.PlantedFeet`, for the BVH writer to keep them
        through the export; None without the clean-up).
    notes
        Warnings of this translation, one line each (also issued as ``UserWarning``).
    """

    motion: Motion
    timing: str
    rate: float | None = None
    novelty: object | None = None
    contacts: object | None = None
    notes: tuple[str, ...] = ()
