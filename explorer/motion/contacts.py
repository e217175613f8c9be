"""Foot contacts and foot skate.

A foot joint (ankle or toe) is in contact with the ground on a frame when it is
near its lowest level in the clip and hardly moves horizontally. The foot clean-up takes
contacts as weights (:func:`contact_weights`) that fall to 0 at the limits instead of
switching there, so that a difference in the last bits of a motion (computed in another
process) changes the cleaned feet by as little. Foot skate is the
horizontal travel of the foot joints during contact, as a speed relative to the
standing height (heights per second): 0 for feet that stay planted.

Legs are found from the skeleton: below each hip of :meth:`Skeleton.hip_pair` the
chain of joints down to the leaf; its last four distinct joints are hip, knee,
ankle and toe (Xia/CMU ``LeftUpLeg, LeftLeg, LeftFoot, LeftToeBase``; Bandai
``UpperLeg_L, LowerLeg_L, Foot_L, Toes_L``; Kinect ``HipLeft, KneeLeft, AnkleLeft,
FootLeft``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import grey_closing, grey_opening, uniform_filter1d

from explorer.errors import SkeletonMismatchError
from explorer.motion.local import detect_up_axis
from explorer.motion.motion import Motion
from explorer.motion.skeleton import Skeleton

__all__ = [
    "Leg",
    "legs",
    "FootContacts",
    "detect_contacts",
    "contact_weights",
    "soft_below",
    "foot_skate",
    "foot_heights",
    "CONTACT_HEIGHT",
    "CONTACT_SPEED",
    "SKATE_SPEED",
    "CONTACT_SOFTNESS",
]

CONTACT_HEIGHT = 0.04
"""A foot joint within this fraction of the standing height above its lowest level may be in contact."""
CONTACT_SPEED = 0.3
"""... and moves horizontally slower than this many heights per second."""
SKATE_SPEED = 1.0
"""For measuring skate: a low foot joint slower than this (heights per second) counts as
planted, so that a sliding foot is measured instead of being taken for a swing."""
CONTACT_SOFTNESS = 0.25
""":func:`contact_weights` falls from 1 at each limit to 0 at this fraction beyond it."""


@dataclass(frozen=True)
class Leg:
    """Joint indices of one leg: hip, knee, ankle, toe."""

    side: str
    hip: int
    knee: int
    ankle: int
    toe: int


def legs(skeleton: Skeleton) -> tuple[Leg, Leg]:
    """The left and right legs of a skeleton.

    Raises
    ------
    SkeletonMismatchError
        When the legs cannot be told from the joint names or have fewer than four joints.
    """
    out = []
    for side, start in zip(("left", "right"), skeleton.hip_pair()):
        chain = [start]
        while skeleton.children(chain[-1]):
            kids = skeleton.children(chain[-1])
            chain.append(kids[0])
        chain = [j for k, j in enumerate(chain) if k == 0 or np.linalg.norm(skeleton.offsets[j]) > 1e-9]
        if len(chain) < 4:
            raise SkeletonMismatchError(
                f"the {side} leg below {skeleton.names[start]!r} has {len(chain)} joints; "
                "foot contacts need hip, knee, ankle and toe"
            )
        hip, knee, ankle, toe = chain[-4:]
        out.append(Leg(side, hip, knee, ankle, toe))
    return out[0], out[1]


@dataclass(frozen=True, eq=False)
class FootContacts:
    """Contact frames of the foot joints of one motion.

    Attributes
    ----------
    joints
        Foot joint indices (left ankle, left toe, right ankle, right toe), shape (4,).
    mask
        Contact of each foot joint on each frame, shape (T, 4) bool.
    weight
        How much each contact counts, in [0, 1], positive exactly where ``mask`` is set
        (:func:`contact_weights`); None: 1 wherever ``mask`` is set.
    """

    joints: np.ndarray
    mask: np.ndarray
    weight: np.ndarray | None = None

    @property
    def weights(self) -> np.ndarray:
        """:attr:`weight`, or ``mask`` as 0/1 where there is none, shape (T, 4) float."""
        return self.mask.astype(float) if self.weight is None else self.weight

    def leg(self, k: int) -> np.ndarray:
        """Contact of leg ``k`` (0 left, 1 right) on each frame: ankle or toe down, shape (T,)."""
        return self.mask[:, 2 * k] | self.mask[:, 2 * k + 1]

    def resampled(self, frames: np.ndarray) -> FootContacts:
        """The contacts on other frames: ``frames`` gives, for each new frame, its
        (fractional) frame in this motion; the nearest frame's contact is taken, and the
        weights are interpolated linearly (so that they change little with ``frames``)."""
        frames = np.clip(np.asarray(frames, float), 0, self.mask.shape[0] - 1)
        index = np.rint(frames).astype(np.intp)
        if self.weight is None:
            return FootContacts(self.joints, self.mask[index])
        low = np.floor(frames).astype(np.intp)
        high = np.minimum(low + 1, self.mask.shape[0] - 1)
        frac = (frames - low)[:, None]
        weight = (1.0 - frac) * self.weight[low] + frac * self.weight[high]
        return FootContacts(self.joints, weight > 0, weight)


def _horizontal(up: int) -> list[int]:
    return [a for a in range(3) if a != up]


def _foot_joints(skeleton: Skeleton) -> np.ndarray:
    left, right = legs(skeleton)
    return np.array([left.ankle, left.toe, right.ankle, right.toe], dtype=np.intp)


def _low_and_speed(motion: Motion, joints: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Height above each joint's lowest level and horizontal speed (heights per second)."""
    up = detect_up_axis(motion)
    height = motion.height
    pos = motion.positions[:, joints]
    level = pos[..., up]
    floor = np.percentile(level, 2, axis=0)
    above = (level - floor) / height
    flat = pos[..., _horizontal(up)]
    if motion.n_frames > 1:
        speed = np.linalg.norm(np.gradient(flat, axis=0), axis=-1) * motion.fps / height
        width = max(1, int(round(0.03 * motion.fps)))
        speed = uniform_filter1d(speed, width, axis=0, mode="nearest")
    else:
        speed = np.zeros(above.shape)
    return above, speed, height


