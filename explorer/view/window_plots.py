"""The explorer window's plots side: one matplotlib figure in layers, blitted into a VTK chart.

The plots are four layers of one matplotlib figure: a static background (axes,
labels, the trajectories and singular values), the axis objects (ticks, labels) of
the alignment view, its data (cost image, path, a and b, cost history; matplotlib
``animated`` artists) and the frame markers. A change redraws only its layer and
the ones above it; the view's axis limits are kept while the new data fit in
them, so a change of F or G usually redraws the data and the markers only. The
worker's results come in steps (:meth:`PlotsSide.update_steps`): each other plot is
drawn alone into the static layer over its cleared box, never the whole figure. The
figure's pixels go to one VTK image that the chart shows.

:class:`PlotsSide` is a part of :class:`~explorer.view.window.ExplorerWindow` (a
mixin): it uses the window's ``session``, ``figure`` and ``chart``.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axis import Axis
from matplotlib.ticker import MaxNLocator
from matplotlib.transforms import Bbox

from explorer.errors import ExplorerError
from explorer.view import plots

__all__ = ["PlotsSide", "SMALL_TEXT", "TICKS_PER_STEP"]

TICKS_PER_STEP = 1
"""Axis objects of the alignment view drawn per step of :meth:`PlotsSide.view_steps` (3 per
step made the longest event-loop block of an F change 157-201 ms on the idle machine, one
133-154 ms: a new axis' tick labels are rendered glyph by glyph)."""
SMALL_TEXT = 0.6
"""Below this font scale (the window's height over 760 pixels) the plots show no legends."""


class PlotsSide:
    """The plots of :class:`~explorer.view.window.ExplorerWindow` (drawing, layers, blitting)."""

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
        fig.set_layout_engine("constrained", w_pad=0.04, h_pad=0.04, wspace=0.04, hspace=0.02)
        alignment = session.joint_alignment() if fast else session.alignment
        models = session.model.models_ if session.is_cached("model") and not fast else None
        translated = session.translated if session.is_cached("translation") and not fast else None
        shown = plots.plot_results(fig, alignment, joint, frame, models, translated, waiting="identifying...")
        self._cost_ax, self._history_ax, self._ab_axes = shown.cost, shown.history, shown.scale_offset
        self._sv_ax, self._trajectory_axes = shown.singular_values, shown.trajectories
        view_axes = set(fig.axes[: fig.axes.index(shown.singular_values)])  # the history's twin too
        for ax in fig.axes:
            self._style(ax)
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
            moved = self._update_view(alignment, joint, frame)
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
        elif moved:
            self._draw_ticks()  # new limits
            self._compose()
        else:
            self._compose()  # limits kept: only the data are drawn

    def update_steps(self):
        """The full update of :meth:`update_plots` in short steps (a generator: one step per timer tick).

        The alignment view first (its ticks layer, then its data), then each trajectory
        plot and the singular values, each drawn alone into the static layer: its room
        (its tight box as last drawn: the old tick labels, wherever the new ones go) is
        cleared, the axes drawn, and the room of the old and new boxes copied into the
        layers above, instead of one draw of the whole figure. Each axes' box is
        measured in a step of its own, after it is drawn, for the next update.
        """
        if self.figure is None:
            return
        if not self._is_plotted():
            self.redraw_plots()
            return
        session = self.session
        joint = session.joint
        steps = [*self._trajectory_axes, self._sv_ax]
        view = [ax for ax in self.figure.axes if ax not in steps]
        for ax in (*steps, *view):  # the boxes as drawn, before the data change (after a full draw)
            if ax not in self._rooms:
                self._rooms[ax] = self._room(ax)
                yield
        yield from self.view_steps(session.alignment)
        yield
        translated = session.translated if session.is_cached("translation") else None
        try:
            plots.update_trajectories(
                self._trajectory_axes, session.alignment, joint, translated, keep_limits=True
            )
        except ExplorerError:
            self.redraw_plots()
            return
        # the first singular values (the axes said "identifying...") need room the layout did
        # not give them: one full draw lays the figure out again, once
        fresh = session.is_cached("model") and not self._sv_ax.axison
        if session.is_cached("model"):
            self._update_singular_values(session.model.models_, joint)
        if fresh:
            for ax in steps:
                self._style(ax)
            self.figure.canvas.draw()
            return
        if not session.is_cached("model"):
            steps.remove(self._sv_ax)
        crowded = False
        for ax in steps:
            self._style(ax)  # a translated curve may have brought a new legend
            old = self._redraw_axes(ax)
            yield
            new = self._rooms[ax] = self._room(ax)
            self._lift(Bbox.union([old, new]))
            crowded = crowded or self._crowds(ax, old) or self._crowds(ax, new)
            yield
        if crowded:  # new tick labels wider than the layout made room for: lay the figure out again
            self.figure.canvas.draw()

    def _crowds(self, ax, box) -> bool:
        """True when ``box`` (``ax``'s) reaches into another plot's box (as each was last measured)."""
        for other, room in self._rooms.items():
            if other is ax or tuple(np.round(other.get_position().bounds, 3)) == tuple(
                np.round(ax.get_position().bounds, 3)
            ):  # a twin shares the place
                continue
            overlap = Bbox.intersection(box, room)
            if overlap is not None and overlap.width * overlap.height > 1.0:
                return True
        return False

    def view_steps(self, alignment, fast: bool = False):
        """The alignment view from ``alignment`` in short steps (a generator): the data set,
        the ticks layer a few axis objects per step when the limits moved, then the data
        over it (pushed to the chart; render after the last step). ``fast``: the alignment
        is the selected joint's only (drawn anew, if need be, without the other results)."""
        if self.figure is None:
            return
        session = self.session
        if not self._is_plotted():
            self.redraw_plots(fast=fast)
            return
        try:
            moved = self._update_view(alignment, session.joint, session.params.frame)
        except ExplorerError:  # results of another shape: draw anew
            self.redraw_plots(fast=fast)
            return
        if moved:  # new limits: the ticks layer, then the data over it
            layer, axes = self._static, self._view_axes
            for start in range(0, len(axes), TICKS_PER_STEP):
                yield
                layer = self._layer(layer, axes[start : start + TICKS_PER_STEP])
            self._ticks = layer
        yield
        self._compose()

    def _update_view(self, alignment, joint: str, frame: int) -> bool:
        """The alignment view's artists from ``alignment``; True when an axis' limits moved."""
        changed = plots.update_cost_matrix(self._cost_ax, alignment, joint, frame)
        changed += plots.update_cost_history(self._history_ax, alignment, joint, keep_limits=True)
        changed += plots.update_scale_offset(self._ab_axes, alignment, joint, frame, keep_limits=True)
        return any(isinstance(artist, Axis) for artist in changed)

    def _room(self, ax):
        """``ax``'s box in the figure as drawn now (its tick labels and titles), in whole pixels."""
        tight = ax.get_tightbbox(self.figure.canvas.get_renderer())
        box = Bbox.intersection(tight.padded(2), self.figure.bbox)
        if box is None:
            return Bbox.from_extents(0, 0, 0, 0)
        return Bbox.from_extents(
            np.floor(box.x0), np.floor(box.y0), np.ceil(box.x1), np.ceil(box.y1)
        )  # fmt: skip

    def _redraw_axes(self, ax):
        """Draw ``ax`` again into the static layer (its room cleared); returns the room.

        The room's pixels are cleared as a full draw clears the figure (the chart's
        figure is transparent: a patch of its colour would clear nothing), its patch
        drawn there, then ``ax``. The layers above (the alignment view's ticks and
        data) take the new pixels in :meth:`_lift`, once the new box is known.
        """
        from matplotlib.patches import Rectangle
        from matplotlib.transforms import IdentityTransform

        fig = self.figure
        canvas = fig.canvas
        renderer = canvas.get_renderer()
        box = self._rooms.pop(ax, None) or self._room(ax)  # measured again once drawn
        canvas.restore_region(self._static)
        height = int(round(fig.bbox.height))
        pixels = np.asarray(renderer.buffer_rgba())
        pixels[height - int(box.y1) : height - int(box.y0), int(box.x0) : int(box.x1)] = _blank_pixel()
        patch = Rectangle(
            (box.x0, box.y0), box.width, box.height, transform=IdentityTransform(),
            facecolor=fig.get_facecolor(), edgecolor="none",
        )  # fmt: skip
        patch.set_figure(fig)
        patch.draw(renderer)
        ax.draw(renderer)
        self._static = canvas.copy_from_bbox(fig.bbox)
        return box

    def _lift(self, box) -> None:
        """Copy the static layer's pixels in ``box`` into the layers above; blit the markers, push."""
        canvas = self.figure.canvas
        height = self.figure.bbox.height
        extents = (box.x0, height - box.y1, box.x1, height - box.y0)  # the regions' rows go down
        for name in ("_ticks", "_background"):
            canvas.restore_region(getattr(self, name))
            canvas.restore_region(self._static, bbox=extents, xy=(0, 0))
            setattr(self, name, canvas.copy_from_bbox(self.figure.bbox))
        self._blit(plots.frame_artists(self.figure))

    def _style(self, ax) -> None:
        """Font sizes of one axes, grown with the window (``font_scale``)."""
        k = getattr(self, "font_scale", 1.0)
        ax.tick_params(labelsize=6 * k)
        ax.title.set_fontsize(7 * k)
        ax.xaxis.label.set_fontsize(6 * k)
        ax.yaxis.label.set_fontsize(6 * k)
        legend = ax.get_legend()
        if legend is not None:
            # in a small window (below SMALL_TEXT) the legends are too small to read, and the
            # room they ask makes the constrained layout give up (axes collapsed): none
            legend.set_visible(k >= SMALL_TEXT)
            for text in legend.get_texts():
                text.set_fontsize(5.5 * k)
            legend.handlelength = 1.2
            legend.columnspacing = 0.8
        for text in ax.texts:
            text.set_fontsize(6.5 * k)

    def _update_singular_values(self, models, joint: str) -> None:
        ax = self._sv_ax
        fresh = not ax.axison  # "identifying...": update_singular_values makes the plot
        plots.update_singular_values(ax, models, joint)
        if fresh:
            self._style(ax)

    def _on_draw(self, _event) -> None:
        """After a full draw (ours, or the chart's on a resize): keep it as the static layer, add the rest."""
        self._static = self.figure.canvas.copy_from_bbox(self.figure.bbox)
        self._rooms = {}  # the layout may have moved every axes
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
        self._pushed = True
        if self.chart.GetImage() is not self._image:
            self.chart.SetImage(self._image)


def _blank_pixel() -> np.ndarray:
    """The RGBA value of a pixel of a cleared Agg canvas (what a full draw starts from)."""
    from matplotlib.backends.backend_agg import RendererAgg

    renderer = RendererAgg(1, 1, 72)
    renderer.clear()
    return np.asarray(renderer.buffer_rgba())[0, 0].copy()
