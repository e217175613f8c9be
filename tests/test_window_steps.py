"""The window's step-wise swap-in of results: pixels as a full draw would make them, no ghosts."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from explorer.session import Session

SAMPLES = Path(__file__).resolve().parents[1] / "data_samples"
FILES = [SAMPLES / "adult_jump.bvh", SAMPLES / "child_jump.bvh", SAMPLES / "adult2_jump.bvh"]


@pytest.fixture(scope="module")
def window():
    from explorer.view.window import ExplorerWindow

    win = ExplorerWindow(Session.from_files(*FILES), off_screen=True, window_size=(1000, 560))
    assert win.wait(120) and not win.busy
    yield win
    win.close()


def _pixels(window) -> np.ndarray:
    return np.asarray(window.figure.canvas.buffer_rgba()).copy()


def test_step_wise_update_draws_what_a_full_draw_draws(window):
    """Tick labels that change (wide limits shrunk to the data) leave no trace of the old ones."""
    fig = window.figure
    fig.set_layout_engine("none")  # the axes stay where they are: a full draw is the reference
    for ax in window._trajectory_axes:
        ax.set_ylim(-4000.0, 4000.0)  # labels like "-4000": wider than the data's
    fig.canvas.draw()
    wide = _pixels(window)
    window.set_slider("scale_smoothness", 4.5)
    draws = []
    fig.canvas.mpl_connect("draw_event", lambda _: draws.append(1))
    assert window.wait(120)
    assert draws == []  # no full draw: every plot was drawn alone, in steps
    low, high = window._trajectory_axes[0].get_ylim()
    assert high < 100  # the limits shrank to the data: new tick labels
    stepped = _pixels(window)
    assert not np.array_equal(stepped, wide)
    fig.canvas.draw()  # the reference: the same state drawn whole
    full = _pixels(window)
    differ = np.any(stepped != full, axis=2)
    assert differ.mean() < 1e-4, f"{differ.sum()} pixels differ from a full draw"
    chart = window.chart.GetImage()
    assert chart is not None


def test_a_change_from_a_script_moves_the_sliders_and_the_plots(window):
    """``session.update`` called outside the window (the same thread, or another) is shown."""
    import math
    import threading

    s = window.session
    s.update(scale_smoothness=2000.0)  # the window's thread: the sliders follow at once
    assert np.isclose(window.sliders["scale_smoothness"].GetRepresentation().GetValue(), math.log10(2000.0))
    assert window.busy  # the rest in the worker
    assert window.wait(120)
    assert np.array_equal(window._cost_ax.lines[0].get_xdata(), s.alignment.path(s.joint))
    assert window.scene.skeletons["translated"].motion is s.translated

    before = s.translated
    thread = threading.Thread(target=lambda: s.update(offset_smoothness=500.0, order=3))
    thread.start()
    thread.join()
    offset = window.sliders["offset_smoothness"].GetRepresentation()
    assert not np.isclose(offset.GetValue(), math.log10(500.0))  # queued for the window's thread
    assert window.wait(120)  # (the timer's poll, off screen: wait)
    assert np.isclose(offset.GetValue(), math.log10(500.0))
    assert window.sliders["order"].GetRepresentation().GetValue() == 3
    assert window.scene.skeletons["translated"].motion is s.translated is not before
    assert np.array_equal(
        window._ab_axes[1].lines[0].get_ydata(), s.alignment.offset()[:, s.alignment.columns_of(s.joint)[0]]
    )
