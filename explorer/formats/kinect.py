"""Kinect v1 skeleton CSV files in the Kinder-Gator layout: read, repair, resample, write.

Layout
------
File name ``POSE-<pid>_<nn>-<motion name>-<unix time>.csv`` (see
:func:`parse_kinect_filename`; any other name still reads). One header row, ignored.
Every following non-blank row is::

    timestamp, x0, y0, z0, ..., x19, y19, z19, unused, unused, unused

that is 64 comma-separated columns: a timestamp, 60 numbers (the 20 joints of
:data:`KINECT_JOINTS`, metres, camera space, Y up) and 3 unused columns. The 3 unused
columns may be empty or missing altogether (61 columns); their content is never read.
Any other column count is a :class:`~explorer.errors.FormatError` naming the line.

Timestamps
----------
- Numbers: the unit is inferred from the median step between successive rows, which
  should be a Kinect frame (about 1/30 s). Of seconds, milliseconds, microseconds and
  100 ns ticks the unit whose step is nearest to 1/30 s (in ratio) is chosen: a median
  step of about 0.033 means seconds, 33 milliseconds, 33333 microseconds and 333333
  ticks. A step that makes no sense in any unit (frame period outside 2 ms to 0.5 s) is
  an error.
- Clock or ISO date-times: ``14:02:03.123`` or ``2017-03-01 14:02:03.123`` (also with
  ``T``). Clock times that go back by more than 12 hours are taken to cross midnight.
- Rows whose timestamps go backwards are sorted into time order (stable sort), and rows
  that repeat an earlier timestamp are dropped (the first one is kept); the
  :class:`KinectRecording` says how many were dropped.
- Plain decimal timestamps are differenced exactly (integer and fractional parts apart),
  so UNIX milliseconds keep their sub-microsecond steps; the writer formats them the same
  way.

Dropouts
--------
A joint reported at exactly (0, 0, 0), or with a NaN (empty cells read as NaN), is a
tracking dropout. It is filled, per joint, by linear interpolation in time between that
joint's valid rows (nearest valid value before the first or after the last), before
resampling. The count of filled joint-rows is reported per joint and in
``Motion.repaired_frames``.

Resampling
----------
The rows are then resampled by linear interpolation onto uniform frames ``t0 + k / fps``
covering the recorded span ``[t0, t_last]``.

Writing (:func:`write_kinect_csv`) uses the same layout with timestamps in milliseconds
and the 3 unused columns set to 0.

Coordinates of :func:`kinect_skeleton`'s rest pose follow Kinect camera space for a
subject facing the sensor: +Y up, +X to the subject's right, the subject looking along -Z.
"""

from __future__ import annotations

import io
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from explorer.errors import ExplorerError, FormatError, SkeletonMismatchError
from explorer.formats.atomic import atomic_write
from explorer.formats.textfile import read_text_file
from explorer.motion.motion import Motion
from explorer.motion.skeleton import Skeleton

__all__ = [
    "KINECT_JOINTS",
    "KINECT_PARENTS",
    "TYPICAL_BONE_LENGTHS",
    "KinectFileInfo",
    "KinectRecording",
    "kinect_skeleton",
    "measured_kinect_skeleton",
    "is_kinect_skeleton",
    "parse_kinect_filename",
    "kinect_file_name",
    "read_kinect_csv",
    "load_kinect_motion",
    "write_kinect_csv",
]

KINECT_JOINTS: tuple[str, ...] = (
    "HipCenter", "Spine", "ShoulderCenter", "Head",
    "ShoulderLeft", "ElbowLeft", "WristLeft", "HandLeft",
    "ShoulderRight", "ElbowRight", "WristRight", "HandRight",
    "HipLeft", "KneeLeft", "AnkleLeft", "FootLeft",
    "HipRight", "KneeRight", "AnkleRight", "FootRight",
)  # fmt: skip
"""The 20 Kinect SDK v1 joints, in the SDK's (and the CSV's) order."""

KINECT_PARENTS: tuple[int, ...] = (-1, 0, 1, 2, 2, 4, 5, 6, 2, 8, 9, 10, 0, 12, 13, 14, 0, 16, 17, 18)
"""Parent index of each joint of :data:`KINECT_JOINTS` (HipCenter is the root)."""

