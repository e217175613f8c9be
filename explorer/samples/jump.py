"""A procedural two-foot forward jump, as BVH channels of the CMU/Xia skeleton.

Seven phases (stand, crouch, push-off, flight, landing, recovery, stand) on a phase variable
``phi`` from 0 to 7; every joint angle is a C1 function of ``phi``
(:mod:`explorer.samples.keyposes`), set as global sagittal pitches. In stance the toes stay
put and the root follows from the legs; in flight it follows a ballistic parabola.

Design notes: docs/notes/bodies_and_samples.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter1d

from explorer.errors import ExplorerError
from explorer.formats.bvh import BvhData
from explorer.motion.kinematics import channel_slices
from explorer.motion.rotations import axis_rotation, matrix_to_euler
from explorer.samples.body import BodyProportions, build_skeleton
from explorer.samples.dynamics import shifted
from explorer.samples.keyposes import (
    GRAVITY,
    JumpStyle,
    LegGeometry,
    evaluate_curves,
    plan_curves,
)

__all__ = [
    "PHASE_NAMES",
    "JumpTiming",
    "ADULT_TIMING",
    "CHILD_TIMING",
    "ADULT2_TIMING",
    "ADULT_STYLE",
    "CHILD_STYLE",
    "ADULT2_STYLE",
    "phase_of_frames",
    "jump_motion",
]

PHASE_NAMES = ("stand", "anticipation", "push_off", "flight", "landing", "recovery", "stand_end")

_FLIGHT = 3  # index of the flight phase
ARM_CHANNELS = ("arm", "elbow")


@dataclass(frozen=True)
class JumpTiming:
    """Durations of the seven phases, in seconds.

    Each is rounded to a whole number of frames (at least one) by
    :meth:`frame_counts`, so the phase boundaries fall on frames.
    """

    stand: float = 0.25
    anticipation: float = 0.45
    push_off: float = 0.2
    flight: float = 0.5
    landing: float = 0.25
    recovery: float = 0.45
    stand_end: float = 0.25

    def durations(self) -> tuple[float, ...]:
        """The seven durations in phase order, seconds."""
        return tuple(float(getattr(self, name)) for name in PHASE_NAMES)

    def frame_counts(self, fps: float) -> np.ndarray:
        """Frames per phase at ``fps``, shape (7,), each at least 1."""
        durations = np.array(self.durations())
        if not np.all(np.isfinite(durations)) or np.any(durations <= 0):
            raise ExplorerError(f"phase durations must be positive seconds, got {self.durations()}")
        return np.maximum(np.rint(durations * fps).astype(np.int64), 1)

    def boundaries(self, fps: float) -> np.ndarray:
        """Frame index where each phase starts, plus the last frame, shape (8,).

        The motion has ``boundaries[-1] + 1`` frames; phase ``k`` runs from frame
        ``boundaries[k]`` to ``boundaries[k + 1]``.
        """
        return np.concatenate([[0], np.cumsum(self.frame_counts(fps))])


ADULT_TIMING = JumpTiming()
#: Longer anticipation and recovery, shorter flight. The flight, 0.4 s, is the adult's
#: 0.5 s scaled by the square root of the leg-length ratio (dynamic similarity, as in
#: Dong et al. 2017); push-off and landing keep the adult's ratio to the flight (0.4 and
#: 0.5). The leg rates at take-off and touch-down are imposed by the ballistic flight
#: (:func:`explorer.samples.keyposes.plan_curves`) and set the shape of the push-off and
#: landing curves; the anticipation and recovery end at rest and may be of any length.
#: Measured with the shared-warp alignment: with the earlier 0.25 s push-off the child's
#: crouch flattened out earlier in phase than the adult's and the recovered warp lagged
#: the phase correspondence by 2-3 frames around the crouch (97 % matched); with 0.16 s,
#: 100 %.
CHILD_TIMING = JumpTiming(
    stand=0.25, anticipation=0.85, push_off=0.16, flight=0.4, landing=0.2, recovery=0.55, stand_end=0.25
)
#: The adult's second take: the same performer jumping higher (flight 0.55 s against 0.5 s,
#: the apex 21 % higher) after a longer anticipation, with a shorter push-off and landing
#: and a longer recovery; every phase within -20 % to +22 % of the first take's, the whole
#: jump 6 % longer. (Bandai's two walk takes of one performer differ by 12 % in step period.)
ADULT2_TIMING = JumpTiming(
    stand=0.3, anticipation=0.55, push_off=0.18, flight=0.55, landing=0.22, recovery=0.5, stand_end=0.2
)
ADULT_STYLE = JumpStyle()
#: The adult's key poses, amplified: a deeper crouch (gain 1.15), a much deeper landing
#: crouch (1.4) and a larger arm swing (1.15), with the arms held a little further from
#: the body. The gains change slowly (see :class:`JumpStyle`), so at equal phase the
#: child's legs and trunk are the adult's with a per-channel, smoothly varying amplitude
#: and their only difference in time is the true warp. (Child key values of their own at
#: some knots, e.g. a smaller tuck in flight or an arm held forward in the landing, changed
#: the shape of the curves within a phase, and pose-based alignment then disagreed with
#: the phase correspondence by 2-3 frames.)
#:
#: The arms swing ``arm_shift`` = 87 ms ahead of the legs, which no static map can express:
#: the median, over the real same-action child pairs, of the child's arm lag minus its leg
#: lag against statistics mapping after the evaluation's time warp
#: (``benchmarks/child_dynamics.py``: Bandai walk -87 ms, walk-left -88, walk-right -49,
#: walk take 2 -132, the Xia jump fitted on itself +24; the Xia walk and the Bandai wave hit
#: the +-250 ms search bound on the legs and are left out). The arms are not filtered:
#: a second-order filter removes a median 15 % of statistics mapping's residual on the real
#: children's arms (0 % on three of the four Bandai walks), and 0 % on the Xia jump's legs
#: and hips, so the landing does not bounce. The hip height's 48 %
#: median (2-3 Hz, damping 0.2-0.5 on the Bandai walks) is a gait's step rhythm; planted
#: into the landing (3 Hz, 0.2) it moved the landing's lowest hip 4 frames off the phase
#: correspondence and left the hip's 1.5-8 Hz bounce over statistics mapping's as it was
#: (1.15 against 1.16 without).
CHILD_STYLE = JumpStyle(
    crouch_gain=1.15, landing_gain=1.4, arm_gain=1.15, arm_down=76.0, noise_deg=0.6, seed=2,
    arm_shift=-0.087,
)  # fmt: skip
#: The adult's second take: the first take's key poses with the crouch 6 % deeper, the
#: landing crouch 5 % shallower and the arm swing 5 % larger (Bandai's two walk takes of
#: one performer differ by 2 % and 13 % in hip height range), and its own noise.
ADULT2_STYLE = JumpStyle(crouch_gain=1.06, landing_gain=0.95, arm_gain=1.05, seed=3)


def phase_of_frames(boundaries: np.ndarray, n_frames: int | None = None) -> np.ndarray:
    """The phase variable of every frame, shape (T,), from the phase boundaries.

    Parameters
    ----------
    boundaries
        Start frame of each phase plus the last frame, shape (P + 1,), increasing.
    n_frames
        Number of frames; ``boundaries[-1] + 1`` by default.

    Examples
    --------
    >>> phase_of_frames(np.array([0, 2, 6]))
    array([0.  , 0.5 , 1.  , 1.25, 1.5 , 1.75, 2.  ])
    """
    bounds = np.asarray(boundaries, dtype=float)
    count = int(bounds[-1]) + 1 if n_frames is None else n_frames
    return np.interp(np.arange(count, dtype=float), bounds, np.arange(len(bounds), dtype=float))


def _smooth_noise(rng: np.random.Generator, n_frames: int, fps: float, size: float) -> np.ndarray:
    """Low-pass (about 0.1 s) Gaussian noise of standard deviation ``size``, shape (T,)."""
    if size <= 0:
        return np.zeros(n_frames)
    raw = gaussian_filter1d(rng.standard_normal(n_frames + 64), sigma=0.1 * fps, mode="wrap")[32:-32]
    return size * raw / max(float(raw.std()), 1e-12)


def _with_dynamics(curves: dict[str, np.ndarray], style: JumpStyle, fps: float) -> dict:
    """The curves with the arm swing and elbow moved ``style.arm_shift`` seconds
    (:func:`explorer.samples.dynamics.shifted`)."""
    if style.arm_shift == 0:
        return curves
    return {**curves, **{key: shifted(curves[key], fps, style.arm_shift) for key in ARM_CHANNELS}}


def _arm_rotation(swing: np.ndarray, down: float, sign: float) -> np.ndarray:
    """Local shoulder rotations: lower the T-pose arm by ``down``, swing it by ``swing``."""
    lower = axis_rotation(2, np.deg2rad(-sign * down))
    return axis_rotation(0, np.deg2rad(swing)) @ lower


def jump_motion(
    body: BodyProportions,
    timing: JumpTiming,
    style: JumpStyle,
    fps: float = 60.0,
    name: str = "",
) -> BvhData:
    """A two-foot forward jump of ``body`` with the given timing and style.

    Parameters
    ----------
    body
        Segment lengths (cm); the skeleton is :func:`build_skeleton` of it.
    timing
        Phase durations; rounded to whole frames at ``fps``.
    style
        Key poses and noise.
    fps
        Frame rate.
    name
        Name recorded in the result (the file it will be written to).

    Returns
    -------
    BvhData
        ``timing.boundaries(fps)[-1] + 1`` frames of the 96 channels, Y up, cm,
        facing +Z; the toes stand on y = 0 at z = 0 before the jump and
        further forward after it.

    Examples
    --------
    >>> from explorer.samples.body import ADULT_BODY
    >>> data = jump_motion(ADULT_BODY, ADULT_TIMING, ADULT_STYLE)
    >>> data.n_frames, data.skeleton.n_channels
    (142, 96)
    """
    skeleton = build_skeleton(body)
    bounds = timing.boundaries(fps)
    n_frames = int(bounds[-1]) + 1
    times = np.arange(n_frames) / fps
    geometry = LegGeometry(body.hip_drop, body.thigh, body.shank, body.ankle_height, body.foot_length)
    plan = plan_curves(style, geometry, bounds, fps)
    curves = _with_dynamics(evaluate_curves(plan, times), style, fps)
    rng = np.random.default_rng(style.seed)
    noisy = {key: _smooth_noise(rng, n_frames, fps, style.noise_deg) for key in ("bend", "neck")}

    pelvis, thigh, shank, foot = curves["pelvis"], curves["thigh"], curves["shank"], curves["foot"]
    trunk = curves["bend"] + noisy["bend"]
    neck = curves["neck"] + noisy["neck"]
    x_angles = {
        "Hips": pelvis,
        "LowerBack": 0.4 * trunk,
        "Spine": 0.35 * trunk,
        "Spine1": 0.25 * trunk,
        "Neck1": 0.5 * neck,
        "Head": 0.5 * neck,
    }
    for side in ("Left", "Right"):
        x_angles[f"{side}UpLeg"] = thigh - pelvis
        x_angles[f"{side}Leg"] = shank - thigh
        x_angles[f"{side}Foot"] = foot - shank
        x_angles[f"{side}ToeBase"] = -foot  # the toes stay level: flat on the ground in stance

    values = np.zeros((n_frames, skeleton.n_channels))
    cols = channel_slices(skeleton)
    for joint, angle in x_angles.items():
        values[:, cols[skeleton.index(joint)].stop - 1] = angle  # the Xrotation channel
    for side, sign in (("Left", 1.0), ("Right", -1.0)):
        swing = curves["arm"] + _smooth_noise(rng, n_frames, fps, style.noise_deg)
        elbow = curves["elbow"] + _smooth_noise(rng, n_frames, fps, style.noise_deg)
        arm = cols[skeleton.index(f"{side}Arm")]
        values[:, arm] = matrix_to_euler(_arm_rotation(swing, style.arm_down, sign), "ZYX")
        # elbow flexion turns the forearm towards the front: about Y, sign by side
        values[:, cols[skeleton.index(f"{side}ForeArm")].start + 1] = -sign * elbow

    # root: toes planted in stance, ballistic flight in between
    toe_y, toe_z = geometry.toe(pelvis, thigh, shank, foot)
    t0, t1 = int(bounds[_FLIGHT]), int(bounds[_FLIGHT + 1])
    vy, vz = plan.takeoff_velocity
    tau = times[t0 : t1 + 1] - times[t0]
    root_y = -toe_y
    root_z = -toe_z
    root_y[t0 : t1 + 1] = root_y[t0] + vy * tau - 0.5 * GRAVITY * tau**2
    root_z[t0 : t1 + 1] = root_z[t0] + vz * tau
    # after touch-down the toes stay where they landed
    root_z[t1 + 1 :] += root_z[t1] + toe_z[t1]
    values[:, 1] = root_y
    values[:, 2] = root_z
    return BvhData(skeleton, values, 1.0 / fps, name=name)
