"""The standalone explorer window: 3D scene, sliders and plots in one PyVista window.

Layout: the left half holds the 3D scene (input adult green, training child red,
translated blue) with slider widgets under it for the frame, F (log10 of the
scale smoothness), G (log10 of the offset smoothness), the model order (0: chosen
from the data) and the joint; the right half holds the plots
(:mod:`explorer.view.plots`) in a ``pyvista.ChartMPL``.

Keys: ``space`` plays or pauses, ``Right``/``Left`` step one frame, ``j``/``J`` next
or previous joint.

Every control goes through the :class:`~explorer.session.Session`; the window
observes the session and redraws what a change touches: a frame moves the scene
and the plot markers only; a joint redraws the plots; F or G first redraws the
selected joint's warp (one joint aligned), then the rest; an order re-estimates
the models from the kept factorizations. A bad value (an order too high, a file
that does not load) is shown as a message at the bottom of the window and the
session keeps its last good state.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from explorer.errors import ExplorerError
from explorer.session import Change, Session
from explorer.view import plots
from explorer.view import theme as th
from explorer.view.scene import SkeletonScene

__all__ = ["ExplorerWindow", "open_window", "WINDOW_SIZE", "SLIDERS"]

WINDOW_SIZE = (1400, 760)
"""Default (width, height) of the window in pixels."""
SLIDERS: tuple[str, ...] = ("frame", "scale_smoothness", "offset_smoothness", "order", "joint")
"""The slider widgets, by the parameter they drive."""
LOG_RANGE = (0.0, 6.0)
"""F and G sliders: log10 of the weight."""


class ExplorerWindow:
    """A PyVista window driving a :class:`Session`.

    Parameters
    ----------
    session
        The session shown and changed.
    off_screen
        Render without a window (tests, screenshots).
    window_size
        (width, height) in pixels.
    show_plots
        Show the matplotlib plots in the right half.

    Attributes
    ----------
    plotter
        The ``pyvista.Plotter`` (two subplots: scene, plots).
    scene
        The :class:`~explorer.view.scene.SkeletonScene` in the left subplot.
    sliders
        The ``vtkSliderWidget`` of each name in :data:`SLIDERS`.
    figure
        The matplotlib figure of the plots (None without plots).
    message
        The text shown at the bottom ("" when all is well).
    """

    def __init__(
        self,
        session: Session,
        *,
        off_screen: bool | None = None,
        window_size: tuple[int, int] = WINDOW_SIZE,
        show_plots: bool = True,
    ) -> None:
        pv = th.import_pyvista()
        self.session = session
        self.playing = False
        self.message = ""
        cols = 2 if show_plots else 1
        self.plotter = pv.Plotter(
            shape=(1, cols),
            theme=th.make_theme(window_size),
            off_screen=off_screen,
            window_size=list(window_size),
            border=False,
        )
        self.figure: Figure | None = None
        self.chart = None
        if show_plots:
            self.plotter.subplot(0, 1)
            w, h = window_size
            self.figure = Figure(figsize=(w / 2 / 100, h / 100), dpi=100)
            self.chart = pv.ChartMPL(self.figure, size=(1.0, 1.0), loc=(0.0, 0.0), redraw_on_render=False)
            self.chart.background_color = "white"
            self.plotter.add_chart(self.chart)
        self.plotter.subplot(0, 0)
        self.scene = SkeletonScene(plotter=self.plotter)
        self._message_actor = self.plotter.add_text("", position="lower_left", font_size=9, color="#b00000")
        self._motions_shown: dict[str, object] = {}
        self.scene.add_skeleton("adult", session.input)
        self.scene.add_skeleton("child", session.child)
        self.scene.set_trail(session.joint, length=30)
        self._show_results()
        self.sliders: dict[str, object] = {}
        self._add_sliders()
        self._add_keys()
        self._stop = session.observe(self._on_change)
        self.scene.set_frame(session.params.frame)

    # ------------------------------------------------------------------ controls
    def _add_sliders(self) -> None:
        p = self.session.params
        add = self.plotter.add_slider_widget
        style = dict(title_height=0.018, slider_width=0.015, tube_width=0.004)
        n = max(self.scene.n_frames - 1, 1)
        self.sliders["frame"] = add(
            lambda v: self.on_frame(v), [0, n], value=p.frame, title="frame", fmt="%.0f",
            pointa=(0.03, 0.30), pointb=(0.47, 0.30), interaction_event="always", **style,
        )  # fmt: skip
        self.sliders["scale_smoothness"] = add(
            lambda v: self.on_scale_smoothness(v), list(LOG_RANGE), value=math.log10(p.scale_smoothness),
            title="log10 F", fmt="%.2f", pointa=(0.03, 0.19), pointb=(0.22, 0.19), **style,
        )  # fmt: skip
        self.sliders["offset_smoothness"] = add(
            lambda v: self.on_offset_smoothness(v), list(LOG_RANGE), value=math.log10(p.offset_smoothness),
            title="log10 G", fmt="%.2f", pointa=(0.28, 0.19), pointb=(0.47, 0.19),
            **style,
        )  # fmt: skip
        limit = self._order_limit()
        self.sliders["order"] = add(
            lambda v: self.on_order(v), [0, limit], value=p.order or 0, title="order (0: auto)",
            fmt="%.0f", pointa=(0.03, 0.08), pointb=(0.22, 0.08), **style,
        )  # fmt: skip
        names = self.session.joint_names
        self.sliders["joint"] = add(
            lambda v: self.on_joint(v), [0, max(len(names) - 1, 1)], value=names.index(self.session.joint),
            title=f"joint: {self.session.joint}", fmt="%.0f", pointa=(0.28, 0.08), pointb=(0.47, 0.08),
            **style,
        )  # fmt: skip

    def _add_keys(self) -> None:
        if self.plotter.iren is None:
            return
        self.plotter.add_key_event("space", self.toggle_play)
        self.plotter.add_key_event("Right", lambda: self.step(1))
        self.plotter.add_key_event("Left", lambda: self.step(-1))
        self.plotter.add_key_event("j", lambda: self.next_joint(1))
        self.plotter.add_key_event("J", lambda: self.next_joint(-1))

    def _order_limit(self) -> int:
        try:
            return self.session.order_limit
        except ExplorerError:
            return 1

    def set_slider(self, name: str, value: float) -> None:
        """Move a slider as a user would: set its value and fire its callback."""
        from vtkmodules.vtkCommonCore import vtkCommand

        if name not in self.sliders:
            raise ExplorerError(f"no slider {name!r}; sliders are: {', '.join(self.sliders)}")
        widget = self.sliders[name]
        widget.GetRepresentation().SetValue(float(value))
        widget.InvokeEvent(vtkCommand.EndInteractionEvent)
        if name == "frame":
            widget.InvokeEvent(vtkCommand.InteractionEvent)

    def _quiet_slider(self, name: str, value: float) -> None:
        widget = self.sliders.get(name)
        if widget is not None:
            widget.GetRepresentation().SetValue(float(value))

    # ------------------------------------------------------------------ callbacks
    def on_frame(self, value: float) -> None:
        """Frame slider: show frame ``round(value)``."""
        self._update(frame=int(round(value)))

    def on_scale_smoothness(self, log_value: float) -> None:
        """F slider (log10 of the weight)."""
        self._update(scale_smoothness=round(10.0 ** float(log_value), 6))

    def on_offset_smoothness(self, log_value: float) -> None:
        """G slider (log10 of the weight)."""
        self._update(offset_smoothness=round(10.0 ** float(log_value), 6))

    def on_order(self, value: float) -> None:
        """Order slider: 0 lets the data choose."""
        order = int(round(value))
        self._update(order=None if order == 0 else order)

    def on_joint(self, value: float) -> None:
        """Joint slider: the index into the session's warped joints."""
        names = self.session.joint_names
        self._update(joint=names[int(np.clip(round(value), 0, len(names) - 1))])

    def next_joint(self, step: int = 1) -> None:
        """Select the next (or previous) joint."""
        names = self.session.joint_names
        self._update(joint=names[(names.index(self.session.joint) + step) % len(names)])

    def step(self, frames: int = 1) -> None:
        """Move the current frame by ``frames`` (wrapping around)."""
        n = max(self.scene.n_frames, 1)
        self._update(frame=(self.session.params.frame + frames) % n)

    def toggle_play(self) -> None:
        """Play or pause (a timer steps one frame at the input's frame rate)."""
        self.playing = not self.playing
        if self.playing and not getattr(self, "_timer", False) and self.plotter.iren is not None:
            duration = max(1, int(1000 / self.session.input.fps))
            self.plotter.add_timer_event(max_steps=10**9, duration=duration, callback=self._tick)
            self._timer = True

    def _tick(self, _step: int) -> None:
        if self.playing:
            self.step(1)

    def load(self, role: str, path: str | Path) -> bool:
        """Load a motion file as ``"adult"``, ``"child"`` or ``"input"``; False (and a message) on failure."""
        message = self.session.try_load(role, path)
        if message is not None:
            self.show_message(message)
            return False
        return True

    def show_message(self, text: str) -> None:
        """Show ``text`` at the bottom of the window ("" to clear)."""
        self.message = text
        self._message_actor.SetText(0, _wrap(text, 110))
        self.plotter.render()

    def _update(self, **changes) -> None:
        message = self.session.try_update(**changes)
        if message is not None:
            self.show_message(message)
            p = self.session.params
            self._quiet_slider("order", p.order or 0)
            self._quiet_slider("scale_smoothness", math.log10(p.scale_smoothness))
            self._quiet_slider("offset_smoothness", math.log10(p.offset_smoothness))
        elif self.message:
            self.show_message("")

    # ------------------------------------------------------------------ redraw
    def _on_change(self, change: Change) -> None:
        p = self.session.params
        if change.params & {"adult", "child", "input"}:
            self.scene.update_motion("adult", self.session.input)
            self.scene.update_motion("child", self.session.child)
        if change.stages:
            if "alignment" in change.stages:
                self.redraw_plots(fast=True)
                self.render()
            self._show_results()
            self._sync_sliders()
        elif "joint" in change.params:
            self.scene.set_trail(p.joint, length=30)
            self._quiet_slider("joint", self.session.joint_names.index(p.joint))
            self.sliders["joint"].GetRepresentation().SetTitleText(f"joint: {p.joint}")
            self.redraw_plots()
        if "frame" in change.params:
            self.scene.set_frame(p.frame)
            self._quiet_slider("frame", p.frame)
            if self.figure is not None:
                self._blit(plots.set_frame(self.figure, p.frame))
        self.render()

    def _show_results(self) -> None:
        """Compute the translation (if needed) and show it with the plots."""
        try:
            translated = self.session.translated
        except ExplorerError as exc:
            self.show_message(f"translation failed: {exc}")
            translated = None
        if translated is not None:
            if "translated" in self.scene.skeletons:
                self.scene.update_motion("translated", translated)
            else:
                self.scene.add_skeleton("translated", translated)
            self.scene.set_frame(self.session.params.frame)
        self.redraw_plots()

    def _sync_sliders(self) -> None:
        widget = self.sliders.get("order")
        if widget is not None:
            widget.GetRepresentation().SetMaximumValue(self._order_limit())
        widget = self.sliders.get("frame")
        if widget is not None:
            widget.GetRepresentation().SetMaximumValue(max(self.scene.n_frames - 1, 1))

    def redraw_plots(self, fast: bool = False) -> None:
        """Draw every plot for the current joint and frame.

        ``fast``: only the selected joint's alignment (one joint warped), without
        the trajectories' translated curve and the singular values.
        """
        if self.figure is None:
            return
        session, fig = self.session, self.figure
        joint, frame = session.joint, session.params.frame
        fig.clear()
        grid = fig.add_gridspec(6, 3, left=0.08, right=0.98, bottom=0.07, top=0.95, wspace=0.45, hspace=1.1)
        alignment = session.joint_alignment() if fast else session.alignment
        plots.plot_cost_matrix(alignment, joint, frame, fig.add_subplot(grid[0:4, 0]))
        plots.plot_cost_history(alignment, joint, fig.add_subplot(grid[4:6, 0]))
        ax_a = fig.add_subplot(grid[0:2, 1])
        plots.plot_scale_offset(alignment, joint, frame, (ax_a, fig.add_subplot(grid[2:4, 1], sharex=ax_a)))
        ax_s = fig.add_subplot(grid[4:6, 1])
        cached = session.is_cached("model")
        translated = session.translated if session.is_cached("translation") and not fast else None
        if cached and not fast:
            plots.plot_singular_values(session.model.models_, joint, ax_s)
        else:
            ax_s.set_axis_off()
            ax_s.text(0.5, 0.5, "identifying...", ha="center", va="center", transform=ax_s.transAxes)
        ax_x = fig.add_subplot(grid[0:2, 2])
        axes = (ax_x, fig.add_subplot(grid[2:4, 2], sharex=ax_x), fig.add_subplot(grid[4:6, 2], sharex=ax_x))
        plots.plot_trajectories(alignment, joint, translated, frame, axes)
        for ax in fig.axes:
            ax.tick_params(labelsize=6)
            ax.title.set_fontsize(7)
            ax.xaxis.label.set_fontsize(6)
            ax.yaxis.label.set_fontsize(6)
        markers = plots.frame_artists(fig)
        for artist in markers:
            artist.set_animated(True)
        canvas = fig.canvas
        canvas.draw()  # everything but the frame markers
        self._background = canvas.copy_from_bbox(fig.bbox)
        self._blit(markers)

    def _blit(self, markers: list) -> None:
        """Draw the frame markers over the saved background and push the image to the chart."""
        from matplotlib.backend_bases import DrawEvent

        fig = self.figure
        canvas = fig.canvas
        canvas.restore_region(self._background)
        for artist in markers:
            artist.axes.draw_artist(artist)
        canvas.callbacks.process("draw_event", DrawEvent("draw_event", canvas, canvas.get_renderer()))

    def render(self) -> None:
        """Redraw the window."""
        self.plotter.render()

    def screenshot(self, path: str | Path | None = None) -> np.ndarray:
        """The window's image, shape (H, W, 3); written as PNG to ``path`` when given."""
        image = np.asarray(self.plotter.screenshot(return_img=True))
        if path is not None:
            from PIL import Image

            from explorer.formats.atomic import atomic_write

            with atomic_write(Path(path), "wb") as fh:
                Image.fromarray(image).save(fh, format="PNG")
        return image

    def show(self) -> None:
        """Open the window and run its event loop until it is closed."""
        self.plotter.show(title="explorer")

    def close(self) -> None:
        """Stop observing the session and close the window."""
        self._stop()
        self.plotter.close()


def _wrap(text: str, width: int) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(text, width)) if text else ""


def open_window(
    adult, child, input=None, *, off_screen: bool | None = None, show: bool = True, **params
) -> ExplorerWindow:
    """Open the explorer on two (or three) motions or motion files.

    Parameters
    ----------
    adult, child, input
        :class:`~explorer.motion.motion.Motion` objects or paths (``.bvh``, ``.csv``).
    off_screen
        Render without a window.
    show
        Run the event loop (blocks until the window is closed).
    **params
        Session parameters (``order``, ``timing``, ``warp``, ...).

    Returns
    -------
    ExplorerWindow
    """
    from explorer.formats.io import load_motion

    def motion(x):
        return load_motion(x) if isinstance(x, (str, Path)) else x

    session = Session(motion(adult), motion(child), None if input is None else motion(input), **params)
    window = ExplorerWindow(session, off_screen=off_screen)
    if show:
        window.show()
    return window
