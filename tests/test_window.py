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
    yield win
    win.close()


def test_window_shows_the_three_motions_and_plots(window):
    s = window.session
    skeletons = window.scene.skeletons
    assert list(skeletons) == ["adult", "child", "translated"]
    assert skeletons["translated"].motion is s.translated
    assert skeletons["adult"].motion is s.input
    assert set(window.sliders) == {"frame", "scale_smoothness", "offset_smoothness", "order", "joint"}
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
    assert s.params.order == 3
    assert s.compute_counts["identification"] == fits
    assert window.scene.skeletons["translated"].motion is s.translated
    window.set_slider("order", 0)
    assert s.params.order is None


def test_f_and_g_sliders_realign(window):
    s = window.session
    aligned = s.compute_counts["alignment"]
    window.set_slider("scale_smoothness", 2.0)
    window.set_slider("offset_smoothness", 3.0)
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


def test_play_toggles(window):
    assert window.playing is False
    window.toggle_play()
    assert window.playing is True
    window.toggle_play()
    assert window.playing is False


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
        window._stop = s.observe(window._on_change)
    window.set_slider("scale_smoothness", 2.0)  # the full update follows through the observer
    assert s.is_cached("translation")
    assert window.scene.skeletons["translated"].motion is s.translated
