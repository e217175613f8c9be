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
    from explorer.view.window_sliders import SLIDERS

    assert set(window.sliders) == set(SLIDERS)
    assert SLIDERS == ("frame", "speed", "scale_smoothness", "offset_smoothness", "order", "joint")
    titles = window.painting.titles
    assert any(t.startswith("cost and time warp") for t in titles)
    assert any(t.startswith("identification") for t in titles)
    assert any(t.startswith("trajectories") for t in titles)
    image = window.screenshot()
    assert image.shape == (420, 800, 3)
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 50  # scene and plots, not a blank window


def test_frame_slider_moves_session_scene_and_plot_markers(window):
    from vtkmodules.util.numpy_support import vtk_to_numpy

    s = window.session
    counts = dict(s.compute_counts)
    marker, markers = window._overlay._lines[0][0], window.painting.markers
    assert markers[0].style["marker"] == "o"  # the cost matrix' marker on the path
    window.set_slider("frame", 30)
    assert s.params.frame == 30
    assert window.scene.frame == 30
    assert window.scene.skeletons["adult"].frame == 30
    assert np.allclose(np.column_stack(marker.get_data()), markers[0].points[30])
    x, y = markers[0].points[:, 0, 0], markers[0].points[:, 0, 1]  # on the DTW path, frame after frame
    n = len(s.alignment.path(s.joint))
    assert np.all(np.diff(x[:n]) >= -1e-3) and np.all(np.diff(y[:n]) > 0)
    shown = vtk_to_numpy(window.chart.GetImage().GetPointData().GetScalars())
    pixels = window._overlay.draw(30)
    assert np.array_equal(shown.reshape(pixels.shape), pixels[::-1])  # the chart shows the markers at 30
    assert not np.array_equal(pixels, window.painting.pixels)  # drawn over the painting
    assert s.compute_counts == counts  # nothing recomputed


def test_joint_slider_changes_joint_and_trail(window):
    s = window.session
    target = s.joint_names.index("LeftFoot")
    window.set_slider("joint", target)
    assert s.joint == "LeftFoot"
    actor = window.scene.skeletons["child"]
    assert actor.trail_joint == s.child.skeleton.index("LeftFoot")
    assert window.wait(60)  # the plots for the joint, painted in their process
    assert any("LeftFoot" in title for title in window.painting.titles)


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

    from explorer.session.recompute import Recompute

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
    from PIL import Image

    image = np.asarray(Image.open(out).convert("RGB")).astype(int)
    plots = image[:300, 400:]  # the plots' side, above the controls: painted, not the empty chart
    dark = (plots.sum(axis=2) < 300).mean()  # text, axes, curves
    assert dark > 0.01, f"the plots are missing from the screenshot ({dark:.4f} dark)"


def test_cli_view_bad_joint_is_a_one_line_error(capsys):
    status = main(["view", *map(str, FILES[:2]), "--joint", "Tail", "--screenshot", "/nonexistent/x.png"])
    assert status == 1
    assert "no warped joint 'Tail'" in capsys.readouterr().err


def test_the_selected_joints_view_is_painted_from_its_alignment_alone(window):
    s = window.session
    window.set_slider("scale_smoothness", 2.0)
    assert window.wait(60)
    window._stop()  # the fast half alone: the selected joint's view
    try:
        s.update(scale_smoothness=10.0, offset_smoothness=3.0)
        window.update_plots(fast=True)
        assert window.wait(60)
        assert not s.is_cached("alignment")  # only the selected joint was warped
        request = window.painting.request.content
        assert request.alignment is s.joint_alignment() and request.models is None
        assert not window.painting.singular_values  # they wait for the models
    finally:
        window._stop = s.observe(window._on_change_anywhere)
    window.set_slider("scale_smoothness", 2.0)  # the full update follows through the observer
    assert window.wait(60)
    assert s.is_cached("translation") and window.painting.singular_values
    assert window.painting.request.content.alignment is s.alignment
    assert window.scene.skeletons["translated"].motion is s.translated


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
    assert window.scene.follow  # the jump travels more than half the body's height: the camera goes with it
    camera = window.plotter.renderers[0].camera
    focal = np.array(camera.focal_point)
    window.set_slider("frame", 60)
    track = window.scene._track  # the bodies' centre at each frame, smoothed
    assert np.allclose(np.subtract(camera.focal_point, focal), track[60] - track[0])
    window.toggle_follow()
    assert not window.scene.follow
    focal = np.array(camera.focal_point)
    window.set_slider("frame", 0)
    assert np.allclose(camera.focal_point, focal)  # the camera stays where it is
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
    from explorer.export.write import write_motion

    session = window.session
    feet = session.translation.contacts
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
