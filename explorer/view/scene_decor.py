"""What the front ends add to the 3D scene: a legend, recolouring, a camera that follows the walk.

A part of :class:`~explorer.view.scene.SkeletonScene` (a mixin); the off-screen renders
of :mod:`explorer.view.render` use none of it.
"""

from __future__ import annotations

import numpy as np

from explorer.view import theme as th

__all__ = ["SceneDecor"]


class SceneDecor:
    """Legend, colours and the following camera of :class:`~explorer.view.scene.SkeletonScene`."""

    def set_color(self, name: str, color: str) -> None:
        """Recolour a skeleton (bones, joints and trail)."""
        actor = self._get(name)
        actor.color = self._color(color, name)
        for a in actor.actors:
            a.prop.color = actor.color

    def set_legend(self, labels: dict[str, str] | None, size: tuple[float, float] = (0.42, 0.13)) -> None:
        """A legend in the lower right corner: one entry per skeleton named in ``labels``, in its colour.

        ``labels`` maps skeleton names to their text (``{"adult": "input adult: walk.bvh"}``);
        None removes the legend.
        """
        renderer = self._renderer
        if getattr(self, "_legend", None) is not None:
            renderer.remove_legend(render=False)
            self._legend = None
        if not labels:
            return
        entries = [
            [text, self._skeletons[name].color] for name, text in labels.items() if name in self._skeletons
        ]
        legend = renderer.add_legend(labels=entries, bcolor="white", border=False, face="rectangle", loc=None)
        legend.GetPositionCoordinate().SetCoordinateSystemToNormalizedViewport()
        legend.GetPosition2Coordinate().SetCoordinateSystemToNormalizedViewport()
        legend.SetPosition(0.99 - size[0], 0.01)
        legend.SetPosition2(size[0], size[1])
        legend.SetBackgroundOpacity(0.8)
        self._legend = legend

    @property
    def follow(self) -> bool:
        """The camera moves with the first skeleton's hips (horizontally); setting False keeps it there."""
        return self._follow

    @follow.setter
    def follow(self, value: bool) -> None:
        self._follow = bool(value)
        self._followed = None
        if self._follow and self._skeletons:  # close in on the skeletons, from the same side
            first = next(iter(self._skeletons.values()))
            centre = first.shown_positions()[first.motion.skeleton.hip_index].copy()
            spread = 0.0 if self._layout == "overlay" else self.spacing * (len(self._skeletons) - 1)
            centre += 0.5 * spread * self._left
            camera = self._renderer.camera
            direction = np.asarray(camera.position) - np.asarray(camera.focal_point)
            direction /= max(np.linalg.norm(direction), 1e-12)
            radius = 0.75 * max(a.motion.height for a in self._skeletons.values()) + 0.5 * spread
            distance = th.CAMERA_MARGIN * radius / np.sin(np.radians(camera.view_angle) / 2)
            camera.focal_point = tuple(centre)
            camera.position = tuple(centre + distance * direction)
            self._renderer.reset_camera_clipping_range()
        self._show()

    def _follow_camera(self) -> None:
        first = next(iter(self._skeletons.values()), None)
        if first is None:
            return
        hips = self._horizontal(first.shown_positions()[first.motion.skeleton.hip_index])
        if self._followed is not None:
            camera = self._renderer.camera
            shift = hips - self._followed
            camera.position = tuple(np.asarray(camera.position) + shift)
            camera.focal_point = tuple(np.asarray(camera.focal_point) + shift)
            self._renderer.reset_camera_clipping_range()
        self._followed = hips

    def set_highlight(self, joint: str | None, color: str = "#ff9900") -> None:
        """Mark ``joint`` (by name) on every skeleton that has it with a larger sphere; None removes it."""
        for actor, _ in self._highlights.values():
            self.plotter.remove_actor(actor, render=False)
        self._highlights = {}
        if joint is None:
            return
        from vtkmodules.vtkFiltersCore import vtkGlyph3D
        from vtkmodules.vtkFiltersSources import vtkSphereSource

        for name, skeleton in self._skeletons.items():
            names = skeleton.motion.skeleton.names
            if joint not in names:
                continue
            point = self._pv.PolyData(np.zeros((1, 3)))
            sphere = vtkSphereSource()
            sphere.SetRadius(2.2 * th.JOINT_RADIUS * max(float(skeleton.motion.height), 1e-9))
            sphere.SetThetaResolution(16)
            sphere.SetPhiResolution(12)
            glyph = vtkGlyph3D()
            glyph.SetInputData(point)
            glyph.SetSourceConnection(sphere.GetOutputPort())
            glyph.ScalingOff()
            actor = self.plotter.add_mesh(glyph, color=color, reset_camera=False, name=f"{name}/highlight")
            self._highlights[name] = (actor, (point, names.index(joint)))
        self._move_highlights()
        self.plotter.render()

    def _move_highlights(self) -> None:
        for name, (_, (point, j)) in self._highlights.items():
            skeleton = self._skeletons.get(name)
            if skeleton is not None:
                point.points[:] = skeleton.shown_positions()[j]
                point.Modified()
