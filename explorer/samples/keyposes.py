"""Key poses of the jump and the C1 curves through them.

Every sagittal curve (global pitches of pelvis, thigh, shank, foot; spine bend,
arm swing, elbow flexion, in degrees) has a key value at each knot of
:data:`KNOTS` on the phase axis. Knots become times through the phase
boundaries; the curves are cubic Hermite pieces in time with monotone (PCHIP)
slopes, except at take-off and touch-down, where the leg slopes are chosen so
that the planted legs move the root at the ballistic flight's vertical speed
(:func:`plan_curves`). A style's amplitude gains scale the key values about
the standing pose (:func:`amplitude_gains`), so one performer's curves can be
another's with a slowly changing amplitude. Conventions are those of
:mod:`explorer.samples.jump`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator

from explorer.errors import ExplorerError

__all__ = [
    "GRAVITY",
    "KNOTS",
    "JumpStyle",
    "LegGeometry",
    "CurvePlan",
    "key_values",
    "amplitude_gains",
    "plan_curves",
    "evaluate_curves",
    "hermite",
]

GRAVITY = 981.0  # cm / s^2


@dataclass(frozen=True)
class JumpStyle:
    """How a performer jumps: pose at the key moments, in degrees and cm.

    Attributes
    ----------
    crouch_thigh, crouch_shank, crouch_pelvis, crouch_bend
        Anticipation crouch (end of phase 1): global thigh and shank pitch,
        pelvis forward tilt and extra spine bend.
    landing_thigh, landing_shank, landing_pelvis, landing_bend
        Deepest landing crouch (end of phase 4).
    takeoff_lean
        Forward lean of the legs at take-off.
    takeoff_knee
        Knee flexion left at take-off (the knee still extends just after it).
    heel_raise
        Foot pitch (toes down) at take-off.
    tuck_thigh, tuck_shank
        Leg pitches in mid-flight.
    arm_back
        Arm swing behind the trunk in the crouch (positive: backward).
    arm_up
        Arm swing at take-off (negative: forward and up; -180 is straight up).
    arm_landing
        Arm swing at the deepest landing crouch.
    elbow
        Elbow flexion during the swing.
    arm_down
        Arm angle below the horizontal (90: against the body).
    crouch_gain, landing_gain
        Amplitude of the leg and trunk curves (pelvis, thigh, shank, foot, spine
        bend) about the standing pose: every key value ``v`` becomes
        ``rest + gain * (v - rest)``. The gain is ``crouch_gain`` up to the
        anticipation crouch and ``landing_gain`` from the landing crouch on, and
        changes smoothly (smoothstep) in between, over the push-off, flight and
        landing, so the amplitude change is slow compared with the jump's moves.
        1 leaves the key values as given.
    arm_gain
        Amplitude of the arm swing and elbow curves about their rest values.
    arm_shift
        Seconds the arm swing and elbow curves are moved later (negative: earlier) against
        the legs and trunk (:func:`explorer.samples.dynamics.shifted`).
    noise_deg
        Standard deviation of smooth, seeded noise on the upper-body angles.
    seed
        Seed of that noise.
    """

    crouch_thigh: float = -55.0
    crouch_shank: float = 38.0
    crouch_pelvis: float = 35.0
    crouch_bend: float = 12.0
    landing_thigh: float = -58.0
    landing_shank: float = 38.0
    landing_pelvis: float = 35.0
    landing_bend: float = 12.0
    takeoff_lean: float = 14.0
    takeoff_knee: float = 28.0
    heel_raise: float = 38.0
    tuck_thigh: float = -40.0
    tuck_shank: float = 20.0
    arm_back: float = 55.0
    arm_up: float = -150.0
    arm_landing: float = -50.0
    elbow: float = 20.0
    arm_down: float = 80.0
    crouch_gain: float = 1.0
    landing_gain: float = 1.0
    arm_gain: float = 1.0
    arm_shift: float = 0.0
    noise_deg: float = 0.4
    seed: int = 1


def hermite(t: np.ndarray, knots: np.ndarray, values: np.ndarray, slopes: np.ndarray) -> np.ndarray:
    """Cubic Hermite curve through ``values`` at times ``knots`` with ``slopes`` (per second)."""
    seg = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, len(knots) - 2)
    h = knots[seg + 1] - knots[seg]
    u = np.clip((t - knots[seg]) / h, 0.0, 1.0)
    u2, u3 = u * u, u * u * u
    return (
        (2 * u3 - 3 * u2 + 1) * values[seg] + (u3 - 2 * u2 + u) * h * slopes[seg]
        + (3 * u2 - 2 * u3) * values[seg + 1] + (u3 - u2) * h * slopes[seg + 1]
    )  # fmt: skip


@dataclass(frozen=True)
class LegGeometry:
    """The sagittal leg chain below the root: lengths in cm."""

    drop: float
    thigh: float
    shank: float
    ankle: float
    foot: float

    def toe(
        self, pelvis: np.ndarray, thigh: np.ndarray, shank: np.ndarray, foot: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Toe position relative to the root (y, z) for global pitches in degrees."""
        p, a, b, f = (np.deg2rad(np.asarray(x, float)) for x in (pelvis, thigh, shank, foot))
        y = -self.drop * np.cos(p) - self.thigh * np.cos(a) - self.shank * np.cos(b)
        y = y - self.ankle * np.cos(f) - self.foot * np.sin(f)
        z = -self.drop * np.sin(p) - self.thigh * np.sin(a) - self.shank * np.sin(b)
        z = z - self.ankle * np.sin(f) + self.foot * np.cos(f)
        return y, z

    def toe_velocity(self, angles: list[float], rates: list[float]) -> tuple[float, float]:
        """Velocity (y, z) of the toe relative to the root for pitch rates in deg/s."""
        p, a, b, f = np.deg2rad(np.asarray(angles, float))
        dp, da, db, df = np.deg2rad(np.asarray(rates, float))
        vy = self.drop * np.sin(p) * dp + self.thigh * np.sin(a) * da + self.shank * np.sin(b) * db
        vy += (self.ankle * np.sin(f) - self.foot * np.cos(f)) * df
        vz = -self.drop * np.cos(p) * dp - self.thigh * np.cos(a) * da - self.shank * np.cos(b) * db
        vz -= (self.ankle * np.cos(f) + self.foot * np.sin(f)) * df
        return float(vy), float(vz)


