"""Write the sample data set: an adult jump, its child-like version and the adult's second take.

Everything is procedural (:mod:`explorer.samples.body`, :mod:`explorer.samples.jump`)
and deterministic, so ``python -m explorer.samples --out data_samples`` rewrites the
committed files byte for byte. Nothing comes from recorded motion capture.

The child differs from its adult as the real children of ``../shared/data`` differ from
theirs, measured by ``benchmarks/child_dynamics.py``: besides its body, amplitudes and
timing (which statistics mapping and the time warp can express) its arms swing 87 ms ahead
of its legs (:data:`explorer.samples.jump.CHILD_STYLE` gives the figures and their sources).
``adult2_jump`` is a second take of the same adult (same body, the jump varied in height,
timing and amplitude): the held-out take that a translator fitted on the first take's pair
translates, as the poster translates Bandai's second walk take with a model of the first.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from explorer.body.kinect import to_kinect_joints
from explorer.errors import ExplorerError
from explorer.formats.atomic import atomic_write
from explorer.formats.bvh import BvhData, write_bvh
from explorer.formats.kinect import kinect_file_name, write_kinect_csv
from explorer.motion.motion import Motion
from explorer.samples.body import ADULT_BODY, CHILD_BODY
from explorer.samples.jump import (
    ADULT2_STYLE,
    ADULT2_TIMING,
    ADULT_STYLE,
    ADULT_TIMING,
    CHILD_STYLE,
    CHILD_TIMING,
    PHASE_NAMES,
    JumpTiming,
    jump_motion,
)

__all__ = [
    "SAMPLE_FPS",
    "KINECT_FPS",
    "KINECT_MOTION",
    "PERFORMERS",
    "TrueWarp",
    "true_warp",
    "kinect_sample",
    "write_kinect_sample",
    "generate_samples",
]

SAMPLE_FPS = 60.0
KINECT_FPS = 30.0
#: Kinder-Gator motion number and name of the sample jumps.
KINECT_MOTION = (1, "Jump as high as you can")
#: Output stem -> (participant id, body, timing, style, UNIX time of the recording in ms).
PERFORMERS = {
    "adult_jump": ("901", ADULT_BODY, ADULT_TIMING, ADULT_STYLE, 1_500_000_000_000),
    "child_jump": ("902", CHILD_BODY, CHILD_TIMING, CHILD_STYLE, 1_500_000_100_000),
    "adult2_jump": ("903", ADULT_BODY, ADULT2_TIMING, ADULT2_STYLE, 1_500_000_200_000),
}


@dataclass(frozen=True)
class TrueWarp:
    """The known time warp from a child performance to an adult one.

    Attributes
    ----------
    child_to_adult
        For each child frame, the adult frame at the same phase (0-based,
        fractional), shape (T_child,).
    child_boundaries, adult_boundaries
        Start frame of each phase plus the last frame, shape (8,).
    """

    child_to_adult: np.ndarray
    child_boundaries: np.ndarray
    adult_boundaries: np.ndarray

    @property
    def rounded(self) -> np.ndarray:
        """The warp rounded half up to whole adult frames, shape (T_child,)."""
        return np.floor(self.child_to_adult + 0.5).astype(np.int64)


def true_warp(child: JumpTiming, adult: JumpTiming, fps: float = SAMPLE_FPS) -> TrueWarp:
    """The warp that maps every child frame to the adult frame at the same phase.

    The phase variable is linear in time within each phase, so the warp is
    piecewise linear between the phase boundaries.

    Raises
    ------
    ExplorerError
        When the warp would advance by more than 2 adult frames per child frame
        somewhere (dynamic time warping with steps 0, 1, 2 could not follow it).

    Examples
    --------
    >>> warp = true_warp(CHILD_TIMING, ADULT_TIMING)
    >>> int(warp.rounded[0]), int(warp.rounded[-1]), int(warp.adult_boundaries[-1])
    (0, 141, 141)
    """
    cb = child.boundaries(fps)
    ab = adult.boundaries(fps)
    rates = np.diff(ab) / np.diff(cb)
    if np.any(rates > 2.0):
        k = int(np.argmax(rates))
        raise ExplorerError(
            f"phase {PHASE_NAMES[k]}: the adult moves {rates[k]:.2f} frames per child frame; "
            "at most 2 is admissible, lengthen the child's phase or shorten the adult's"
        )
    frames = np.interp(np.arange(cb[-1] + 1, dtype=float), cb.astype(float), ab.astype(float))
    return TrueWarp(frames, cb, ab)


def kinect_sample(data: BvhData, seed: int = 0) -> tuple[Motion, np.ndarray]:
    """A BVH jump as a Kinect recording: 20 joints in metres at an irregular ~30 Hz.

    Frame times are 1/30 s apart plus or minus up to 4 ms (seeded); the joint
    positions are interpolated linearly at those times.

    Returns
    -------
    motion : Motion
        Positions (T, 20, 3) on the Kinect skeleton, nominal 30 fps.
    times : numpy.ndarray
        Time of each frame in seconds from the first, shape (T,).
    """
    source = data.to_motion()
    duration = (source.n_frames - 1) / source.fps
    rng = np.random.default_rng(seed)
    steps = 1.0 / KINECT_FPS + rng.uniform(-0.004, 0.004, size=int(duration * KINECT_FPS) + 2)
    times = np.concatenate([[0.0], np.cumsum(steps)])
    times = times[times <= duration + 1e-9]
    where = times * source.fps
    low = np.minimum(np.floor(where).astype(np.int64), source.n_frames - 2)
    weight = (where - low)[:, None, None]
    positions = (1.0 - weight) * source.positions[low] + weight * source.positions[low + 1]
    resampled = Motion(source.skeleton, positions, KINECT_FPS, name=source.name)
    return to_kinect_joints(resampled, unit=0.01), times


def write_kinect_sample(out_dir: Path, stem: str, data: BvhData) -> Path:
    """Write one performer's Kinder-Gator CSV into ``out_dir``; return its path."""
    participant, _, _, _, unix_ms = PERFORMERS[stem]
    number, motion_name = KINECT_MOTION
    path = out_dir / kinect_file_name(participant, number, motion_name, unix_ms)
    motion, times = kinect_sample(data, seed=int(participant))
    write_kinect_csv(path, motion, timestamps=unix_ms / 1000.0 + times)
    return path


