"""The window's plots, painted in a child process: nothing drawn on the event loop, the newest
request wins, errors and a lost process are reported, a resize repaints, markers at every frame."""

from __future__ import annotations

import os
import threading
import time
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


@pytest.fixture(scope="module")
def results():
    s = Session.from_files(*FILES)
    s.refresh()
    return s


def _request(session, joint=None, size=(400, 300), **changes):
    from explorer.view.plot_figure import PlotContent
    from explorer.view.plot_painter import PlotRequest

    content = PlotContent(
        session.alignment, joint or session.joint, 0, session.model.models_, session.translated
    )
    return PlotRequest(content, size=size, n_frames=session.input.n_frames, **changes)


def test_an_f_change_draws_no_figure_on_the_event_loop(window, monkeypatch):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    draws = []
    real = FigureCanvasAgg.draw

    def counted(canvas):
        draws.append(threading.current_thread().name)
        return real(canvas)

    monkeypatch.setattr(FigureCanvasAgg, "draw", counted)
    s = window.session
    window.set_slider("scale_smoothness", 2.6)
    assert window.wait(120)
    assert draws == []  # in this process: no full draw, on any thread
    assert window.painting.request.content.alignment is s.alignment and window.painting.singular_values
    child = window._painter._process
    assert child.pid != os.getpid() and child.poll() is None
    shown = window.painting.pixels.shape[1::-1]
    assert shown == window._plots_size()


def test_the_newest_request_wins_and_an_earlier_view_of_the_same_joint_is_shown(results):
    from explorer.view.plot_painter import PlotPainter

    s = results
    painter = PlotPainter()
    try:
        joints = [j for j in s.joint_names if j != s.joint][:2]
        painter.request(_request(s, joints[0]))  # sent at once
        painter.request(_request(s, joints[1]))  # waits, then is dropped for the next
        painter.request(_request(s))
        assert painter.wait(120)
        done = painter.take()
        assert done.error is None and done.request.content.joint == s.joint
        assert painter.paintings == 2  # the first (dropped when it came) and the newest
        assert painter.take() is None and not painter.busy

        painter.request(_request(s, font_scale=0.9))
        painter.request(_request(s, font_scale=1.1))  # the same view, newer: the first is kept meanwhile
        deadline = time.monotonic() + 120
        while not painter.ready and time.monotonic() < deadline:
            time.sleep(0.01)
        first = painter.take()
        assert first.request.font_scale == 0.9 and painter.busy
        assert painter.wait(120)
        assert painter.take().request.font_scale == 1.1
    finally:
        painter.close()


def test_a_request_that_cannot_be_drawn_and_a_lost_process_are_reported(results):
    from explorer.view.plot_painter import PlotPainter

    painter = PlotPainter()
    try:
        painter.request(_request(results, "Tail"))
        assert painter.wait(120)
        failed = painter.take()
        assert failed.error is not None and "Tail" in failed.error and failed.pixels is None
        painter.request(_request(results))
        painter._process.kill()  # the child dies while drawing
        assert painter.wait(30)
        lost = painter.take()
        assert lost.error is not None and "stopped" in lost.error
        painter.request(_request(results))  # a new child draws the next
        assert painter.wait(120)
        again = painter.take()
        assert again.error is None and again.pixels.shape == (300, 400, 4)
    finally:
        painter.close()
    assert painter._process is None


def test_the_window_says_when_the_plots_cannot_be_drawn(window, monkeypatch):
    from explorer.view.plot_painter import Painting

    window._show_painting(Painting(error="ValueError: no room"))
    assert "the plots could not be drawn: ValueError: no room" in window.message
    window.show_message("")


def test_a_resize_paints_at_the_new_size(window):
    window.plotter.show(auto_close=False)  # from now on render() renders (before show PyVista skips it)
    before = window.painting.pixels.shape
    window.plotter.window_size = (1200, 700)
    for _ in range(2):  # the chart sees the viewport's new size in the render after the resize
        window.render()  # and sizes its figure: a painting at the new size is asked for
    assert window.wait(120)
    after = window.painting.pixels.shape
    assert after != before and after[1::-1] == window._plots_size()
    window.plotter.window_size = (1000, 560)
    window.render()
    window.render()
    assert window.wait(120)


def test_markers_are_placed_at_every_frame_of_a_long_clip(results):
    """The frame markers' places come vectorized: 50 000 frames cost one transform per marker."""
    from matplotlib.figure import Figure

    from explorer.view import plots
    from explorer.view.plot_figure import plot_results

    s = results
    fig = Figure(figsize=(6, 4), dpi=100)
    plot_results(fig, s.alignment, s.joint, 5, s.model.models_, s.translated)
    fig.canvas.draw()
    tracks = plots.frame_tracks(fig, 50_000)
    assert len(tracks) == len(plots.frame_artists(fig)) == 6
    path = s.alignment.path(s.joint)
    held = 0
    for artist, points in tracks:
        assert points.shape[0] == 50_000 and np.isfinite(points).all()
        if np.array_equal(points[len(path)], points[-1]):  # on the path: held at its last frame
            held += 1
        else:  # the trajectories' line: past the clip's end, out of its axes (clipped away)
            assert points[-1, 0, 0] > artist.get_clip_box().x1
    assert held == 3  # the cost matrix' marker, the scale's and the offset's lines
    plots.set_frame(fig, 7)
    for artist, points in tracks:  # set_frame and the tracks agree
        shown = artist.get_transform().transform(np.column_stack(artist.get_data()))
        assert np.allclose(shown, points[7])