LEG_CHANNELS = ("pelvis", "thigh", "shank", "foot")
# knots on the phase axis: stand, crouch bottom, take-off, legs extended, mid-flight,
# legs reaching for the ground, touch-down, impact absorbed, landing bottom, stand
KNOTS = np.array([0.0, 1.0, 2.0, 3.0, 3.08, 3.5, 3.85, 4.0, 4.4, 5.0, 6.0, 7.0])
TAKEOFF, TOUCHDOWN = 3, 7  # their positions in KNOTS


def key_values(style: JumpStyle) -> dict[str, np.ndarray]:
    """Key values (degrees) of every sagittal curve at the knots ``KNOTS``."""
    st = style
    pel, arm0, elb0 = 4.0, 6.0, 8.0
    lean, knee = st.takeoff_lean, st.takeoff_knee
    # take-off: the leg leans forward (hip ahead of the knee ahead of the ankle), the
    # knee is still extending; it is straight a moment later
    td_thigh, td_shank = -28.0, 2.0  # feet ahead of the hips, knee flexed 30 degrees

    def absorbed(touchdown: float, bottom: float) -> float:
        return touchdown + 0.45 * (bottom - touchdown)

    table = {
        "thigh": [0, 0, st.crouch_thigh, lean - 0.5 * knee, lean + 1.0, st.tuck_thigh, -24.0, td_thigh,
                  absorbed(td_thigh, st.landing_thigh), st.landing_thigh, 0, 0],
        "shank": [0, 0, st.crouch_shank, lean + 0.5 * knee, lean + 3.0, st.tuck_shank, -19.0,
                  td_shank, absorbed(td_shank, st.landing_shank), st.landing_shank, 0, 0],
        "pelvis": [pel, pel, st.crouch_pelvis, lean + 6.0, lean, 12.0, 14.0, 15.0,
                   absorbed(15.0, st.landing_pelvis), st.landing_pelvis, pel, pel],
        "foot": [0, 0, 0, st.heel_raise, st.heel_raise + 6.0, 25.0, 18.0, 15.0, 0, 0, 0, 0],
        "bend": [0, 0, st.crouch_bend, -6.0, -6.0, 2.0, 3.0, 4.0, absorbed(4.0, st.landing_bend),
                 st.landing_bend, 0, 0],
        "arm": [arm0, arm0, st.arm_back, st.arm_up, st.arm_up, st.arm_up + 15.0, 0.7 * st.arm_up,
                0.6 * st.arm_up,
                absorbed(0.6 * st.arm_up, st.arm_landing), st.arm_landing, arm0, arm0],
        "elbow": [elb0, elb0, st.elbow, 0.5 * st.elbow, 0.5 * st.elbow, st.elbow, st.elbow, st.elbow,
                  1.15 * st.elbow, 1.3 * st.elbow, elb0, elb0],
    }  # fmt: skip
    rest = {"thigh": 0.0, "shank": 0.0, "pelvis": pel, "foot": 0.0, "bend": 0.0, "arm": arm0, "elbow": elb0}
    body = amplitude_gains(st.crouch_gain, st.landing_gain)
    out = {}
    for key, vals in table.items():
        gain = np.full(len(KNOTS), st.arm_gain) if key in ("arm", "elbow") else body
        values = np.asarray(vals, float)
        # v + (g - 1)(v - rest): exactly v where g = 1
        out[key] = values + (gain - 1.0) * (values - rest[key])
    return out


