"""The Jupyter panel: ipywidgets controls driving a session, a 3D view and the plots.

Controls: F and G (log sliders), model order (0: chosen from the data), joint
dropdown, timing buttons, a play widget linked to the frame slider, and a file
box to load another adult, child or input. Every control goes through the
:class:`~explorer.session.Session`; the panel observes it and redraws what a
change touches. A bad value (an order too high, a file that does not load) is
shown in the panel's message line and the control returns to the session's value.

The 3D view is interactive where PyVista's trame backend is installed
(``pip install 'explorer[notebooks]'``) and ``backend="trame"``; otherwise it is a
static image re-rendered off screen after each change (``backend="static"``, the
default, which runs anywhere, also headless in CI).
"""

from __future__ import annotations

import io
from pathlib import Path

from explorer.errors import ExplorerError
from explorer.session import ROLES, Change, Session
from explorer.style.translator import TIMING_MODES
from explorer.view import plots
from explorer.view.scene import SkeletonScene, check_option

__all__ = ["ExplorerPanel", "BACKENDS"]

BACKENDS: tuple[str, ...] = ("static", "trame")


def _png(figure) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=80)
    return buffer.getvalue()


class ExplorerPanel:
    """An ipywidgets panel on a :class:`Session`.

    Parameters
    ----------
    session
        The session shown and changed.
    backend
        ``"static"`` (images) or ``"trame"`` (interactive, needs trame).
    view_size
        (width, height) of the 3D view in pixels.

    Attributes
    ----------
    scale_smoothness, offset_smoothness, order, joint, timing, frame, play
        The control widgets (``.value`` is what the user set).
    message
        ``ipywidgets.HTML`` showing the last error ("" when all is well).
    view, plots
        The 3D view widget and the plots image.
    widget
        The whole panel (a ``VBox``); displaying the panel displays it.
    """

    def __init__(self, session: Session, *, backend: str = "static", view_size: tuple[int, int] = (480, 360)):
        import ipywidgets as w

        check_option(backend, BACKENDS, "backend")
        self.session = session
        self.backend = backend
        self._syncing = False
        p = session.params
        fps = session.input.fps
        def smoothness(value: float, label: str):
            return w.FloatLogSlider(
                value=value, base=10, min=0, max=6, step=0.05, description=label, continuous_update=False
            )

        self.scale_smoothness = smoothness(p.scale_smoothness, "F")
        self.offset_smoothness = smoothness(p.offset_smoothness, "G")
        self.order = w.IntSlider(
            value=p.order or 0, min=0, max=self._order_limit(), description="order", continuous_update=False
        )
        self.joint = w.Dropdown(options=list(session.joint_names), value=session.joint, description="joint")
        self.timing = w.ToggleButtons(options=list(TIMING_MODES), value=p.timing, description="timing")
        self.frame = w.IntSlider(value=p.frame, min=0, max=max(session.n_frames - 1, 1), description="frame")
        self.play = w.Play(value=p.frame, min=0, max=self.frame.max, interval=max(1, int(1000 / fps)))
        w.jslink((self.play, "value"), (self.frame, "value"))
        self.path = w.Text(placeholder="path of a .bvh or .csv file", description="file")
        self.role = w.Dropdown(options=list(ROLES), value="input", description="as")
        self.load_button = w.Button(description="load")
        self.message = w.HTML("")
        self.notes = w.HTML("")
        self.scene = SkeletonScene(off_screen=True, window_size=view_size)
        self.scene.add_skeleton("adult", session.input)
        self.scene.add_skeleton("child", session.child)
        self.scene.set_trail(session.joint, length=30)
        self.view = self._make_view(w)
        self.plots = w.Image(format="png")
        self._figure = None
        for name in ("scale_smoothness", "offset_smoothness", "order", "joint", "timing", "frame"):
            getattr(self, name).observe(self._control(name), names="value")
        self.load_button.on_click(lambda _: self.load(self.role.value, self.path.value))
        self._stop = session.observe(self._on_change)
        self._show_results()
        controls = w.VBox(
            [
                w.HBox([self.scale_smoothness, self.offset_smoothness]),
                w.HBox([self.order, self.joint]),
                self.timing,
                w.HBox([self.play, self.frame]),
                w.HBox([self.path, self.role, self.load_button]),
                self.message,
                self.notes,
            ]
        )
        self.widget = w.VBox([controls, w.HBox([self.view, self.plots])])

    # ------------------------------------------------------------------ widgets
    def _make_view(self, w):
        if self.backend == "trame":
            try:
                return self.scene.plotter.show(jupyter_backend="trame", return_viewer=True)
            except Exception as exc:  # trame missing or no Jupyter server: say so, fall back
                self.message.value = f"<b>3D view:</b> trame is not available ({exc}); showing images"
                self.backend = "static"
        return w.Image(format="png")

    def _ipython_display_(self) -> None:
        from IPython.display import display

        display(self.widget)

    def _order_limit(self) -> int:
        try:
            return self.session.order_limit
        except ExplorerError:
            return 1

    def _control(self, name: str):
        def handler(change) -> None:
            if self._syncing:
                return
            value = change["new"]
            if name == "order":
                value = None if value == 0 else int(value)
            message = self.session.try_update(**{name: value})
            self.show_message(message or "")
            if message is not None:
                self._sync_controls()

        return handler

    def set(self, **values) -> str:
        """Set controls as a user would (``panel.set(order=4, frame=10)``); returns the message shown."""
        for name, value in values.items():
            if not hasattr(self, name) or name not in (
                "scale_smoothness", "offset_smoothness", "order", "joint", "timing", "frame",
            ):  # fmt: skip
                raise ExplorerError(f"no control {name!r}")
            getattr(self, name).value = value
        return self.message.value

    def load(self, role: str, path: str | Path) -> bool:
        """Load a motion file; False (and the message shown) when it fails."""
        message = self.session.try_load(role, path)
        self.show_message(message or "")
        return message is None

    def show_message(self, text: str) -> None:
        """Show an error in the message line ("" clears it)."""
        import html

        self.message.value = f"<span style='color:#b00000'>{html.escape(text)}</span>" if text else ""

    def _sync_controls(self) -> None:
        """Put every control back to the session's value (after a refused change)."""
        p = self.session.params
        self._syncing = True
        try:
            self.scale_smoothness.value = p.scale_smoothness
            self.offset_smoothness.value = p.offset_smoothness
            self.order.max = max(self._order_limit(), p.order or 0)
            self.order.value = p.order or 0
            self.joint.value = self.session.joint
            self.timing.value = p.timing
            self.frame.max = self.play.max = max(self.session.n_frames - 1, 1)
            self.frame.value = p.frame
        finally:
            self._syncing = False

    # ------------------------------------------------------------------ redraw
    def _on_change(self, change: Change) -> None:
        if change.params & {"adult", "child", "input"}:
            self.scene.update_motion("adult", self.session.input)
            self.scene.update_motion("child", self.session.child)
        if change.stages:
            self._show_results()
            self._sync_controls()
            return
        if "joint" in change.params:
            self.scene.set_trail(self.session.joint, length=30)
            self.redraw_plots()
        elif "frame" in change.params and self._figure is not None:
            plots.set_frame(self._figure, self.session.params.frame)
            self.plots.value = _png(self._figure)
        self.scene.set_frame(self.session.params.frame)
        self._refresh_view()

    def _show_results(self) -> None:
        translated, problem = self.session.try_translated()
        if problem is not None:
            self.show_message(problem)
        if translated is not None:
            self.scene.show_motion("translated", translated)
        notes = self.session.notes
        self.notes.value = "<br>".join(f"<small>note: {n}</small>" for n in notes[:3])
        self.scene.set_frame(self.session.params.frame)
        self._refresh_view()
        self.redraw_plots()

    def _refresh_view(self) -> None:
        if self.backend == "static":
            from PIL import Image

            buffer = io.BytesIO()
            Image.fromarray(self.scene.screenshot()).save(buffer, format="PNG")
            self.view.value = buffer.getvalue()
        else:  # pragma: no cover - needs a trame server
            self.view.update()

    def redraw_plots(self) -> None:
        """Draw every plot for the current joint and frame into the plots image."""
        from matplotlib.figure import Figure

        session = self.session
        joint, frame = session.joint, session.params.frame
        fig = Figure(figsize=(11, 6.5), layout="constrained")
        grid = fig.add_gridspec(3, 3)
        alignment = session.alignment
        plots.plot_cost_matrix(alignment, joint, frame, fig.add_subplot(grid[0:2, 0]))
        plots.plot_cost_history(alignment, joint, fig.add_subplot(grid[2, 0]))
        ax_a = fig.add_subplot(grid[0, 1])
        plots.plot_scale_offset(alignment, joint, frame, (ax_a, fig.add_subplot(grid[1, 1], sharex=ax_a)))
        if session.is_cached("model"):
            plots.plot_singular_values(session.model.models_, joint, fig.add_subplot(grid[2, 1]))
        translated = session.translated if session.is_cached("translation") else None
        ax_x = fig.add_subplot(grid[0, 2])
        axes = (ax_x, fig.add_subplot(grid[1, 2], sharex=ax_x), fig.add_subplot(grid[2, 2], sharex=ax_x))
        plots.plot_trajectories(alignment, joint, translated, frame, axes)
        self._figure = fig
        self.plots.value = _png(fig)

    def close(self) -> None:
        """Stop observing the session and free the off-screen scene."""
        self._stop()
        self.scene.close()