def test_a_change_from_a_script_moves_the_sliders_and_the_plots(window):
    """``session.update`` called outside the window (the same thread, or another) is shown."""
    import math

    s = window.session
    s.update(scale_smoothness=2000.0)  # the window's thread: the sliders follow at once
    assert np.isclose(window.sliders["scale_smoothness"].GetRepresentation().GetValue(), math.log10(2000.0))
    assert window.busy  # the rest in the worker
    assert window.wait(120)
    assert window.painting.request.content.alignment is s.alignment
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
    request = window.painting.request.content
    assert request.alignment is s.alignment and request.translated is s.translated


def test_first_results_are_laid_out_with_room_for_every_plot():
    """The window opens before anything is computed; the results' plots (the singular values
    where "identifying..." was) get room of their own: no plot's box over another's."""
    from explorer.view.window import ExplorerWindow

    win = ExplorerWindow(Session.from_files(*FILES), off_screen=True, window_size=(1000, 560))
    try:
        assert win.painting is None  # nothing painted yet: the worker aligns first
        assert win.wait(120)
        assert win.painting.singular_values
        boxes = win.painting.boxes
        assert len(boxes) == 8  # cost, history (and its twin), a, b, singular values, 3 trajectories
        for i, (ax0, ay0, ax1, ay1) in enumerate(boxes):
            for bx0, by0, bx1, by1 in boxes[i + 1 :]:
                overlap = max(min(ax1, bx1) - max(ax0, bx0), 0) * max(min(ay1, by1) - max(ay0, by0), 0)
                assert overlap <= 1.0
    finally:
        win.close()


def test_the_selected_joints_view_comes_first_from_the_worker(window, monkeypatch):
    """The slider's callback computes nothing; the worker warps the selected joint first and the
    window shows its view while the other joints are still being warped."""
    import explorer.session.stages as stages

    gate, calls, real = threading.Event(), [], stages.align_motions

    def gated(*args, **kwargs):  # the first call (the selected joint) runs; the rest wait
        calls.append(kwargs.get("joints"))
        if len(calls) > 1:
            gate.wait(60)
        return real(*args, **kwargs)

    monkeypatch.setattr(stages, "align_motions", gated)
    s = window.session
    counts = dict(s.compute_counts)
    window.set_slider("scale_smoothness", 2.7)
    assert s.compute_counts == counts  # nothing computed on the window's thread
    job = window._job
    deadline = time.monotonic() + 60
    while job.joint_alignment is None and time.monotonic() < deadline:
        time.sleep(0.01)
    view = job.joint_alignment
    while window.painting.request.content.alignment is not view and time.monotonic() < deadline:
        window.poll()  # the timer's ticks: the joint's view installed and asked for, then shown
        time.sleep(0.01)
    assert calls[0] == [s.joint]
    assert not s.is_cached("alignment") and not job.done
    assert s.compute_counts["joint_alignment"] == counts["joint_alignment"] + 1  # installed, not computed
    assert window.painting.request.content.alignment is s.joint_alignment()
    gate.set()
    assert window.wait(120)
    assert window.painting.request.content.alignment is s.alignment
    assert np.array_equal(s.alignment.path(s.joint), s.joint_alignment().path(s.joint))


def test_a_layout_is_reused_where_the_labels_fit_and_found_again_where_not(results, monkeypatch):
    """The constrained layout runs once per size and set of plots: the next joint reuses its
    positions; positions under which the plots' boxes would overlap are laid out again."""
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    from explorer.view import plot_painter as pp

    layouts = []
    execute = ConstrainedLayoutEngine.execute
    monkeypatch.setattr(
        ConstrainedLayoutEngine, "execute", lambda self, fig: layouts.append(1) or execute(self, fig)
    )
    monkeypatch.setattr(pp, "_LAYOUTS", {})
    size = (700, 760)
    first = pp.paint(_request(results, "RightHand", size))
    assert len(layouts) == 1 and len(pp._LAYOUTS) == 1
    # the first joint whose tick labels fit RightHand's layout reuses it (others need another)
    for joint in ("LeftLeg", "RightLeg", "LeftUpLeg", "RightUpLeg", "Spine", "Head", "LeftHand"):
        before = len(layouts)
        other = pp.paint(_request(results, joint, size))
        if len(layouts) == before:
            break
    else:
        pytest.fail("no joint reused RightHand's layout")
    assert any(joint in title for title in other.titles)  # reused
    assert pp._boxes_fit(other.boxes, *size) and len(other.boxes) == len(first.boxes)
    count = len(layouts)
    fresh = pp.paint(_request(results, joint, size), reuse_layout=False)
    assert len(layouts) == count + 1
    assert np.allclose(other.boxes, fresh.boxes, atol=40)  # the same places, give or take the labels

    ((key, positions),) = pp._LAYOUTS.items()
    pp._LAYOUTS[key] = [positions[0]] * len(positions)  # every plot in one place: overlapping
    again = pp.paint(_request(results, joint, size))
    assert len(layouts) == count + 2 and pp._boxes_fit(again.boxes, *size)  # laid out anew
    assert pp._LAYOUTS[key] != [positions[0]] * len(positions)
