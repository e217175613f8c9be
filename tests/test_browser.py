"""The quickstart notebook in a real JupyterLab, driven in headless Chromium.

JupyterLab runs on a free localhost port with a token, in a temporary copy of the
notebook; Playwright drives Debian's ``chromium`` (installed with apt-get when
missing; never a browser download). The test runs every cell, plays for a few
seconds, stops, moves F and changes the joint, and checks what a user sees: the 3D
image is the render of the frame shown (the same as an off-screen render in this
process), shown at its own aspect ratio; the plots fit in the output area; no output
is ``<Figure size ...>``; the server log (the kernel's stderr included) has no
traceback and no VTK error.
"""

from __future__ import annotations

import io
import os
import re
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "data_samples"
CHROMIUM = "/usr/bin/chromium"
BROWSER_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def _install_chromium() -> str | None:
    """Debian's chromium, installed when missing; None (and why) when it cannot be."""
    if Path(CHROMIUM).is_file():
        return None
    if shutil.which("apt-get") is None or os.geteuid() != 0:
        return "chromium is not installed and apt-get is not available to install it (as root)"
    apt = ["apt-get", "-o", "DPkg::Lock::Timeout=600"]
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    subprocess.run([*apt, "update"], capture_output=True, env=env, timeout=600)
    done = subprocess.run([*apt, "install", "-y", "chromium"], capture_output=True, env=env, timeout=900)
    if done.returncode != 0 or not Path(CHROMIUM).is_file():
        tail = done.stderr.decode(errors="replace").strip().splitlines()[-1:] or ["no output"]
        return f"apt-get install chromium failed: {tail[0]}"
    return None


def _write_trame_notebook(path: Path) -> None:
    """A notebook showing the panel with the trame backend (where trame-pyvista is installed)."""
    import nbformat

    cells = [
        "from pathlib import Path\n"
        "from explorer.session import Session\n"
        "from explorer.view.notebook import ExplorerPanel\n"
        "S = Path.cwd().parent / 'data_samples'\n"
        "session = Session.from_files(S / 'adult_jump.bvh', S / 'child_jump.bvh')\n"
        "panel = ExplorerPanel(session, backend='trame', view_size=(400, 300))\n"
        "print('backend:', panel.backend)\n"
        "panel",
        "panel.set(frame=60)\nprint('frame', panel.scene.frame)",
    ]
    notebook = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(c) for c in cells])
    notebook.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(notebook, path)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """A JupyterLab server on a copy of the quickstart notebook: (url, token, log path)."""
    pytest.importorskip("jupyterlab")
    pytest.importorskip("playwright.sync_api")
    reason = _install_chromium()
    if reason is not None:
        pytest.skip(reason)
    home = tmp_path_factory.mktemp("lab")
    (home / "notebooks").mkdir()
    shutil.copy(ROOT / "notebooks" / "01_quickstart.ipynb", home / "notebooks")
    _write_trame_notebook(home / "notebooks" / "trame_view.ipynb")
    shutil.copytree(SAMPLES, home / "data_samples")
    port, token = _free_port(), "explorer-" + os.urandom(8).hex()
    log = home / "server.log"
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    env.update(
        VTK_DEFAULT_OPENGL_WINDOW="vtkEGLRenderWindow",
        JUPYTER_CONFIG_DIR=str(home / ".jupyter"),
        JUPYTER_RUNTIME_DIR=str(home / ".runtime"),
        OPENBLAS_NUM_THREADS="1",
        OMP_NUM_THREADS="1",
    )
    command = [
        sys.executable, "-m", "jupyter", "lab", "--no-browser", f"--port={port}", "--ip=127.0.0.1",
        f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={home}", "--allow-root",
        "--LabApp.expose_app_in_browser=True", "--LabApp.news_url=",
        "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate",
    ]  # fmt: skip
    with open(log, "wb") as out:
        server = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT, env=env, cwd=home)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 90
        while True:
            try:
                urllib.request.urlopen(f"{url}/api/status?token={token}", timeout=2).read()
                break
            except OSError:
                if server.poll() is not None or time.monotonic() > deadline:
                    pytest.fail(f"jupyter lab did not start:\n{log.read_text()[-2000:]}")
                time.sleep(0.5)
        yield url, token, log
    finally:
        server.terminate()
        try:
            server.wait(timeout=20)
        except subprocess.TimeoutExpired:
            server.kill()


