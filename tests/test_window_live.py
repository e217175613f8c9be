"""The explorer window on a real X display (Xvfb), its event loop pumped as ``show`` would.

Xvfb is installed with apt-get when missing and started on a free display. The
worker's alignment is held at a gate, so that "before the alignment finishes" is a
fact of the test, not a race: meanwhile the frame slider moves the scene, the
status line says what is computed, and a newer F cancels the older job; once the
gate opens, the window's own timer swaps the results in and the status line goes.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest


def _install_xvfb() -> str | None:
    if shutil.which("Xvfb"):
        return None
    if shutil.which("apt-get") is None or os.geteuid() != 0:
        return "Xvfb is not installed and apt-get is not available to install it (as root)"
    apt = ["apt-get", "-o", "DPkg::Lock::Timeout=600"]
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    subprocess.run([*apt, "update"], capture_output=True, env=env, timeout=600)
    done = subprocess.run([*apt, "install", "-y", "xvfb"], capture_output=True, env=env, timeout=900)
    if done.returncode != 0 or not shutil.which("Xvfb"):
        return "apt-get install xvfb failed"
    return None


@pytest.fixture(scope="module")
def display():
    """DISPLAY of a fresh Xvfb on a free display number."""
    reason = _install_xvfb()
    if reason is not None:
        pytest.skip(reason)

    def free(n: int) -> bool:
        return not Path(f"/tmp/.X11-unix/X{n}").exists() and not Path(f"/tmp/.X{n}-lock").exists()

    number = next(n for n in range(90, 400) if free(n))
    server = subprocess.Popen(
        ["Xvfb", f":{number}", "-screen", "0", "1920x1080x24", "-nolisten", "tcp"],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    deadline = time.monotonic() + 30
    while not Path(f"/tmp/.X11-unix/X{number}").exists():
        if server.poll() is not None or time.monotonic() > deadline:
            pytest.skip(f"Xvfb did not start on :{number}")
        time.sleep(0.1)
    try:
        yield f":{number}"
    finally:
        server.terminate()
        server.wait(timeout=10)


def test_window_stays_live_while_the_worker_aligns(display):
    """The scenario in tests/live_window_scenario.py (see its checks), on the Xvfb display."""
    env = {**os.environ, "DISPLAY": display, "VTK_DEFAULT_OPENGL_WINDOW": "vtkXOpenGLRenderWindow"}
    done = subprocess.run(
        [sys.executable, str(Path(__file__).with_name("live_window_scenario.py"))],
        capture_output=True, text=True, env=env, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert "live window scenario: ok" in done.stdout