def _warp_json(warp: TrueWarp, child_file: str, adult_file: str, fps: float) -> str:
    record = {
        "description": (
            "For each child frame (0-based), the adult frame at the same phase of the jump. "
            "Phase k runs from boundary k to boundary k+1."
        ),
        "child_file": child_file,
        "adult_file": adult_file,
        "fps": fps,
        "phases": list(PHASE_NAMES),
        "child_phase_boundaries": [int(b) for b in warp.child_boundaries],
        "adult_phase_boundaries": [int(b) for b in warp.adult_boundaries],
        "child_to_adult_frame": [round(float(v), 6) for v in warp.child_to_adult],
        "child_to_adult_frame_rounded": [int(v) for v in warp.rounded],
    }
    return json.dumps(record, indent=1) + "\n"


def _ten_digits(data: BvhData) -> BvhData:
    """``data`` rounded to 10 significant digits, as the committed sample files were
    written (the BVH writer itself keeps every digit)."""

    def rounded(x: np.ndarray) -> np.ndarray:
        return np.char.mod("%.10g", np.asarray(x, dtype=np.float64)).astype(np.float64)

    skeleton = replace(data.skeleton, offsets=rounded(data.skeleton.offsets))
    return replace(data, values=rounded(data.values), skeleton=skeleton)


def generate_samples(out_dir: str | Path, fps: float = SAMPLE_FPS, kinect: bool = True) -> dict[str, Path]:
    """Write the sample jumps as BVH (and Kinect CSV) plus the child-adult true warp.

    Parameters
    ----------
    out_dir
        Folder to write into; created when missing. Files are written atomically.
    fps
        BVH frame rate.
    kinect
        Also write the Kinder-Gator CSVs (participants 901 adult, 902 child,
        903 the adult's second take).

    Returns
    -------
    dict of str to Path
        ``"adult_jump"``, ``"child_jump"``, ``"adult2_jump"`` (BVH), the same with a
        ``"_csv"`` suffix, and ``"true_warp"``.

    Examples
    --------
    >>> import tempfile
    >>> paths = generate_samples(tempfile.mkdtemp())
    >>> sorted(paths)[:3]
    ['adult2_jump', 'adult2_jump_csv', 'adult_jump']
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    for stem, (_, body, timing, style, _) in PERFORMERS.items():
        data = jump_motion(body, timing, style, fps=fps, name=f"{stem}.bvh")
        paths[stem] = out / f"{stem}.bvh"
        write_bvh(paths[stem], _ten_digits(data))
        if kinect:
            paths[f"{stem}_csv"] = write_kinect_sample(out, stem, data)
    warp = true_warp(PERFORMERS["child_jump"][2], PERFORMERS["adult_jump"][2], fps)
    paths["true_warp"] = out / "true_warp.json"
    with atomic_write(paths["true_warp"], "w", encoding="utf-8", newline="\n") as handle:
        handle.write(_warp_json(warp, "child_jump.bvh", "adult_jump.bvh", fps))
    return paths
