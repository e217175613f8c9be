"""The standalone explorer window: 3D scene, sliders and plots in one PyVista window.

Layout: the left half holds the 3D scene (input adult green, training child red,
translated blue) with slider widgets under it for the frame, F (log10 of the
scale smoothness), G (log10 of the offset smoothness), the model order (0: chosen
from the data) and the joint; the right half holds the plots
(:mod:`explorer.view.plots`) in a ``pyvista.ChartMPL``.

Keys: ``space`` plays or pauses, ``Right``/``Left`` step one frame, ``j``/``J`` next
or previous joint.

Every control goes through the :class:`~explorer.session.Session`; the window
observes the session and redraws what a change touches, rendering once per
change: a frame moves the scene and blits the plot markers; a joint draws the
plots anew; F or G first shows the selected joint's warp (one joint aligned, the
alignment plots updated in place and blitted over the figure's saved background,
rendered at once), then the rest (full alignment, identification, translation,
trajectories, singular values); an order re-estimates the models from the kept
factorizations and updates the plots in place. A bad value (an order too high,
a file that does not load) is shown as a message at the bottom of the window and
the session keeps its last good state.

The plots are four layers of one matplotlib figure: a static background (axes,
labels, the trajectories and singular values), the axis objects (ticks, labels) of
the alignment view, its data (cost image, path, a and b, cost history; matplotlib
``animated`` artists) and the frame markers. A change redraws only its layer and
the ones above it; the view's axis limits are kept while the new data fit in
them, so a change of F or G usually redraws the data and the markers only. The
figure's pixels go to one VTK image that the chart shows; showing the view after
F or G renders the plots' side of the window only.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from matplotlib.axis import Axis
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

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
        self._plotted: tuple = ()
        self._view_artists: list = []
        self._view_axes: list = []
        self._static = self._ticks = self._background = None
        self._pixels: np.ndarray | None = None  # the chart's image, shared with VTK
        self._image = None
        if show_plots:
            self.plotter.subplot(0, 1)
            w, h = window_size
            self.figure = Figure(figsize=(w / 2 / 100, h / 100), dpi=100)
            self.chart = pv.ChartMPL(self.figure, size=(1.0, 1.0), loc=(0.0, 0.0), redraw_on_render=False)
            self.chart.background_color = "white"
            self.plotter.add_chart(self.chart)
            self.figure.canvas.mpl_connect("draw_event", self._on_draw)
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
    @contextmanager
    def _one_render(self) -> Iterator[None]:
        """Hold back the renders of the scene's updates; render once at the end."""
        if self.plotter.suppress_rendering:  # nested: the outer one renders
            yield
            return
        self.plotter.suppress_rendering = True
        try:
            yield
        finally:
            self.plotter.suppress_rendering = False
        self.render()

    def _on_change(self, change: Change) -> None:
        with self._one_render():
            p = self.session.params
            motions = bool(change.params & {"adult", "child", "input"})
            if motions:
                self.scene.update_motion("adult", self.session.input)
                self.scene.update_motion("child", self.session.child)
            if change.stages:
                if "alignment" in change.stages and not motions:
                    self.show_alignment_view()  # the selected joint's, before the rest is computed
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

    def _show_results(self) -> None:
        """Compute the translation (if needed) and show it with the plots."""
        with self._one_render():
            translated, problem = self.session.try_translated()
            if problem is not None:
                self.show_message(problem)
            if translated is not None:
                self.scene.show_motion("translated", translated)
                self.scene.set_frame(self.session.params.frame)
            self.update_plots()

    def _sync_sliders(self) -> None:
        widget = self.sliders.get("order")
        if widget is not None:
            widget.GetRepresentation().SetMaximumValue(self._order_limit())
        widget = self.sliders.get("frame")
        if widget is not None:
            widget.GetRepresentation().SetMaximumValue(max(self.scene.n_frames - 1, 1))

    def _plot_key(self) -> tuple:
        s = self.session
        return (s.joint, s.params.warp, s.adult, s.child)

    def _is_plotted(self) -> bool:
        """True when the plots drawn show the current joint, warp mode and training pair."""
        if not self._plotted:
            return False
        joint, warp, adult, child = self._plotted
        s = self.session
        return joint == s.joint and warp == s.params.warp and adult is s.adult and child is s.child

    def redraw_plots(self, fast: bool = False) -> None:
        """Draw every plot anew for the current joint and frame (new axes and artists).

        ``fast``: only the selected joint's alignment (one joint warped), without
        the trajectories' translated curve and the singular values.
        """
        if self.figure is None:
            return
        session, fig = self.session, self.figure
        joint, frame = session.joint, session.params.frame
        fig.clear()
        grid = fig.add_gridspec(6, 3, left=0.08, right=0.98, bottom=0.07, top=0.95, wspace=0.6, hspace=1.1)
        alignment = session.joint_alignment() if fast else session.alignment
        self._cost_ax = plots.plot_cost_matrix(alignment, joint, frame, fig.add_subplot(grid[0:4, 0]))
        self._history_ax = plots.plot_cost_history(alignment, joint, fig.add_subplot(grid[4:6, 0]))
        ax_a = fig.add_subplot(grid[0:2, 1])
        self._ab_axes = (ax_a, fig.add_subplot(grid[2:4, 1], sharex=ax_a))
        plots.plot_scale_offset(alignment, joint, frame, self._ab_axes)
        view_axes = set(fig.axes)
        self._sv_ax = fig.add_subplot(grid[4:6, 1])
        cached = session.is_cached("model")
        translated = session.translated if session.is_cached("translation") and not fast else None
        if cached and not fast:
            plots.plot_singular_values(session.model.models_, joint, self._sv_ax)
        else:
            self._sv_ax.set_axis_off()
            self._sv_ax.text(
                0.5, 0.5, "identifying...", ha="center", va="center", transform=self._sv_ax.transAxes
            )
        ax_x = fig.add_subplot(grid[0:2, 2])
        axes = (ax_x, fig.add_subplot(grid[2:4, 2], sharex=ax_x), fig.add_subplot(grid[4:6, 2], sharex=ax_x))
        self._trajectory_axes = plots.plot_trajectories(alignment, joint, translated, frame, axes)
        for ax in fig.axes:
            ax.tick_params(labelsize=6)
            ax.title.set_fontsize(7)
            ax.xaxis.label.set_fontsize(6)
            ax.yaxis.label.set_fontsize(6)
        for artist in plots.frame_artists(fig):
            artist.set_animated(True)
        # the view's axis objects are a layer of their own, drawn again only when their
        # limits move (the updates keep them while the data fit)
        self._view_artists, self._view_axes = [], []
        for artist in plots.data_artists(fig):
            if artist.axes not in view_axes:
                continue
            artist.set_animated(True)
            if isinstance(artist, Axis):
                artist.set_major_locator(MaxNLocator(nbins=4, integer=artist is self._history_ax.xaxis))
                self._view_axes.append(artist)
            else:
                self._view_artists.append(artist)
        self._plotted = self._plot_key()
        fig.canvas.draw()  # the static layer; _on_draw draws the others over it

    def update_plots(self, fast: bool = False) -> None:
        """Show the session's current results in the plots drawn, without new axes or artists.

        ``fast``: only the alignment view, from the selected joint's alignment (one
        joint warped), blitted over the saved background (the trajectories and
        singular values wait for the full update). Otherwise every plot from the
        full alignment and the fitted models, and a full draw of the figure. Draws
        anew (:meth:`redraw_plots`) when the joint, the warp mode or a training motion
        changed since the last drawing.
        """
        if self.figure is None:
            return
        if not self._is_plotted():
            self.redraw_plots(fast=fast)
            return
        session = self.session
        joint, frame = session.joint, session.params.frame
        alignment = session.joint_alignment() if fast else session.alignment
        try:
            changed = plots.update_cost_matrix(self._cost_ax, alignment, joint, frame)
            changed += plots.update_cost_history(self._history_ax, alignment, joint, keep_limits=True)
            changed += plots.update_scale_offset(self._ab_axes, alignment, joint, frame, keep_limits=True)
            if not fast:
                translated = session.translated if session.is_cached("translation") else None
                plots.update_trajectories(
                    self._trajectory_axes, alignment, joint, translated, keep_limits=True
                )
                if session.is_cached("model"):
                    self._update_singular_values(session.model.models_, joint)
        except ExplorerError:  # results of another shape: draw anew
            self.redraw_plots(fast=fast)
            return
        if not fast:
            self.figure.canvas.draw()
        elif any(isinstance(artist, Axis) for artist in changed):
            self._draw_ticks()  # new limits
            self._compose()
        else:
            self._compose()  # limits kept: only the data are drawn

    def _update_singular_values(self, models, joint: str) -> None:
        ax = self._sv_ax
        fresh = not ax.axison  # "identifying...": update_singular_values makes the plot
        plots.update_singular_values(ax, models, joint)
        if fresh:
            ax.tick_params(labelsize=6)
            ax.title.set_fontsize(7)
            ax.xaxis.label.set_fontsize(6)
            ax.yaxis.label.set_fontsize(6)

    def _on_draw(self, _event) -> None:
        """After a full draw (ours, or the chart's on a resize): keep it as the static layer, add the rest."""
        self._static = self.figure.canvas.copy_from_bbox(self.figure.bbox)
        self._draw_ticks()
        self._compose()

    def _layer(self, base, artists) -> object:
        """``artists`` drawn over the saved layer ``base``, saved as a new layer."""
        canvas = self.figure.canvas
        canvas.restore_region(base)
        for artist in artists:
            artist.axes.draw_artist(artist)
        return canvas.copy_from_bbox(self.figure.bbox)

    def _draw_ticks(self) -> None:
        """The alignment view's axis objects (ticks, labels) over the static layer, kept as the next layer."""
        self._ticks = self._layer(self._static, self._view_axes)

    def _compose(self) -> None:
        """The alignment view's data over the ticks layer, then the frame markers; push to the chart."""
        self._background = self._layer(self._ticks, self._view_artists)
        self._blit(plots.frame_artists(self.figure))

    def _blit(self, markers: list) -> None:
        """Draw the frame markers over the saved background and push the image to the chart."""
        canvas = self.figure.canvas
        canvas.restore_region(self._background)
        for artist in markers:
            artist.axes.draw_artist(artist)
        self._push()

    def _push(self) -> None:
        """Copy the figure's pixels into the chart's image (one VTK image, kept and reused)."""
        pixels = np.asarray(self.figure.canvas.buffer_rgba())
        if self._pixels is None or self._pixels.shape != pixels.shape:
            from vtkmodules.util.numpy_support import numpy_to_vtk
            from vtkmodules.vtkCommonDataModel import vtkImageData

            height, width = pixels.shape[:2]
            self._pixels = np.zeros(pixels.shape, dtype=np.uint8)
            image = vtkImageData()
            image.SetDimensions(width, height, 1)
            image.GetPointData().SetScalars(numpy_to_vtk(self._pixels.reshape(-1, 4), deep=False))
            self._image = image
        np.copyto(self._pixels, pixels[::-1])  # VTK's rows go up
        self._image.GetPointData().GetScalars().Modified()
        self._image.Modified()
        if self.chart.GetImage() is not self._image:
            self.chart.SetImage(self._image)

    def render(self) -> None:
        """Redraw the window."""
        self.plotter.render()

    def show_alignment_view(self) -> None:
        """Update the selected joint's alignment view (:meth:`update_plots` with ``fast``) and
        show it at once, even inside a held render.

        Only the plots' side is rendered: the scene keeps the image of the last render
        (VTK renders into a framebuffer of its own, which keeps it), so call it only
        while nothing changed in the scene since then, as on a change of F or G.
        """
        self.update_plots(fast=True)
        if self.figure is None:
            return
        scene = self.plotter.renderers[0]
        held = self.plotter.suppress_rendering
        self.plotter.suppress_rendering = False
        scene.DrawOff()
        try:
            self.render()
        finally:
            scene.DrawOn()
            self.plotter.suppress_rendering = held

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
