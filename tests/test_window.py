"""The standalone window: slider callbacks drive the session and the scene (off screen)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from explorer.cli.main import main
from explorer.session import Session

SAMPLES = Path(__file__).resolve().parents[1] / "data_samples"
FILES = [SAMPLES / "adult_jump.bvh", SAMPLES / "child_jump.bvh", SAMPLES / "adult2_jump.bvh"]


@pytest.fixture(scope="module")
def window():
    from explorer.view.window import ExplorerWindow

    session = Session.from_files(*FILES)
    win = ExplorerWindow(session, off_screen=True, window_size=(800, 420))
    assert win.busy  # nothing was computed: the results come from a worker
    assert win.wait(120) and not win.busy
    yield win
    win.close()


def test_window_shows_the_three_motions_and_plots(window):
    s = window.session
    skeletons = window.scene.skeletons
    assert list(skeletons) == ["adult", "child", "translated"]
    assert skeletons["translated"].motion is s.translated
    assert skeletons["adult"].motion is s.input
    from explorer.view.window import SLIDERS

    assert set(window.sliders) == set(SLIDERS)
    assert SLIDERS == ("frame", "speed", "scale_smoothness", "offset_smoothness", "order", "joint")
    titles = [ax.get_title() for ax in window.figure.axes]
    assert any(t.startswith("cost and time warp") for t in titles)
    assert any(t.startswith("identification") for t in titles)
    assert any(t.startswith("trajectories") for t in titles)
    image = window.screenshot()
    assert image.shape == (420, 800, 3)
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 50  # scene and plots, not a blank window


def test_frame_slider_moves_session_scene_and_plot_markers(window):
    s = window.session
    counts = dict(s.compute_counts)
    from explorer.view import plots

    marker = plots.frame_artists(window.figure)[0]
    before = np.array(marker.get_offsets()).copy()
    window.set_slider("frame", 30)
    assert s.params.frame == 30
    assert window.scene.frame == 30
    assert window.scene.skeletons["adult"].frame == 30
    path = s.alignment.path(s.joint)
    assert np.allclose(marker.get_offsets(), [[path[30], 30]]) and not np.allclose(before, [[path[30], 30]])
    assert s.compute_counts == counts  # nothing recomputed


def test_joint_slider_changes_joint_and_trail(window):
    s = window.session
    target = s.joint_names.index("LeftFoot")
    window.set_slider("joint", target)
    assert s.joint == "LeftFoot"
    actor = window.scene.skeletons["child"]
    assert actor.trail_joint == s.child.skeleton.index("LeftFoot")
    assert any("LeftFoot" in ax.get_title() for ax in window.figure.axes)


def test_order_slider_reestimates_and_updates_the_scene(window):
    s = window.session
    fits = s.compute_counts["identification"]
    window.set_slider("order", 3)
    assert window.wait(60)
    assert s.params.order == 3
    assert s.compute_counts["identification"] == fits
    assert window.scene.skeletons["translated"].motion is s.translated
    window.set_slider("order", 0)
    assert window.wait(60)
    assert s.params.order is None


def test_wait_honours_its_timeout_while_the_worker_computes(window, monkeypatch):
    import threading
    import time

    from explorer.recompute import Recompute

    release = threading.Event()
    real_run = Recompute.run

    def slow_run(self, *args, **kwargs):
        release.wait(30)  # the worker is busy until the test lets it go
        return real_run(self, *args, **kwargs)

    monkeypatch.setattr(Recompute, "run", slow_run)
    window.set_slider("scale_smoothness", 2.5)
    start = time.monotonic()
    assert not window.wait(0.3) and window.busy
    assert time.monotonic() - start < 5
    release.set()
    assert window.wait(60) and not window.busy
    assert window.session.params.scale_smoothness == pytest.approx(10**2.5)


def test_f_and_g_sliders_realign(window):
    s = window.session
    aligned = s.compute_counts["alignment"]
    window.set_slider("scale_smoothness", 2.0)
    assert window.wait(60)
    window.set_slider("offset_smoothness", 3.0)
    assert window.wait(60)
    assert s.params.scale_smoothness == pytest.approx(100.0)
    assert s.params.offset_smoothness == pytest.approx(1000.0)
    assert s.compute_counts["alignment"] == aligned + 2
    assert s.compute_counts["joint_alignment"] >= 2  # the selected joint's view came first
    assert window.scene.skeletons["translated"].motion is s.translated
    assert window.message == ""


def test_order_too_high_shows_a_message_and_keeps_state(window):
    s = window.session
    translated, order = s.translated, s.params.order
    window.on_order(s.order_limit + 10)
    assert "too high" in window.message
    assert s.params.order == order and s.translated is translated
    window.set_slider("frame", 5)  # a good change clears the message
    assert window.message == ""


def test_file_that_fails_to_load_shows_a_message(window, tmp_path):
    s = window.session
    child = s.child
    bad = tmp_path / "child.csv"
    bad.write_text("not,a,kinect,file\n1,2\n")
    assert window.load("child", bad) is False
    assert "child.csv" in window.message
    assert s.child is child and s.is_cached("translation")


def test_play_advances_at_real_time_and_pause_holds_the_frame(window):
    import time

    assert window.wait(60) and window.playing is False
    s = window.session
    n, rate = window.scene.n_frames, s.input.fps * window.speed
    start = s.params.frame
    window.toggle_play()
    assert window.playing is True
    began = time.monotonic()
    time.sleep(0.3)
    window.poll()  # the timer's tick: the frame due at the wall-clock time
    due = (time.monotonic() - began) * rate
    advanced = (s.params.frame - start) % n
    assert advanced >= 1 and abs(advanced - due) <= max(3.0, 0.3 * due)
    assert window.scene.frame == s.params.frame
    window.toggle_play()
    assert window.playing is False
    held = s.params.frame
    time.sleep(0.1)
    window.poll()
    assert s.params.frame == held


def test_cli_view_screenshot(tmp_path, capsys):
    out = tmp_path / "view.png"
    status = main(
        ["view", *map(str, FILES[:2]), "--order", "3", "--size", "640", "360", "--screenshot", str(out)]
    )
    assert status == 0 and out.stat().st_size > 1000
    assert "wrote" in capsys.readouterr().out


def test_cli_view_bad_joint_is_a_one_line_error(capsys):
    status = main(["view", *map(str, FILES[:2]), "--joint", "Tail", "--screenshot", "/nonexistent/x.png"])
    assert status == 1
    assert "no warped joint 'Tail'" in capsys.readouterr().err


def test_f_and_g_update_the_alignment_view_in_place(window):
    s = window.session
    window.set_slider("scale_smoothness", 2.0)  # drawn for this joint and pair
    assert window.wait(60)
    fig = window.figure
    before = [list(ax.get_children()) for ax in fig.axes]
    image = window._cost_ax.images[0]
    old_cost = np.array(image.get_array()).copy()
    window._stop()  # the fast half alone: the selected joint's view, blitted
    try:
        s.update(scale_smoothness=10.0, offset_smoothness=3.0)
        window.update_plots(fast=True)
        assert not s.is_cached("alignment")  # only the selected joint was warped
        after = [list(ax.get_children()) for ax in fig.axes]
        assert len(after) == len(before)
        for old, new in zip(before, after):
            assert len(old) == len(new) and all(a is b for a, b in zip(old, new))
        one = s.joint_alignment()
        assert np.allclose(image.get_array(), np.log1p(one.cost_matrix(s.joint)))
        assert not np.allclose(image.get_array(), old_cost)
        line = window._cost_ax.lines[0]
        assert np.array_equal(line.get_xdata(), one.path(s.joint))
        cols = one.columns_of(s.joint)
        a_lines = window._ab_axes[0].lines[: len(cols)]
        assert np.allclose(a_lines[0].get_ydata(), one.scale()[:, cols[0]])
    finally:
        window._stop = s.observe(window._on_change_anywhere)
    window.set_slider("scale_smoothness", 2.0)  # the full update follows through the observer
    assert window.wait(60)
    assert s.is_cached("translation")
    assert window.scene.skeletons["translated"].motion is s.translated


def test_kept_limits_known_answers():
    from explorer.view.plot_artists import _kept_limits

    assert _kept_limits(0.0, 1.0, (-0.5, 1.5)) is None  # fits and fills half: kept
    assert np.allclose(_kept_limits(0.0, 1.0, (0.2, 1.5)), (-0.1, 1.1))  # outside: data plus 10% each side
    assert np.allclose(_kept_limits(0.0, 0.5, (-1.0, 1.5)), (-0.05, 0.55))  # fills a fifth: shrunk
    assert np.allclose(_kept_limits(1.0, 1.0, (0.0, 2.0)), (0.95, 1.05))  # flat data: the smallest span
    assert _kept_limits(1.0, 1.0, (0.95, 1.05)) is None
    assert _kept_limits(np.inf, -np.inf, (0.0, 1.0)) is None  # no data


def test_update_scale_offset_keeps_limits_while_the_data_fit(window):
    from explorer.align.imw import WarpParams
    from explorer.align.motions import align_motions
    from explorer.view import plots

    s = window.session
    joint = s.joint
    rigid = align_motions(s.adult, s.child, WarpParams(1e6, 1e6), joints=[joint], prepared=s.prepared)
    loose = align_motions(s.adult, s.child, WarpParams(10.0, 10.0), joints=[joint], prepared=s.prepared)
    ax_a, ax_b = plots.plot_scale_offset(rigid, joint, 0)
    cols = loose.columns_of(joint)
    changed = plots.update_scale_offset((ax_a, ax_b), loose, joint, keep_limits=True)
    low, high = ax_a.get_ylim()
    a = loose.scale()[:, cols]
    assert ax_a.yaxis in changed and low < a.min() and a.max() < high  # expanded to hold the new curves
    assert np.isclose(high - low, 1.2 * np.ptp(a))
    changed = plots.update_scale_offset((ax_a, ax_b), loose, joint, keep_limits=True)
    assert ax_a.get_ylim() == (low, high) and ax_a.yaxis not in changed and ax_b.yaxis not in changed
    assert ax_a.lines[0] in changed  # the curves are still returned
    changed = plots.update_scale_offset((ax_a, ax_b), rigid, joint, keep_limits=True)
    assert ax_a.yaxis in changed and ax_a.get_ylim()[1] - ax_a.get_ylim()[0] < high - low  # shrunk
    changed = plots.update_scale_offset((ax_a, ax_b), loose, joint)  # default: limits follow the data
    assert ax_a.yaxis in changed and ax_b.yaxis in changed


def test_alignment_view_blits_over_kept_ticks_and_renders_the_plots_only(window, monkeypatch):
    from vtkmodules.util.numpy_support import vtk_to_numpy

    s = window.session
    window.set_slider("scale_smoothness", 2.2)
    assert window.wait(60)
    assert all(ax.yaxis in window._view_axes for ax in window._ab_axes)
    window._stop()
    try:
        s.update(scale_smoothness=300.0)
        window.show_alignment_view()
        draws, tick_draws = [], []
        monkeypatch.setattr(window.figure.canvas, "draw", lambda: draws.append(1))
        draw_ticks = window._draw_ticks
        monkeypatch.setattr(window, "_draw_ticks", lambda: (tick_draws.append(1), draw_ticks()))
        limits = [ax.get_ylim() for ax in window._ab_axes]
        s.update(scale_smoothness=300.3)  # nearly the same curves: they fit in the limits
        window.show_alignment_view()
        assert draws == tick_draws == [] and [ax.get_ylim() for ax in window._ab_axes] == limits
        one = s.joint_alignment()
        assert np.array_equal(window._cost_ax.lines[0].get_xdata(), one.path(s.joint))
        window._ab_axes[0].set_ylim(100.0, 101.0)  # limits that cannot hold the curves
        s.update(scale_smoothness=3.0)
        window.show_alignment_view()
        assert draws == [] and tick_draws == [1]  # new limits: the ticks layer is drawn again
        a = s.joint_alignment().scale()[:, s.joint_alignment().columns_of(s.joint)]
        low, high = window._ab_axes[0].get_ylim()
        assert low < a.min() and a.max() < high
        pixels = np.asarray(window.figure.canvas.buffer_rgba())
        image = window.chart.GetImage()
        shown = vtk_to_numpy(image.GetPointData().GetScalars()).reshape(pixels.shape)
        assert np.array_equal(shown, pixels[::-1])  # the chart shows the blitted figure
        assert window.plotter.renderers[0].GetDraw() == 1  # the scene is drawn again by later renders
    finally:
        window._stop = s.observe(window._on_change_anywhere)


def test_keys_actions_layout_speed_jump_and_follow(window):
    s = window.session
    positions = window.scene.skeletons["child"].shown_positions().copy()
    window.toggle_layout()
    assert window.scene.layout == "side-by-side"
    assert not np.allclose(window.scene.skeletons["child"].shown_positions(), positions)  # moved aside
    window.toggle_layout()
    assert window.scene.layout == "overlay"
    window.speed = 1.0
    window.change_speed(1)
    assert window.speed == 1.5
    window.change_speed(10)
    assert window.speed == 2.0  # the fastest
    window.change_speed(-10)
    assert window.speed == 0.25
    window.speed = 1.0
    window.jump(-1)
    assert s.params.frame == window.scene.n_frames - 1
    assert "s of" in window.sliders["frame"].GetRepresentation().GetTitleText()
    window.jump(0)
    window.toggle_follow()
    focal = np.array(window.plotter.renderers[0].camera.focal_point)
    window.set_slider("frame", 60)
    moved = np.array(window.plotter.renderers[0].camera.focal_point) - focal
    hips = window.scene.skeletons["adult"]
    hip = hips.motion.skeleton.hip_index
    step = hips.points[60, hip] - hips.points[0, hip]
    step[window.scene.up_axis] = 0.0
    assert np.allclose(moved, step)  # the camera moved with the hips, horizontally
    window.toggle_follow()
    window.scene.reset_camera()


def test_export_writes_bvh_model_screenshot_and_gif(window, tmp_path):
    from PIL import Image

    from explorer.formats.bvh import read_bvh
    from explorer.style.translator import Translator

    window.export_dir = tmp_path / "out"
    lines = window.export("gif")
    assert len(lines) == 4 and window.message.startswith("exported 4 files")
    stem = Path(window.session.input.name).stem
    bvh = read_bvh(tmp_path / "out" / f"{stem}_translated.bvh")
    assert bvh.n_frames == window.session.translated.n_frames
    # written as the command line writes it: the feet kept through the export
    from explorer.cli.translate import write_motion

    session = window.session
    feet = session.model.last_contacts_
    assert feet is not None and feet.source is session.input  # the export had contacts to keep
    write_motion(session.translated, tmp_path / "cli.bvh", feet=feet)
    assert (tmp_path / "cli.bvh").read_bytes() == (tmp_path / "out" / f"{stem}_translated.bvh").read_bytes()
    assert Translator.load(tmp_path / "out" / f"{stem}_model.npz").models_
    assert Image.open(tmp_path / "out" / f"{stem}_view.png").size == (800, 420)
    with Image.open(tmp_path / "out" / f"{stem}.gif") as gif:
        assert gif.n_frames > 10


def test_mp4_export(tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    from explorer.view.export import render_video

    s = Session.from_files(*FILES[:2])
    out = render_video([s.adult, s.child], tmp_path / "clip.mp4", window_size=(96, 72))
    data = out.read_bytes()
    assert data[4:8] == b"ftyp" and len(data) > 1000  # an MP4 container
    assert not list(tmp_path.glob(".*tmp*"))
