"""The camera of the 3D scene: it frames the bodies, and follows them where they travel.

One framing for the render, the window and the notebook panel
(:meth:`SceneCamera.reset_camera`): the camera looks at the bodies from the first skeleton's
front (:data:`~explorer.view.theme.CAMERA_AZIMUTH`, :data:`~explorer.view.theme.CAMERA_ELEVATION`),
as close as lets every body joint of every frame stay within
:data:`~explorer.view.theme.CAMERA_FILL` of the view's half-height and half-width. A motion
that stays within :data:`~explorer.view.theme.FOLLOW_TRAVEL` of its body's height is framed
whole, the camera still; one that travels further is followed: the focal point goes with the
bodies' centre (smoothed over :data:`~explorer.view.theme.FOLLOW_SMOOTHING` seconds), at one
distance for the whole clip.
"""

from __future__ import annotations

import numpy as np

from explorer.view import theme as th

__all__ = ["SceneCamera", "fit_distance", "smooth_track"]


def fit_distance(
    points: np.ndarray,
    focals: np.ndarray,
    direction: np.ndarray,
    up: np.ndarray,
    view_angle: float,
    aspect: float,
    fill: float,
    radii: np.ndarray | float = 0.0,
) -> float:
    """The least distance from the focal points at which every point is inside the framed part of the view.

    Parameters
    ----------
    points
        Positions, shape (T, P, 3): P points at each of T frames.
    focals
        The focal point at each frame, shape (T, 3).
    direction
        Unit vector from the focal point towards the camera.
    up
        The view's up direction (made orthogonal to ``direction``).
    view_angle
        The camera's vertical view angle in degrees.
    aspect
        The view's width over its height.
    fill
        The fraction of the view's half-height (and half-width) the farthest point may reach.
    radii
        The size of each point (P,) or of all: a sphere's edge must fit, not only its centre.

    Examples
    --------
    >>> points = np.array([[[0.0, -1, 0], [0, 1, 0]]])  # two points 2 apart vertically
    >>> d = fit_distance(points, np.zeros((1, 3)), np.array([0, 0, 1.0]), np.array([0, 1.0, 0]), 90, 1, 1.0)
    >>> round(d, 6)  # at 90 degrees the half-height at distance 1 is 1
    1.0
    """
    up = up - np.dot(up, direction) * direction
    up = up / np.linalg.norm(up)
    right = np.cross(up, direction)
    q = points - focals[:, None, :]
    x, y, z = np.abs(q @ right) + radii, np.abs(q @ up) + radii, q @ direction
    tan_v = np.tan(np.radians(view_angle) / 2) * fill
    need = z + np.maximum(y / tan_v, x / (tan_v * aspect))
    return max(float(need.max(initial=0.0)), 1e-9)


def smooth_track(centres: np.ndarray, width: int) -> np.ndarray:
    """Moving average of ``centres`` (T, 3) over ``width`` frames, the ends held.

    Examples
    --------
    >>> smooth_track(np.array([[0.0], [0], [3], [3], [3]]), 3).ravel().tolist()
    [0.0, 1.0, 2.0, 3.0, 3.0]
    """
    width = int(max(1, min(width, centres.shape[0])))
    before = (width - 1) // 2
    padded = np.concatenate(
        [np.repeat(centres[:1], before, 0), centres, np.repeat(centres[-1:], width - 1 - before, 0)]
    )
    sums = np.cumsum(np.concatenate([np.zeros_like(centres[:1]), padded]), axis=0)
    return (sums[width:] - sums[:-width]) / width


