"""The clean-up's knee keeps the leg's own bend plane (explorer.ik.two_bone.knee_bend)."""

from __future__ import annotations

import numpy as np

from explorer.ik.two_bone import knee_bend, place_leg, two_bone_ik
from explorer.motion.contacts import legs
from explorer.samples.body import ADULT_BODY
from explorer.samples.walk import walk_motion


def _nearly_straight_leg(frames: int = 1):
    """A leg hanging down (-y) from the origin, its knee 1 cm forward (+z) of the hip-ankle line,
    thigh and shin 0.45 m each, and a pinned ankle 4 cm forward of and 1 cm above the given one
    (within reach)."""
    half = np.sqrt(0.45**2 - 0.01**2)
    hip = np.zeros((frames, 3))
    ankle = np.tile([0.0, -2 * half, 0.0], (frames, 1))
    knee = np.tile([0.0, -half, 0.01], (frames, 1))
    target = ankle + np.array([0.0, 0.01, 0.04])
    return hip, knee, ankle, target


def test_a_nearly_straight_knee_keeps_bending_forward_toward_a_pin_ahead_of_its_ankle():
    hip, knee, ankle, target = _nearly_straight_leg()
    bend = knee_bend(hip, knee, ankle)
    np.testing.assert_allclose(bend[0], [0.0, 0.0, 0.01], atol=1e-12)  # off its own axis, forward
    axis = target[0] / np.linalg.norm(target[0])
    forward = np.cross(np.cross(axis, [0.0, 0.0, 1.0]), axis)  # +z made perpendicular to the new axis
    off = lambda k: (k[0] - (k[0] @ axis) * axis) @ forward  # noqa: E731 - the knee's bend, forward
    solved, ankle_at = two_bone_ik(hip, target, hip + bend, 0.45, 0.45)
    np.testing.assert_allclose(ankle_at, target, atol=1e-12)
    assert off(solved) > 0.05  # bent forward, as the given leg (0.065 off the new axis)
    # measured from the solved axis instead, the same knee lies behind it: the plane flips
    flipped, _ = two_bone_ik(hip, target, knee, 0.45, 0.45)
    assert off(flipped) < -0.05


def test_the_bend_plane_is_smoothed_as_vectors():
    hip, knee, ankle, _ = _nearly_straight_leg(41)
    knee[20] = [0.10, -0.43, 0.0]  # one frame bent sideways, far more than the others forward
    bend = knee_bend(hip, knee, ankle, fps=1.0, seconds=3.0)
    assert bend[20, 0] > 0.0 and bend[20, 2] > 0.0  # both planes in the mix, weighted by the bend
    assert bend[20, 0] > bend[20, 2]  # as vectors: the 10 cm bend outweighs the 1 cm ones
    np.testing.assert_allclose(bend[:5], knee_bend(hip, knee, ankle)[:5], atol=1e-6)  # far away: as given


def test_the_clean_up_places_a_nearly_straight_knee_in_its_own_plane():
    """place_leg, as the clean-up calls it: the leg of :func:`_nearly_straight_leg` put on a
    body, the knee solved toward the pin ahead of its ankle stays bent forward."""
    motion = walk_motion(ADULT_BODY, cycles=1, fps=30.0)[0]
    leg = legs(motion.skeleton)[1]
    hip_at = motion.positions[:1, leg.hip]
    hip, knee, ankle, target = (part + hip_at for part in _nearly_straight_leg())
    pos = motion.positions[:1].copy()
    below = list(motion.skeleton.subtree(leg.ankle))
    pos[:, below] += (ankle - pos[:, leg.ankle])[:, None, :]
    pos[:, leg.knee] = knee
    lengths = (np.full((1, 1), 0.45), np.full((1, 1), 0.45))
    place_leg(pos, motion.skeleton, leg, target, None, lengths, pos[:, leg.toe], np.zeros(1), [0, 2])
    np.testing.assert_allclose(pos[:, leg.ankle], target, atol=1e-9)
    axis = (target - hip)[0] / np.linalg.norm((target - hip)[0])
    forward = np.cross(np.cross(axis, [0.0, 0.0, 1.0]), axis)
    offset = pos[0, leg.knee] - hip[0]
    assert (offset - (offset @ axis) * axis) @ forward > 0.05