TYPICAL_BONE_LENGTHS: Mapping[str, float] = {
    "Spine": 0.09, "ShoulderCenter": 0.30, "Head": 0.16,
    "ShoulderLeft": 0.17, "ElbowLeft": 0.28, "WristLeft": 0.25, "HandLeft": 0.08,
    "ShoulderRight": 0.17, "ElbowRight": 0.28, "WristRight": 0.25, "HandRight": 0.08,
    "HipLeft": 0.09, "KneeLeft": 0.43, "AnkleLeft": 0.41, "FootLeft": 0.12,
    "HipRight": 0.09, "KneeRight": 0.43, "AnkleRight": 0.41, "FootRight": 0.12,
}  # fmt: skip
"""Typical adult bone lengths in metres, keyed by the child joint of each bone."""

_REST_DIRECTIONS = {
    "Spine": (0, 1, 0), "ShoulderCenter": (0, 1, 0), "Head": (0, 1, 0),
    "ShoulderLeft": (-1, -0.2, 0), "ElbowLeft": (0, -1, 0), "WristLeft": (0, -1, 0), "HandLeft": (0, -1, 0),
    "HipLeft": (-1, -0.8, 0), "KneeLeft": (0, -1, 0), "AnkleLeft": (0, -1, 0), "FootLeft": (0, -0.4, -1),
}  # fmt: skip

N_COLUMNS = 64
N_COLUMNS_SHORT = 61
_UNITS = {"seconds": 1.0, "milliseconds": 1e-3, "microseconds": 1e-6, "100ns ticks": 1e-7}


def _rest_direction(name: str) -> np.ndarray:
    mirrored = name.replace("Right", "Left")
    direction = np.array(_REST_DIRECTIONS[mirrored], dtype=float)
    if mirrored != name:
        direction[0] = -direction[0]
    return direction / np.linalg.norm(direction)


# ---------------------------------------------------------------------- skeleton
def kinect_skeleton(bone_lengths: Mapping[str, float] | np.ndarray | None = None) -> Skeleton:
    """The 20-joint Kinect v1 skeleton standing with arms down, in metres, Y up.

    Parameters
    ----------
    bone_lengths
        Length of each bone, either a mapping from joint name to the length of the bone
        ending at that joint (joints left out keep :data:`TYPICAL_BONE_LENGTHS`) or an
        array of shape (20,) in :data:`KINECT_JOINTS` order (the root's entry is ignored).
        Typical adult lengths by default.

    Returns
    -------
    Skeleton
        ``channels=None``, ``up_axis=1``; offsets along the rest directions (subject
        facing -Z, left at -X) scaled to the lengths.

    Raises
    ------
    SkeletonMismatchError
        Unknown joint name, wrong array shape, or a negative or non-finite length.

    Examples
    --------
    >>> sk = kinect_skeleton({"Head": 0.2})
    >>> float(np.linalg.norm(sk.offsets[sk.index("Head")]))
    0.2
    """
    lengths = dict(TYPICAL_BONE_LENGTHS)
    if isinstance(bone_lengths, Mapping):
        unknown = sorted(set(bone_lengths) - set(lengths))
        if unknown:
            raise SkeletonMismatchError(
                f"unknown Kinect bone(s) {', '.join(unknown)}; bones are named by their child joint: "
                f"{', '.join(KINECT_JOINTS[1:])}"
            )
        lengths.update({k: float(v) for k, v in bone_lengths.items()})
    elif bone_lengths is not None:
        array = np.asarray(bone_lengths, dtype=float)
        if array.shape != (len(KINECT_JOINTS),):
            raise SkeletonMismatchError(
                f"bone_lengths has shape {array.shape}, expected ({len(KINECT_JOINTS)},) "
                "in Kinect joint order"
            )
        lengths = {name: float(array[j]) for j, name in enumerate(KINECT_JOINTS) if j > 0}
    offsets = np.zeros((len(KINECT_JOINTS), 3))
    for j, name in enumerate(KINECT_JOINTS[1:], start=1):
        length = lengths[name]
        if not np.isfinite(length) or length < 0:
            raise SkeletonMismatchError(f"bone length of Kinect joint {name} must be >= 0, got {length}")
        offsets[j] = _rest_direction(name) * length
    return Skeleton(KINECT_JOINTS, np.array(KINECT_PARENTS), offsets, channels=None, up_axis=1)