@pytest.fixture(scope="module")
def page(lab, tmp_path_factory):
    from playwright.sync_api import sync_playwright

    url, token, _ = lab
    profile = tmp_path_factory.mktemp("chromium-profile")
    with sync_playwright() as p:
        context = p.chromium.launch_persistent_context(
            str(profile),
            executable_path=CHROMIUM,
            headless=True,
            args=BROWSER_ARGS,
            viewport={"width": 1400, "height": 1000},
        )
        try:
            page = context.new_page()
            page.goto(f"{url}/lab/tree/notebooks/01_quickstart.ipynb?token={token}")
            yield page
        finally:
            context.close()


def _wait_for_kernel(page, timeout: float = 120.0) -> None:
    """Until every code cell ran (a number in its prompt) and the kernel is idle."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        state = page.evaluate(
            """() => {
              const panel = window.jupyterapp && window.jupyterapp.shell.currentWidget;
              const root = panel ? panel.node : document;
              const prompts = [...root.querySelectorAll('.jp-CodeCell .jp-InputPrompt')]
                .map(p => p.textContent.trim());
              const kernel = panel && panel.sessionContext && panel.sessionContext.session
                && panel.sessionContext.session.kernel;
              return {prompts, status: kernel ? kernel.status : 'none'};
            }"""
        )
        done = state["prompts"] and all(re.fullmatch(r"\[\d+\]:", p) for p in state["prompts"])
        if done and state["status"] == "idle":
            return
        time.sleep(0.5)
    raise AssertionError(f"the notebook did not finish running: {state}")


def _image(page, selector: str) -> tuple[np.ndarray, dict]:
    """The pixels of a widget image (its PNG, as sent by the kernel) and its boxes on the page."""
    from PIL import Image

    info = page.evaluate(
        """async (selector) => {
          const img = document.querySelector(selector + ' img, img' + selector);
          const blob = await (await fetch(img.src)).blob();
          const bytes = new Uint8Array(await blob.arrayBuffer());
          let text = '';
          for (const b of bytes) text += String.fromCharCode(b);
          const box = img.getBoundingClientRect();
          const area = img.closest('.jp-OutputArea-output').getBoundingClientRect();
          return {png: btoa(text), natural: [img.naturalWidth, img.naturalHeight],
                  box: [box.left, box.top, box.width, box.height],
                  area: [area.left, area.top, area.width, area.height]};
        }""",
        selector,
    )
    import base64

    pixels = np.asarray(Image.open(io.BytesIO(base64.b64decode(info["png"]))).convert("RGB"))
    return pixels, info


def _wait_for_change(page, selector: str, before: np.ndarray, timeout: float = 60.0) -> np.ndarray:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        pixels, _ = _image(page, selector)
        if pixels.shape != before.shape or not np.array_equal(pixels, before):
            return pixels
        time.sleep(0.3)
    raise AssertionError(f"{selector} did not change within {timeout} s")


def _frame_shown(page) -> int:
    return int(page.inner_text(".explorer-frame .widget-readout").strip())


def _reference_view(frame: int, **params) -> np.ndarray:
    """The panel's 3D image of ``frame`` rendered off screen in this process."""
    from explorer.session import Session
    from explorer.view.notebook import ExplorerPanel

    session = Session.from_files(
        SAMPLES / "adult_jump.bvh", SAMPLES / "child_jump.bvh", SAMPLES / "adult2_jump.bvh"
    )
    panel = ExplorerPanel(session, view_size=(400, 300))
    try:
        panel.set(**params, frame=frame)
        from PIL import Image

        return np.asarray(Image.open(io.BytesIO(panel.view.value)).convert("RGB"))
    finally:
        panel.close()


