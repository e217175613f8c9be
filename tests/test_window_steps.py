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
