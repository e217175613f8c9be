"""Click-to-pick in the window's 3D scene and the speed slider (off screen, on the real plotter)."""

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
    assert win.wait(120)
    win.toggle_layout()  # side by side: no skeleton in front of another
    win.render()
    yield win
    win.close()


def test_pick_finds_the_joint_drawn_at_a_pixel(window):
    from explorer.view.scene_pick import joint_pixel, pick_joint

    scene = window.scene
    names = scene.skeletons["child"].motion.skeleton.names
    for joint in ("Head", "LeftFoot", "RightHand"):
        k = names.index(joint)
        x, y = joint_pixel(scene, "child", k)
        assert pick_joint(scene, x, y) == ("child", k)
    assert pick_joint(scene, 3, scene._renderer.GetSize()[1] - 3) is None  # empty sky in a corner
    width, height = window.plotter.window_size
    assert pick_joint(scene, 0.8 * width, 0.5 * height) is None  # over the plots, not the scene


def test_click_on_a_joint_selects_it_highlight_trail_and_plots_follow(window):
    from explorer.view.scene_pick import joint_pixel

    s, scene = window.session, window.scene
    adult = scene.skeletons["adult"]
    target = next(n for n in ("LeftFoot", "LeftHand", "Head") if n in s.joint_names and n != s.joint)
    k = adult.motion.skeleton.names.index(target)
    assert window.click(*joint_pixel(scene, "adult", k)) == target
    assert s.joint == target
    assert window.sliders["joint"].GetRepresentation().GetTitleText() == f"joint: {target}"
    assert adult.trail_joint == k
    _, (point, j) = scene._highlights["adult"]
    assert j == k and np.allclose(point.points[0], adult.shown_positions()[k])
    assert window.wait(60)  # the plots for the joint, painted in their process
    assert any(target in title for title in window.painting.titles)
    assert window.click(3, 3) is None and s.joint == target  # no joint there: nothing changes


def test_speed_slider_snaps_to_the_speeds_and_follows_the_keys(window):
    rep = window.sliders["speed"].GetRepresentation()
    window.set_slider("speed", 1.4)
    assert window.speed == 1.5 and rep.GetValue() == 1.5  # the handle snaps to a speed offered
    assert "1.5x" in window.sliders["frame"].GetRepresentation().GetTitleText()
    window.change_speed(-10)
    assert window.speed == 0.25 and rep.GetValue() == 0.25
    window.set_slider("speed", 1.0)
    assert window.speed == 1.0