def test_quickstart_in_jupyterlab(page, lab):
    _, _, log = lab
    page.wait_for_selector(".jp-Notebook .jp-CodeCell", timeout=60_000)
    page.wait_for_function("() => window.jupyterapp && window.jupyterapp.shell.currentWidget"
                           " && window.jupyterapp.shell.currentWidget.sessionContext.session"
                           " && window.jupyterapp.shell.currentWidget.sessionContext.session.kernel",
                           timeout=60_000)  # fmt: skip
    page.evaluate("() => window.jupyterapp.commands.execute('notebook:run-all-cells')")
    _wait_for_kernel(page)
    page.wait_for_selector(".explorer-view img, img.explorer-view", timeout=30_000)

    # play for a few seconds, then stop: the image is the render of the frame the slider shows
    start = _frame_shown(page)
    page.click(".explorer-play")
    time.sleep(4.0)
    page.click(".explorer-play")
    time.sleep(1.0)
    frame = _frame_shown(page)
    assert frame != start  # it played
    shown, info = _image(page, ".explorer-view")
    reference = _reference_view(frame, order=3, joint="LeftFoot", scale_smoothness=100.0)
    assert shown.shape == reference.shape
    assert np.abs(shown.astype(int) - reference).mean() < 2.0  # a render of that frame, not noise
    (w, h), box = info["natural"], info["box"]
    assert abs(box[2] / box[3] - w / h) < 0.01  # shown at its own aspect ratio

    # move F (applied on release), then pick another joint by name
    plots_before, _ = _image(page, ".explorer-plots")
    handle = page.locator(".explorer-scale-smoothness .noUi-handle").bounding_box()
    page.mouse.move(handle["x"] + handle["width"] / 2, handle["y"] + handle["height"] / 2)
    page.mouse.down()
    page.mouse.move(handle["x"] + 40, handle["y"] + handle["height"] / 2, steps=8)
    page.mouse.up()
    plots_after = _wait_for_change(page, ".explorer-plots", plots_before, timeout=90)
    page.select_option(".explorer-joint select", "RightFoot")
    _wait_for_change(page, ".explorer-plots", plots_after, timeout=60)
    deadline = time.monotonic() + 60
    while page.inner_text(".explorer-status").strip() and time.monotonic() < deadline:
        time.sleep(0.3)

    plots, info = _image(page, ".explorer-plots")
    left, top, width, height = info["box"]
    a_left, a_top, a_width, _ = info["area"]
    assert left >= a_left - 1 and left + width <= a_left + a_width + 1  # the whole figure is visible
    assert abs(width / height - plots.shape[1] / plots.shape[0]) < 0.01
    view, info = _image(page, ".explorer-view")
    assert len(np.unique(view.reshape(-1, 3), axis=0)) < 0.2 * view.shape[0] * view.shape[1]  # not noise
    outputs = page.inner_text(".jp-Notebook")
    assert "<Figure size" not in outputs
    assert "Traceback" not in outputs and "Error" not in page.evaluate(
        "() => [...document.querySelectorAll('.jp-OutputArea-output[data-mime-type*=stderr]')]"
        ".map(e => e.textContent).join('')"
    )
    images = page.locator(".jp-Cell:last-child .jp-OutputArea-output img").count()
    assert images == 5  # the plots one by one are images
    if os.environ.get("EXPLORER_BROWSER_SHOTS"):  # a look at the page, for a person
        page.locator(".explorer-view").first.scroll_into_view_if_needed()
        page.screenshot(path=os.path.join(os.environ["EXPLORER_BROWSER_SHOTS"], "panel.png"), full_page=False)
    text = log.read_text(errors="replace")
    assert "Traceback" not in text, text[-3000:]
    assert not re.search(r"vtk\w*.*(error|warning)|ERROR: In ", text, re.IGNORECASE), text[-3000:]


def test_trame_view_in_jupyterlab(page, lab):
    """The panel's interactive 3D view (trame), where the notebooks extra is installed."""
    pytest.importorskip("trame_pyvista")
    url, token, log = lab
    page.goto(f"{url}/lab/tree/notebooks/trame_view.ipynb?token={token}&reset")  # only this notebook
    page.wait_for_function(
        "() => window.jupyterapp && window.jupyterapp.shell.currentWidget"
        " && window.jupyterapp.shell.currentWidget.sessionContext.session"
        " && window.jupyterapp.shell.currentWidget.sessionContext.session.kernel",
        timeout=60_000,
    )
    page.wait_for_timeout(1000)
    page.evaluate("() => window.jupyterapp.commands.execute('notebook:run-all-cells')")
    _wait_for_kernel(page)
    outputs = page.inner_text(".jp-Notebook")
    assert "backend: trame" in outputs and "frame 60" in outputs
    frame = page.frame_locator(".explorer-view iframe")
    canvas = frame.locator("canvas, img").first
    canvas.wait_for(timeout=60_000)
    page.wait_for_timeout(3000)  # the first image from the trame server
    box = page.locator(".explorer-view iframe").first.bounding_box()
    assert box is not None and abs(box["width"] / box["height"] - 400 / 300) < 0.02  # its aspect
    from PIL import Image

    view = page.locator(".explorer-view iframe").first
    view.scroll_into_view_if_needed()
    png = view.screenshot()
    if os.environ.get("EXPLORER_BROWSER_SHOTS"):  # a look at the view, for a person
        Path(os.environ["EXPLORER_BROWSER_SHOTS"], "trame.png").write_bytes(png)
    shot = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
    colours = len(np.unique(shot.reshape(-1, 3), axis=0))
    assert 10 < colours < 0.2 * shot.shape[0] * shot.shape[1]  # a drawn scene: not blank, not noise
    assert (shot.min(axis=2) > 200).mean() > 0.3  # mostly the white background
    text = log.read_text(errors="replace")
    assert "Traceback" not in text, text[-3000:]
    assert not re.search(r"vtk\w*.*(error|warning)|ERROR: In ", text, re.IGNORECASE), text[-3000:]