def foot_heights(motion: Motion) -> np.ndarray:
    """Height of each foot joint (left ankle, left toe, right ankle, right toe) above its
    lowest level (2nd percentile over the clip), over the standing height, shape (T, 4)."""
    above, _, _ = _low_and_speed(motion, _foot_joints(motion.skeleton))
    return above


def soft_below(value: np.ndarray, limit: float, softness: float) -> np.ndarray:
    """1 below ``limit``, falling linearly to 0 at ``(1 + softness) x limit`` (0 softness: a step)."""
    if softness <= 0:
        return (value < limit).astype(float)
    return np.clip((1.0 + softness - value / limit) / softness, 0.0, 1.0)


def contact_weights(
    motion: Motion,
    height: float = CONTACT_HEIGHT,
    speed: float = CONTACT_SPEED,
    min_frames: int | None = None,
    softness: float = CONTACT_SOFTNESS,
) -> FootContacts:
    """Contacts as weights: the product of how far each foot joint is below the height limit
    and below the speed limit, each 1 below its limit and falling linearly to 0 at ``1 +
    softness`` times it (:func:`soft_below`).

    The weights are 1 wherever :func:`detect_contacts` with the same limits finds a contact
    (so the clean-up pins all of what the skate measure counts as planted), and they change
    by little when the motion does: a motion that differs in its last bits (say, computed
    with another BLAS thread count) gets nearly the same weights, where a threshold could
    have added or removed a contact. Gaps and blips shorter
    than ``min_frames`` (default: 0.05 s) are closed and removed by grey-scale closing and
    opening, which equal the binary ones on 0/1 weights.

    Returns
    -------
    FootContacts
        With :attr:`FootContacts.weight` set.
    """
    joints = _foot_joints(motion.skeleton)
    above, fast, _ = _low_and_speed(motion, joints)
    weight = soft_below(above, height, softness) * soft_below(fast, speed, softness)
    n = max(1, int(round(0.05 * motion.fps))) if min_frames is None else int(min_frames)
    if n > 1 and weight.shape[0] > 2 * n:
        size = (n, 1)
        weight = np.maximum(grey_closing(weight, size=size, mode="constant", cval=0.0), weight)
        weight = grey_opening(weight, size=size, mode="constant", cval=0.0)
    return FootContacts(joints, weight > 0, weight)


def detect_contacts(
    motion: Motion,
    height: float = CONTACT_HEIGHT,
    speed: float = CONTACT_SPEED,
    min_frames: int | None = None,
) -> FootContacts:
    """Frames where each foot joint is planted: low (within ``height`` x standing height
    of its lowest level) and slow (horizontal speed below ``speed`` heights per second).

    Gaps and blips shorter than ``min_frames`` (default: 0.05 s) are closed and removed.

    Returns
    -------
    FootContacts
        Without weights (the mask of :func:`contact_weights` with no softness).

    Examples
    --------
    >>> contacts = detect_contacts(walk)  # doctest: +SKIP
    >>> contacts.leg(0).mean()  # doctest: +SKIP
    0.6
    """
    found = contact_weights(motion, height, speed, min_frames, softness=0.0)
    return FootContacts(found.joints, found.mask)


def foot_skate(motion: Motion, contacts: FootContacts | None = None) -> float:
    """Mean horizontal speed of the foot joints while they are planted, in standing
    heights per second (0 when no joint is ever planted).

    Precisely: over the four foot joints (left/right ankle and toe) and every pair of
    consecutive frames on which the joint is planted in both, the mean of the
    horizontal distance travelled between the two frames, times fps, over the standing
    height (:attr:`Motion.height`). By default a joint is planted on a frame where it is
    within :data:`CONTACT_HEIGHT` x height of its own lowest level (2nd percentile over
    the clip) and its horizontal speed (central difference, averaged over 0.03 s) is below
    :data:`SKATE_SPEED` heights per second; runs of single frames count (no
    ``min_frames`` clean-up), so that short slides are measured. The loose speed limit
    makes a sliding foot count as planted instead of being taken for a swing; it also
    counts the slow ends of a swing near the ground, which is why a real walk scores about
    0.1. :func:`explorer.ik.footik.keep_contacts` pins the contacts this test finds
    (with gaps and blips shorter than 0.05 s closed and dropped, as :func:`detect_contacts`
    does by default).

    Parameters
    ----------
    motion
        Any motion with two legs.
    contacts
        Planted frames; by default those of ``motion`` itself as described above.
    """
    joints = _foot_joints(motion.skeleton)
    if contacts is None:
        contacts = detect_contacts(motion, speed=SKATE_SPEED, min_frames=1)
    up = detect_up_axis(motion)
    flat = motion.positions[:, joints][..., _horizontal(up)]
    if motion.n_frames < 2:
        return 0.0
    step = np.linalg.norm(np.diff(flat, axis=0), axis=-1)  # (T-1, 4)
    planted = contacts.mask[1:] & contacts.mask[:-1]
    if not planted.any():
        return 0.0
    return float(step[planted].sum() / planted.sum() * motion.fps / motion.height)
