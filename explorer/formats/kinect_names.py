"""Kinder-Gator Kinect file names ``POSE-<pid>_<nn>-<motion name>-<unix time>.csv``: parse and build."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from explorer.errors import ExplorerError, FormatError

__all__ = ["KinectFileInfo", "parse_kinect_filename", "kinect_file_name"]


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
