"""The ``--band`` option of ``align``, ``fit``, ``view`` and ``evaluate`` (no back-end import)."""

from __future__ import annotations

import argparse

__all__ = ["BAND_HELP", "add_band", "band_arg"]

BAND_HELP = (
    "half-width around the diagonal in adult frames; 'auto' (default): the full cost matrix "
    "when it fits the memory budget (512 MiB, EXPLORER_ALIGN_MEMORY_MB), else a band; 'none': always "
    "the full matrix"
)


def band_arg(text: str) -> int | str | None:
    """The value of ``--band``: ``"auto"``, None (``none``) or a half-width >= 1.

    Examples
    --------
    >>> band_arg("auto"), band_arg("none"), band_arg("200")
    ('auto', None, 200)
    """
    word = text.strip().lower()
    if word == "auto":
        return "auto"
    if word in ("none", "full"):
        return None
    try:
        value = int(word)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected auto, none or a half-width >= 1 in frames, got {text!r}")
    return value


def add_band(parser: argparse.ArgumentParser, what: str = "DTW band") -> None:
    """Add ``--band N|auto|none`` to a subcommand; ``what`` starts its help."""
    parser.add_argument(
        "--band", type=band_arg, default="auto", metavar="N|auto|none", help=f"{what}: {BAND_HELP}"
    )