class SceneCamera:
    """The framing and the following camera of :class:`~explorer.view.scene.SkeletonScene` (a mixin)."""

    MAX_FIT_FRAMES = 1000
    """Frames the distance is fitted on, at the most (evenly spaced over a longer clip)."""

    def reset_camera(self) -> None:
        """Frame the bodies of the shown motions from the first skeleton's front.

        The camera follows them (:attr:`follow`) when their centre travels further than
        :data:`~explorer.view.theme.FOLLOW_TRAVEL` times the tallest body's height; it is still
        otherwise, framing every frame at once.
        """
        if not self._skeletons:
            return
        travel = float(np.linalg.norm(np.ptp(self._track, axis=0)))
        travels = travel > th.FOLLOW_TRAVEL * self._body_height()
        self._place_camera(following=travels)
        self._follow = travels

    @property
    def follow(self) -> bool:
        """The camera goes with the bodies' centre; setting False keeps it where it is.

        :meth:`reset_camera` sets it on for motions that travel further than
        :data:`~explorer.view.theme.FOLLOW_TRAVEL` of the body's height.
        """
        return self._follow

    @follow.setter
    def follow(self, value: bool) -> None:
        self._follow = bool(value)
        if self._follow and self._skeletons:  # close in on the bodies, from the same side
            self._place_camera(following=True)
        self._show()

    def _body_height(self) -> float:
        return max(float(a.motion.height) for a in self._skeletons.values())

    def _body_points(self, frames: np.ndarray) -> list[np.ndarray]:
        """Each skeleton's body joints at scene frames ``frames`` (a shorter motion holds its last pose)."""
        return [
            a.points[np.minimum(frames, a.n_frames - 1)][:, a.body] + a.offset
            for a in self._skeletons.values()
        ]

    def _measure_bodies(self) -> None:
        """The bodies' centre (the middle of their bounds) at each scene frame, smoothed, shape (T, 3),
        and the middle of their bounds over all frames."""
        points = self._body_points(np.arange(self.n_frames))
        lo = np.min([p.min(axis=1) for p in points], axis=0)
        hi = np.max([p.max(axis=1) for p in points], axis=0)
        fps = next(iter(self._skeletons.values())).motion.fps
        self._track = smooth_track((lo + hi) / 2, round(th.FOLLOW_SMOOTHING * fps))
        self._centre = (lo.min(axis=0) + hi.max(axis=0)) / 2

    def _scene_frame(self) -> int:
        first = next(iter(self._skeletons.values()))
        t = self._frame if self._time is None else int(round(self._time * first.motion.fps))
        return min(t, self.n_frames - 1)

    def _camera_direction(self) -> np.ndarray:
        az, el = np.radians(th.CAMERA_AZIMUTH), np.radians(th.CAMERA_ELEVATION)
        up = np.zeros(3)
        up[self._up] = 1.0
        horizontal = np.cos(az) * self._forward + np.sin(az) * self._left
        return np.cos(el) * horizontal + np.sin(el) * up

    def _place_camera(self, following: bool) -> None:
        """Look at the bodies at the shown frame (``following``) or at all of them, as close as fits."""
        track = self._track if following else np.broadcast_to(self._centre, self._track.shape)
        frames = np.unique(np.linspace(0, track.shape[0] - 1, self.MAX_FIT_FRAMES).round().astype(int))
        up = np.zeros(3)
        up[self._up] = 1.0
        direction = self._camera_direction()
        w, h = self.plotter.window_size
        x0, y0, x1, y1 = self._renderer.GetViewport()
        aspect = (x1 - x0) * w / max((y1 - y0) * h, 1e-9)
        angle = self._renderer.camera.view_angle
        points = np.concatenate(self._body_points(frames), axis=1)
        radii = np.concatenate(
            [np.full(a.body.size, th.JOINT_RADIUS * float(a.motion.height)) for a in self._skeletons.values()]
        )
        distance = fit_distance(points, track[frames], direction, up, angle, aspect, th.CAMERA_FILL, radii)
        focal = track[self._scene_frame()]
        self._renderer.camera_position = [tuple(focal + distance * direction), tuple(focal), tuple(up)]
        self._renderer.reset_camera_clipping_range()
        self._followed = focal.copy()

    def _follow_camera(self) -> None:
        """Move the camera (as the user left it) by what the bodies' centre moved since the last frame."""
        if not self._skeletons or self._followed is None:
            return
        centre = self._track[min(self._scene_frame(), self._track.shape[0] - 1)]
        shift = centre - self._followed
        if np.any(shift):
            camera = self._renderer.camera
            camera.position = tuple(np.asarray(camera.position) + shift)
            camera.focal_point = tuple(np.asarray(camera.focal_point) + shift)
            self._renderer.reset_camera_clipping_range()
        self._followed = centre.copy()