def measured_kinect_skeleton(positions: np.ndarray) -> Skeleton:
    """A Kinect skeleton whose bone lengths are the median measured lengths of a recording.

    Parameters
    ----------
    positions
        Kinect joint positions, shape (T, 20, 3), metres, without NaN.

    Examples
    --------
    >>> rest = kinect_skeleton().rest_positions()
    >>> sk = measured_kinect_skeleton(np.stack([rest, rest]) * 0.5)
    >>> round(float(np.linalg.norm(sk.offsets[sk.index("Head")])), 3)
    0.08
    """
    pos = np.asarray(positions, dtype=float)
    if pos.ndim != 3 or pos.shape[1:] != (len(KINECT_JOINTS), 3):
        raise SkeletonMismatchError(f"Kinect positions must have shape (T, 20, 3), got {pos.shape}")
    parents = np.array(KINECT_PARENTS)
    parents[0] = 0
    lengths = np.median(np.linalg.norm(pos - pos[:, parents], axis=2), axis=0)
    return kinect_skeleton(lengths)


def is_kinect_skeleton(skeleton: Skeleton) -> bool:
    """True when ``skeleton`` has the Kinect joints and parents in SDK order."""
    return skeleton.names == KINECT_JOINTS and tuple(int(p) for p in skeleton.parents) == KINECT_PARENTS


# ---------------------------------------------------------------------- file names
@dataclass(frozen=True)
class KinectFileInfo:
    """What a Kinder-Gator file name says.

    Attributes
    ----------
    participant
        Participant id, for example ``"723"``.
    motion_number
        Order in which the motion was performed (01 to 58).
    motion_name
        For example ``"Jump as high as you can"``; may hold spaces and hyphens.
    unix_time
        UNIX time of the recording (int, or float when the name has decimals).
    """

    participant: str
    motion_number: int
    motion_name: str
    unix_time: int | float


_NAME_RE = re.compile(
    r"^POSE-(?P<pid>[^_\-]+)_(?P<num>\d+)-(?P<motion>.+)-(?P<time>\d+(?:\.\d+)?)\.csv$", re.IGNORECASE
)


def parse_kinect_filename(path: str | Path, strict: bool = False) -> KinectFileInfo | None:
    """Read participant, motion number, motion name and time from a Kinder-Gator file name.

    The name is ``POSE-<pid>_<nn>-<motion name>-<unix time>.csv``; the UNIX time is the
    last ``-`` field, so the motion name may itself hold hyphens and spaces.

    Parameters
    ----------
    path
        The file (only its name is used).
    strict
        Raise instead of returning None when the name does not match.

    Raises
    ------
    FormatError
        With ``strict=True``, for a name that does not match.

    Examples
    --------
    >>> info = parse_kinect_filename("POSE-723_12-Jump as high as you can-1488376923.csv")
    >>> info.participant, info.motion_number, info.motion_name, info.unix_time
    ('723', 12, 'Jump as high as you can', 1488376923)
    >>> parse_kinect_filename("take1.csv") is None
    True
    """
    name = Path(path).name
    match = _NAME_RE.match(name)
    if match is None or not match["motion"].strip():
        if strict:
            raise FormatError(path, "file name does not follow POSE-<pid>_<nn>-<motion name>-<unix time>.csv")
        return None
    raw_time = match["time"]
    unix_time: int | float = float(raw_time) if "." in raw_time else int(raw_time)
    return KinectFileInfo(match["pid"], int(match["num"]), match["motion"].strip(), unix_time)