def amplitude_gains(crouch_gain: float, landing_gain: float) -> np.ndarray:
    """Gain of the leg and trunk key values at each knot of :data:`KNOTS`, shape (12,).

    ``crouch_gain`` up to the anticipation crouch (phase 2), ``landing_gain`` from the
    landing crouch (phase 5) on, a smoothstep in between: the amplitude changes over
    three phases, slowly compared with the moves it scales.

    Examples
    --------
    >>> amplitude_gains(1.0, 2.0)[[0, 2, 5, 9, 11]].tolist()
    [1.0, 1.0, 1.5, 2.0, 2.0]
    """
    x = np.clip((KNOTS - 2.0) / 3.0, 0.0, 1.0)
    return crouch_gain + (landing_gain - crouch_gain) * x * x * (3.0 - 2.0 * x)


@dataclass(frozen=True)
class CurvePlan:
    """Knot times, key values and slopes of the curves, and the flight they give."""

    times: np.ndarray
    values: dict[str, np.ndarray]
    slopes: dict[str, np.ndarray]
    takeoff_velocity: tuple[float, float]
    touchdown_vy: float


def plan_curves(style: JumpStyle, geometry: LegGeometry, bounds: np.ndarray, fps: float) -> CurvePlan:
    """Choose the leg slopes at take-off and touch-down so that the root velocity is continuous.

    At both knots the leg channels move along their secant towards the next key
    pose (legs extended, impact absorbed), scaled so that the vertical root
    velocity of the planted leg equals that of the ballistic flight. A scale
    above 3 would make the Hermite piece overshoot (a hyperextended knee); the
    preset styles stay below it.

    Parameters
    ----------
    style
        The key poses.
    geometry
        The leg chain that carries the root in stance.
    bounds
        Phase boundaries in frames, shape (8,).
    fps
        Frame rate.

    Returns
    -------
    CurvePlan
        Knot times (s), key values, slopes (deg/s), the root's take-off velocity
        (vertical, forward; cm/s) and its vertical touch-down velocity.

    Raises
    ------
    ExplorerError
        When the key poses do not extend the legs at take-off or do not flex them
        at touch-down, so no scale can give the flight's speed.
    """
    times = np.interp(KNOTS, np.arange(len(bounds)), bounds / fps)
    values = key_values(style)
    slopes = {key: PchipInterpolator(times, vals).derivative()(times) for key, vals in values.items()}
    angles_to = [values[c][TAKEOFF] for c in LEG_CHANNELS]
    angles_td = [values[c][TOUCHDOWN] for c in LEG_CHANNELS]
    y_to = -geometry.toe(*angles_to)[0]
    y_td = -geometry.toe(*angles_td)[0]
    flight = times[TOUCHDOWN] - times[TAKEOFF]
    v0 = (y_td - y_to) / flight + 0.5 * GRAVITY * flight
    v1 = v0 - GRAVITY * flight
    secant_to = [(values[c][TAKEOFF + 1] - values[c][TAKEOFF]) / (times[TAKEOFF + 1] - times[TAKEOFF])
                 for c in LEG_CHANNELS]  # fmt: skip
    secant_td = [(values[c][TOUCHDOWN + 1] - values[c][TOUCHDOWN])
                 / (times[TOUCHDOWN + 1] - times[TOUCHDOWN]) for c in LEG_CHANNELS]  # fmt: skip
    # the root moves opposite to the planted toe: v_root = -v_toe, linear in the scale
    unit_to = geometry.toe_velocity(angles_to, secant_to)
    unit_td = geometry.toe_velocity(angles_td, secant_td)
    if unit_to[0] >= 0 or unit_td[0] <= 0:
        raise ExplorerError("the key poses do not extend the legs at take-off and flex them at touch-down")
    scale_to = v0 / -unit_to[0]
    scale_td = v1 / -unit_td[0]
    for c, s_to, s_td in zip(LEG_CHANNELS, secant_to, secant_td):
        slopes[c][TAKEOFF] = scale_to * s_to
        slopes[c][TOUCHDOWN] = scale_td * s_td
    vz = -scale_to * unit_to[1]
    return CurvePlan(times, values, slopes, (float(v0), float(vz)), float(v1))


def evaluate_curves(plan: CurvePlan, t: np.ndarray) -> dict[str, np.ndarray]:
    """The sagittal curves (degrees) at times ``t`` (seconds)."""
    curves = {key: hermite(t, plan.times, vals, plan.slopes[key]) for key, vals in plan.values.items()}
    # the head stays roughly level: the neck takes back part of the trunk's lean
    curves["neck"] = -0.6 * (curves["pelvis"] + curves["bend"] - plan.values["pelvis"][0])
    return curves
