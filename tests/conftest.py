"""Shared test helpers.

``shared_data`` finds the real motion capture in ``../shared/data`` (beside the
project root, or where ``EXPLORER_SHARED_DATA`` points) and skips the test with a
clear reason where it is absent. Every test that uses real data goes through it.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def find_shared_data() -> Path | None:
    """The folder of real motion capture, or None where it is absent."""
    env = os.environ.get("EXPLORER_SHARED_DATA")
    candidates = [Path(env)] if env else []
    candidates.append(ROOT.parent / "shared" / "data")
    for candidate in candidates:
        if (candidate / "xia").is_dir() or (candidate / "bandai").is_dir():
            return candidate
    return None


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """Path of ../shared/data; skips when it is not there."""
    found = find_shared_data()
    if found is None:
        pytest.skip(
            "real motion capture not found: expected ../shared/data beside the project "
            "(or set EXPLORER_SHARED_DATA to its path)"
        )
    return found


def shared_file(shared_data: Path, relative: str) -> Path:
    """A file inside the shared data folder; skips when that one file is missing."""
    path = shared_data / relative
    if not path.is_file():
        pytest.skip(f"{relative} is not in {shared_data}")
    return path