def kinect_file_name(participant: str, motion_number: int, motion_name: str, unix_time: int | float) -> str:
    """Build a Kinder-Gator file name that :func:`parse_kinect_filename` reads back.

    Raises
    ------
    ExplorerError
        When a part cannot be written into the name (a participant id with ``_`` or
        ``-``, a path separator in the motion name, a negative number).

    Examples
    --------
    >>> kinect_file_name("934", 7, "Jump as high as you can", 1488376923)
    'POSE-934_07-Jump as high as you can-1488376923.csv'
    """
    participant = str(participant)
    if not participant or re.search(r"[_\-/\\\s]", participant):
        raise ExplorerError(
            f"participant id {participant!r} cannot go into a Kinder-Gator file name: "
            "use a non-empty id without '_', '-', spaces or slashes"
        )
    if not motion_name.strip() or re.search(r"[/\\]", motion_name):
        raise ExplorerError(f"motion name {motion_name!r} must be non-empty and without slashes")
    if int(motion_number) < 0 or not np.isfinite(unix_time) or unix_time < 0:
        raise ExplorerError("motion number and UNIX time must be non-negative")
    time_text = str(int(unix_time)) if float(unix_time).is_integer() else repr(float(unix_time))
    return f"POSE-{participant}_{int(motion_number):02d}-{motion_name.strip()}-{time_text}.csv"


# ---------------------------------------------------------------------- reading
@dataclass(frozen=True, eq=False)
class KinectRecording:
    """A Kinect CSV file, repaired and resampled.

    Attributes
    ----------
    motion
        Positions on :func:`measured_kinect_skeleton`, uniform at the requested rate,
        ``name`` = the file name, ``repaired_frames`` = filled joint-rows.
    info
        What the file name says, or None for a name that does not follow the layout.
    dropouts_per_joint
        Joint name -> number of rows in which it was a dropout and was filled (all 20).
    timestamps
        The file's timestamps converted to seconds, shape (rows,), in file order.
    source_fps
        Median frame rate of the file (1 / median step).
    time_unit
        The unit the timestamps were read in (``"seconds"``, ``"milliseconds"``, ...,
        ``"clock"``).
    dropped_rows
        Rows dropped because they repeated an earlier timestamp.
    """

    motion: Motion
    info: KinectFileInfo | None
    dropouts_per_joint: dict[str, int]
    timestamps: np.ndarray
    source_fps: float
    time_unit: str = "seconds"
    dropped_rows: int = 0


_CLOCK_RE = re.compile(r"^(?:\d{4}-\d{2}-\d{2}[ T])?\d{1,2}:\d{2}:\d{2}(?:\.\d+)?$")


def _first_bad(path: str, cells: np.ndarray, lines: np.ndarray, ok, what: str) -> FormatError:
    for i, cell in enumerate(cells):
        if not ok(cell):
            return FormatError(path, f"{what} {str(cell)!r} cannot be read", int(lines[i]))
    return FormatError(path, f"{what} cannot be read")


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _timestamps_seconds(path: str, cells: np.ndarray, lines: np.ndarray) -> tuple[float, np.ndarray, str]:
    """Timestamps (strings, one per row) to seconds: the first one, all relative to it, and the unit.

    Returning times relative to the first row keeps their steps exact even for long UNIX
    times, whose absolute value in float64 seconds only resolves about 0.2 microseconds.
    """
    cells = np.char.strip(cells)
    if _is_float(cells[0]):
        try:
            raw = cells.astype(np.float64)
        except ValueError:
            raise _first_bad(path, cells, lines, _is_float, "timestamp") from None
        exact = _decimal_offsets(cells)
        if not np.all(np.isfinite(raw)):
            bad = int(np.flatnonzero(~np.isfinite(raw))[0])
            raise FormatError(path, f"timestamp {str(cells[bad])!r} is not a finite number", int(lines[bad]))
        steps = np.diff(np.unique(raw))
        if steps.size == 0:
            raise FormatError(
                path, f"needs at least 2 frames with distinct timestamps, found {steps.size + 1}"
            )
        step = float(np.median(steps))
        unit = min(_UNITS, key=lambda u: abs(np.log(step * _UNITS[u] * 30.0)))
        period = step * _UNITS[unit]
        if not 0.002 <= period <= 0.5:
            raise FormatError(
                path,
                f"median timestamp step {step:g} is not a Kinect frame in seconds, milliseconds, "
                "microseconds or 100 ns ticks",
            )
        relative = raw - raw[0] if exact is None else exact
        return float(raw[0]) * _UNITS[unit], relative * _UNITS[unit], unit
    clock = np.array([bool(_CLOCK_RE.match(c)) for c in cells])
    if not clock.all():
        raise _first_bad(path, cells, lines, lambda c: bool(_CLOCK_RE.match(c)), "timestamp")
    dated = np.char.find(cells, ":") > 8
    if dated.any() and not dated.all():
        bad = int(np.flatnonzero(dated != dated[0])[0])
        raise FormatError(path, "timestamps mix dates with bare clock times", int(lines[bad]))
    iso = np.char.replace(cells, " ", "T") if dated[0] else np.char.add("1970-01-01T", cells)
    try:
        stamps = iso.astype("datetime64[us]")
    except ValueError:
        raise _first_bad(path, iso, lines, _is_datetime, "timestamp") from None
    micro = (stamps - np.datetime64("1970-01-01T00:00:00", "us")).astype(np.int64)
    if not dated[0]:
        wraps = np.concatenate([[0], np.diff(micro) < -43_200_000_000])
        micro = micro + 86_400_000_000 * np.cumsum(wraps)
    return float(micro[0]) * 1e-6, (micro - micro[0]).astype(np.float64) * 1e-6, "clock"


