"""The notebooks run headless (their widgets driven by a cell), and the panel on its own."""

from __future__ import annotations

from pathlib import Path

import pytest

from explorer.session import Session

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = ROOT / "data_samples"
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


def test_both_notebooks_exist():
    assert [p.name for p in NOTEBOOKS] == ["01_quickstart.ipynb", "02_real_data.ipynb"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_executes(path, monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    notebook = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(
        notebook, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}
    )
    client.execute()
    errors = [o for c in notebook.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors
    text = "".join(
        o.get("text", "") for c in notebook.cells for o in c.get("outputs", []) if o.get("name") == "stdout"
    )
    assert "Session(" in text


@pytest.fixture(scope="module")
def panel():
    from explorer.view.notebook import ExplorerPanel

    session = Session.from_files(SAMPLES / "adult_jump.bvh", SAMPLES / "child_jump.bvh")
    p = ExplorerPanel(session, view_size=(200, 150))
    yield p
    p.close()


def test_panel_controls_drive_the_session(panel):
    s = panel.session
    image = panel.view.value
    panel.frame.value = 20
    assert s.params.frame == 20 and panel.scene.frame == 20
    assert panel.view.value != image  # the static 3D view was re-rendered
    panel.timing.value = "input"
    assert s.params.timing == "input"
    assert panel.scene.skeletons["translated"].motion is s.translated
    plots_before = panel.plots.value
    panel.joint.value = "RightLeg"
    assert s.joint == "RightLeg" and panel.plots.value != plots_before


def test_panel_refuses_too_high_an_order(panel):
    s = panel.session
    panel.order.value = 2
    assert s.params.order == 2
    panel.order.max = s.order_limit + 10
    panel.order.value = s.order_limit + 3
    assert "too high" in panel.message.value
    assert s.params.order == 2 and panel.order.value == 2
    panel.order.value = 0  # back to the data's choice clears the message
    assert s.params.order is None and panel.message.value == ""


def test_panel_shows_a_load_failure(panel, tmp_path):
    s = panel.session
    bad = tmp_path / "x.bvh"
    bad.write_text("garbage")
    panel.path.value, panel.role.value = str(bad), "input"
    panel.load_button.click()
    assert "x.bvh" in panel.message.value
    assert s.input is s.adult
