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
        ax.set_ylim(-40.0, 40.0)  # other tick labels than the data's, elsewhere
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


def test_tick_labels_wider_than_the_layout_allows_lay_the_figure_out_again(window):
    """Plots whose boxes reach into another's (here: wide labels, the layout kept) are laid out again."""
    fig = window.figure
    fig.set_layout_engine("none")
    for ax in window._trajectory_axes:
        ax.set_ylim(-40000.0, 40000.0)  # labels like "-40000": no room for them in the layout
    fig.canvas.draw()
    draws = []
    fig.canvas.mpl_connect("draw_event", lambda _: draws.append(1))
    window.set_slider("scale_smoothness", 3.5)
    assert window.wait(120)
    assert draws == [1]  # one full draw, after the steps
    fig.set_layout_engine("constrained", w_pad=0.04, h_pad=0.04, wspace=0.04, hspace=0.02)
    fig.canvas.draw()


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


def test_first_results_are_laid_out_with_room_for_every_plot():
    """The window opens before anything is computed; the results' plots (the singular values
    where "identifying..." was) get room of their own: no plot's box over another's."""
    from matplotlib.transforms import Bbox

    from explorer.view.window import ExplorerWindow

    win = ExplorerWindow(Session.from_files(*FILES), off_screen=True, window_size=(1000, 560))
    try:
        assert not win._sv_ax.axison  # "identifying..."
        assert win.wait(120)
        assert win._sv_ax.axison
        renderer = win.figure.canvas.get_renderer()
        places: dict = {}
        for ax in win.figure.axes:  # a twin shares its axes' place
            key = tuple(np.round(ax.get_position().bounds, 3))
            places.setdefault(key, []).append(ax.get_tightbbox(renderer))
        boxes = [Bbox.union(group) for group in places.values()]
        for i, a in enumerate(boxes):
            for b in boxes[i + 1 :]:
                overlap = Bbox.intersection(a, b)
                assert overlap is None or overlap.width * overlap.height <= 1.0, (a, b)
    finally:
        win.close()


def test_the_selected_joints_view_comes_first_from_the_worker(window, monkeypatch):
    """The slider's callback computes nothing; the worker warps the selected joint first and the
    window shows its view while the other joints are still being warped."""
    import threading
    import time

    import explorer.recompute as recompute

    gate, calls, real = threading.Event(), [], recompute.align_motions

    def gated(*args, **kwargs):  # the first call (the selected joint) runs; the rest wait
        calls.append(kwargs.get("joints"))
        if len(calls) > 1:
            gate.wait(60)
        return real(*args, **kwargs)

    monkeypatch.setattr(recompute, "align_motions", gated)
    s = window.session
    counts = dict(s.compute_counts)
    window.set_slider("scale_smoothness", 2.7)
    assert s.compute_counts == counts  # nothing computed on the window's thread
    job = window._job
    deadline = time.monotonic() + 60
    while job.joint_alignment is None and time.monotonic() < deadline:
        time.sleep(0.01)
    assert calls[0] == [s.joint]
    for _ in range(8):  # the view's steps, on the timer's ticks
        window.poll()
    assert not s.is_cached("alignment") and not job.done
    path = s.joint_alignment().path(s.joint)  # installed from the worker, not computed again
    assert s.compute_counts["joint_alignment"] == counts["joint_alignment"] + 1
    assert np.array_equal(window._cost_ax.lines[0].get_xdata(), path)
    gate.set()
    assert window.wait(120)
    assert np.array_equal(s.alignment.path(s.joint), path)  # the full alignment agrees