def _decimal_offsets(cells: np.ndarray) -> np.ndarray | None:
    """Plain decimals minus the first one, without the float64 rounding of large values.

    None when a cell is not a plain decimal (an exponent) or too long for int64.
    """
    plain = np.char.str_len(cells) <= 24
    if not plain.all() or not all(_PLAIN_RE.match(c) for c in cells):
        return None
    negative = np.char.startswith(cells, "-")
    whole, _, frac = (np.char.lstrip(part, "+-") for part in np.char.partition(cells, ".").T)
    whole = np.where(whole == "", "0", whole)
    if np.char.str_len(whole).max() > 18:
        return None
    sign = np.where(negative, -1, 1)
    ints = sign * whole.astype(np.int64)
    fracs = sign * np.char.add("0.", np.where(frac == "", "0", frac)).astype(np.float64)
    return (ints - ints[0]).astype(np.float64) + (fracs - fracs[0])


_PLAIN_RE = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)$")


def _format_milliseconds(origin: float, offsets: np.ndarray) -> np.ndarray:
    """Timestamp strings in milliseconds with 6 decimals: ``origin`` (s) + ``offsets`` (s).

    Formatted from integers so that long UNIX times keep sub-microsecond steps.
    """
    origin_ms = origin * 1000.0
    if abs(origin_ms) > 9e12:
        return np.char.mod("%.6f", origin_ms + offsets * 1000.0)
    base = int(np.floor(origin_ms))
    nanos = base * 1_000_000 + np.round((origin_ms - base + offsets * 1000.0) * 1e6).astype(np.int64)
    sign = np.where(nanos < 0, "-", "")
    whole, frac = np.divmod(np.abs(nanos), 1_000_000)
    digits = np.char.zfill(np.char.mod("%d", frac), 6)
    return np.char.add(np.char.add(sign, np.char.mod("%d", whole)), np.char.add(".", digits))


def _is_datetime(text: str) -> bool:
    try:
        np.datetime64(text, "us")
    except ValueError:
        return False
    return True


