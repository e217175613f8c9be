"""The window's layout at three sizes: image regression, and no text over other text.

The plots are checked on matplotlib's own boxes: each plot's tight box (tick labels,
axis labels, title, legend) stays inside the figure and off every other plot's. The
scene's texts (frame label, status line, legend) are checked on VTK's boxes, and the
sliders must draw in the controls' strip, not over the scene.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from explorer.session import Session

pv = pytest.importorskip("pyvista")

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "data_samples"
CACHE = ROOT / "tests" / "image_cache"
SIZES = [(640, 360), (1000, 560), (1920, 1080)]  # 640 x 360: below the range, legends off
MAX_ERROR = 2.0


@pytest.fixture(scope="module")
def session():
    s = Session.from_files(
        SAMPLES / "adult_jump.bvh", SAMPLES / "child_jump.bvh", SAMPLES / "adult2_jump.bvh"
    )
    s.refresh()
    return s


def _overlap(a, b) -> float:
    w = min(a[2], b[2]) - max(a[0], b[0])
    h = min(a[3], b[3]) - max(a[1], b[1])
    return max(w, 0) * max(h, 0)


def _text_box(actor, renderer) -> tuple[float, float, float, float]:
    box = [0.0] * 4
    actor.GetBoundingBox(renderer, box)  # x0, x1, y0, y1 in display pixels
    return box[0], box[2], box[1], box[3]


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_layout_has_no_text_collisions_and_matches_the_cache(session, size):
    from explorer.view.window import ExplorerWindow

    window = ExplorerWindow(session, off_screen=True, window_size=size)
    try:
        window.plotter.show(auto_close=False)
        assert window.wait(120)  # the plots, painted in their process
        window.set_slider("frame", 40)
        window.show_message("order 30 is too high for this training pair: choose an order from 1 to 27")
        image = window.screenshot()
        boxes = window.painting.boxes  # each plot's tight box, as the plots' process drew it
        height, width = window.painting.pixels.shape[:2]
        assert len(boxes) == 8
        for box in boxes:
            assert box[0] >= -1 and box[1] >= -1 and box[2] <= width + 1 and box[3] <= height + 1, box
        for i, a in enumerate(boxes):
            for b in boxes[i + 1 :]:
                assert _overlap(a, b) <= 1.0, (a, b)

        scene = window.plotter.renderers[0]
        texts = [window._message_actor, window._status_actor]
        window._show_status("aligning 12/28 joints...")
        window.render()
        text_boxes = [_text_box(t, scene) for t in texts]
        legend = window.scene._legend
        x0, y0 = legend.GetPositionCoordinate().GetComputedDisplayValue(scene)
        x1, y1 = legend.GetPosition2Coordinate().GetComputedDisplayValue(scene)
        text_boxes.append((x0, y0, x1, y1))
        for i, a in enumerate(text_boxes):
            for b in text_boxes[i + 1 :]:
                assert _overlap(a, b) <= 1.0, (a, b)
        strip = window.plotter.renderers[window.plotter.renderers.loc_to_index((1, 0))]
        assert all(w.GetCurrentRenderer() is strip for w in window.sliders.values())
        sx0, sy0, sx1, sy1 = strip.GetViewport()
        _, vy0, _, _ = scene.GetViewport()
        assert sy1 <= vy0 + 1e-9  # the strip is under the scene, not over it
        window._show_status("")
        window.show_message("")
    finally:
        window.close()
    name = f"window_{size[0]}x{size[1]}"
    path = CACHE / f"{name}.png"
    if os.environ.get("EXPLORER_REFRESH_IMAGES") == "1":
        Image.fromarray(image).save(path)
    if not path.is_file():
        pytest.fail(f"no reference image {path}: run with EXPLORER_REFRESH_IMAGES=1 to store it")
    reference = np.asarray(Image.open(path).convert("RGB"))
    assert reference.shape == image.shape
    error = pv.compare_images(image, reference, use_vtk=False)
    assert error <= MAX_ERROR, f"{name}: mean pixel error {error:.3f} > {MAX_ERROR}"