def _split_rows(path: str, text: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Timestamps (strings), value cells (rows, 60) and 1-based line numbers of the data rows."""
    lines = text.splitlines()
    if not text.strip():
        raise FormatError(path, "file is empty")
    numbers = np.array([k for k, ln in enumerate(lines[1:], start=2) if ln.strip()], dtype=np.int64)
    if numbers.size == 0:
        raise FormatError(path, "file has a header row but no data rows")
    rows = [lines[k - 1].split(",") for k in numbers]
    counts = np.array([len(r) for r in rows])
    bad = np.flatnonzero((counts != N_COLUMNS) & (counts != N_COLUMNS_SHORT))
    if bad.size:
        i = int(bad[0])
        raise FormatError(
            path,
            f"row has {counts[i]} columns, expected {N_COLUMNS} (timestamp, 60 joint coordinates, "
            f"3 unused) or {N_COLUMNS_SHORT} without the unused ones",
            int(numbers[i]),
        )
    cells = np.array([r[:N_COLUMNS_SHORT] for r in rows], dtype=str)
    return cells[:, 0], cells[:, 1:], numbers


def _values(path: str, cells: np.ndarray, numbers: np.ndarray) -> np.ndarray:
    cells = np.char.strip(cells)
    cells = np.where(cells == "", "nan", cells)
    try:
        return cells.astype(np.float64)
    except ValueError:
        flat_bad = [i for i, c in enumerate(cells.ravel()) if not _is_float(c)][0]
        row, col = divmod(flat_bad, cells.shape[1])
        joint = KINECT_JOINTS[col // 3]
        raise FormatError(
            path, f"{joint} {'xyz'[col % 3]} value {cells[row, col]!r} is not a number", int(numbers[row])
        ) from None


def _fill_dropouts(path: str, times: np.ndarray, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fill dropouts by linear interpolation in time; return filled positions and the mask (rows, 20)."""
    missing = np.any(~np.isfinite(positions), axis=2) | np.all(positions == 0.0, axis=2)
    filled = positions.copy()
    for j, name in enumerate(KINECT_JOINTS):
        bad = missing[:, j]
        if not bad.any():
            continue
        good = ~bad
        if not good.any():
            raise FormatError(
                path, f"joint {name} is never tracked (every row is (0, 0, 0) or NaN); it cannot be filled"
            )
        for axis in range(3):
            filled[bad, j, axis] = np.interp(times[bad], times[good], positions[good, j, axis])
    return filled, missing


def _resample(times: np.ndarray, values: np.ndarray, fps: float) -> np.ndarray:
    """Linear interpolation of ``values`` (rows, ...) at uniform times from ``times[0]``."""
    span = times[-1] - times[0]
    n = int(np.floor(span * fps + 1e-3)) + 1  # tolerate rounding of long UNIX timestamps
    uniform = times[0] + np.arange(n) / fps
    idx = np.clip(np.searchsorted(times, uniform, side="right") - 1, 0, len(times) - 2)
    weight = np.clip((uniform - times[idx]) / (times[idx + 1] - times[idx]), 0.0, 1.0)
    weight = weight.reshape((-1,) + (1,) * (values.ndim - 1))
    return values[idx] * (1.0 - weight) + values[idx + 1] * weight


def read_kinect_csv(path: str | Path, fps: float = 30.0) -> KinectRecording:
    """Read a Kinect v1 CSV (Kinder-Gator layout), fill dropouts and resample to ``fps``.

    See the module documentation for the layout, the timestamp rule and the repairs.

    Parameters
    ----------
    path
        The file; it is only read. Any file name works; a Kinder-Gator name also fills
        ``info``.
    fps
        Frame rate of the resampled motion.

    Returns
    -------
    KinectRecording
        The motion, shape (T, 20, 3) with ``T = floor(span * fps) + 1``, and what was
        repaired.

    Raises
    ------
    FormatError
        Missing or empty file, header only, fewer than 2 distinct timestamps, a row with
        the wrong number of columns, an unreadable timestamp or number, a joint never
        tracked. The message names the file and, where there is one, the line.

    Examples
    --------
    >>> rec = read_kinect_csv("POSE-734_12-Jump as high as you can-1488376923.csv")  # doctest: +SKIP
    >>> rec.motion.positions.shape, rec.info.participant  # doctest: +SKIP
    ((95, 20, 3), '734')
    """
    path = Path(path)
    if not np.isfinite(fps) or fps <= 0:
        raise ExplorerError(f"{path}: resampling rate must be positive, got {fps}")
    text = read_text_file(path, encoding="utf-8-sig")
    name = str(path)
    stamp_cells, value_cells, numbers = _split_rows(name, text)
    origin, seconds, unit = _timestamps_seconds(name, stamp_cells, numbers)
    positions = _values(name, value_cells, numbers).reshape(-1, len(KINECT_JOINTS), 3)

    order = np.argsort(seconds, kind="stable")
    times = seconds[order]
    keep = np.concatenate([[True], np.diff(times) > 0])
    times, positions = times[keep], positions[order][keep]
    if times.size < 2:
        raise FormatError(path, f"needs at least 2 frames with distinct timestamps, found {times.size}")

    filled, missing = _fill_dropouts(name, times, positions)
    resampled = _resample(times, filled, fps)
    counts = missing.sum(axis=0)
    motion = Motion(
        measured_kinect_skeleton(resampled),
        resampled,
        fps,
        name=path.name,
        repaired_frames=int(counts.sum()),
    )
    timestamps = origin + seconds
    timestamps.setflags(write=False)
    return KinectRecording(
        motion=motion,
        info=parse_kinect_filename(path),
        dropouts_per_joint={n: int(c) for n, c in zip(KINECT_JOINTS, counts)},
        timestamps=timestamps,
        source_fps=float(1.0 / np.median(np.diff(times))),
        time_unit=unit,
        dropped_rows=int((~keep).sum()),
    )


def load_kinect_motion(path: str | Path, fps: float = 30.0) -> Motion:
    """The motion of :func:`read_kinect_csv`, for callers that need nothing else."""
    return read_kinect_csv(path, fps).motion


# ---------------------------------------------------------------------- writing
def write_kinect_csv(
    path: str | Path,
    motion: Motion,
    timestamps: np.ndarray | None = None,
    start_time: float = 0.0,
) -> None:
    """Write a motion on the Kinect skeleton as a Kinder-Gator CSV, atomically.

    Parameters
    ----------
    path
        Output file; replaced only once it is completely written.
    motion
        Positions on the 20 Kinect joints, metres. NaN and (0, 0, 0) are written as they
        are (the reader takes them as dropouts).
    timestamps
        Time of each frame in seconds, shape (T,); ``start_time + k / fps`` by default.
        Written in milliseconds, which :func:`read_kinect_csv` infers back.
    start_time
        Time of the first frame in seconds when ``timestamps`` is not given (a UNIX
        time, for example).

    Raises
    ------
    SkeletonMismatchError
        When the motion is not on the Kinect skeleton.
    ExplorerError
        When ``timestamps`` does not have one finite value per frame.

    Examples
    --------
    >>> from explorer.formats.kinect_mapping import motion_to_kinect  # doctest: +SKIP
    >>> write_kinect_csv("out.csv", motion_to_kinect(adult))  # doctest: +SKIP
    """
    if not is_kinect_skeleton(motion.skeleton):
        raise SkeletonMismatchError(
            f"{motion.name or 'motion'} is not on the 20-joint Kinect skeleton "
            f"({motion.skeleton.n_joints} joints); convert it with "
            "explorer.formats.kinect_mapping.motion_to_kinect first"
        )
    n = motion.n_frames
    if not np.isfinite(start_time):
        raise ExplorerError(f"start_time must be a finite number of seconds, got {start_time}")
    if timestamps is None:
        origin, offsets = float(start_time), np.arange(n) / motion.fps
    else:
        times = np.asarray(timestamps, dtype=float).reshape(-1)
        if times.shape != (n,) or not np.all(np.isfinite(times)):
            raise ExplorerError(
                f"timestamps must hold {n} finite values (seconds, one per frame), got shape {times.shape}"
            )
        origin, offsets = float(times[0]), times - times[0]
    axes = [f"{joint}_{axis}" for joint in KINECT_JOINTS for axis in "XYZ"]
    header = ",".join(["Timestamp", *axes, "Unused1", "Unused2", "Unused3"])
    body = io.StringIO()
    np.savetxt(body, motion.positions.reshape(n, -1), fmt="%.10g", delimiter=",", newline="\n")
    rows = np.char.add(np.char.add(_format_milliseconds(origin, offsets), ","), body.getvalue().splitlines())
    with atomic_write(path, "w", newline="") as handle:
        handle.write(header + "\n")
        handle.write("".join(np.char.add(rows, ",0,0,0\n")))
