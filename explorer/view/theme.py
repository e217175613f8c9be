"""The pinned look of the 3D scene: colors, window size, theme and camera direction.

Everything that decides what a rendered image looks like lives here, so that an
off-screen render is the same on every run: a fixed window size, a white
background, no anti-aliasing (no multi-sampling differences between drivers), the
default light kit and flat colors.

Colors follow the poster's figure: the adult is green, the child red and the
translated motion blue; one colour per role across the scene and the plots (the
training adult green, an input adult other than it purple).
"""

from __future__ import annotations

import os
from typing import Literal, get_args

__all__ = [
    "ADULT_COLOR",
    "CHILD_COLOR",
    "TRANSLATED_COLOR",
    "INPUT_COLOR",
    "ROLE_COLORS",
    "ORDER_COLORS",
    "GROUND_COLOR",
    "TRAIL_WIDTH",
    "BONE_RADIUS",
    "JOINT_RADIUS",
    "WINDOW_SIZE",
    "CAMERA_AZIMUTH",
    "CAMERA_ELEVATION",
    "CAMERA_FILL",
    "FOLLOW_SMOOTHING",
    "FOLLOW_TRAVEL",
    "SIDE_BY_SIDE_SPACING",
    "Layout",
    "LAYOUTS",
    "make_theme",
    "import_pyvista",
    "text_actor",
]

ADULT_COLOR = "#2ca02c"
"""Green: the adult (input) motion."""
CHILD_COLOR = "#d62728"
"""Red: the child (output) motion."""
TRANSLATED_COLOR = "#1f5fd6"
"""Blue: the translated motion."""
INPUT_COLOR = "#9467bd"
"""Purple: an input adult other than the training adult (green in the scene and the plots)."""
ROLE_COLORS = {"adult": ADULT_COLOR, "child": CHILD_COLOR, "translated": TRANSLATED_COLOR}
"""The color of a skeleton whose name is one of these roles."""
ORDER_COLORS = (ADULT_COLOR, CHILD_COLOR, TRANSLATED_COLOR, "#ff7f0e", "#9467bd", "#8c564b", "#e377c2")
"""Colors by order of addition: adult green, child red, translated blue, then others."""
GROUND_COLOR = "#d9d9d9"
TRAIL_WIDTH = 3.0
"""Line width of a joint trail, in pixels."""
BONE_RADIUS = 0.012
"""Tube radius of a bone, as a fraction of the skeleton's standing height."""
JOINT_RADIUS = 0.022
"""Sphere radius of a joint, as a fraction of the skeleton's standing height."""
WINDOW_SIZE = (640, 480)
"""Default (width, height) of the render window in pixels."""
CAMERA_AZIMUTH = 30.0
"""Degrees the camera is turned from the first skeleton's facing direction towards its left."""
CAMERA_ELEVATION = 15.0
"""Degrees the camera looks down from the horizontal."""
CAMERA_FILL = 0.92
"""The fraction of the view's half-height (and half-width) the farthest body joint may reach."""
FOLLOW_SMOOTHING = 0.25
"""Seconds the bodies' centre is averaged over when the camera follows them."""
FOLLOW_TRAVEL = 0.5
"""The camera follows the bodies when their centre travels further than this many times the
tallest body's height (a still camera framing a longer travel shows the bodies at less than
half the view's height: the sample jump travels 0.99 of its height)."""
SIDE_BY_SIDE_SPACING = 0.8
"""Default distance between skeletons side by side, as a fraction of the tallest height."""
Layout = Literal["overlay", "side-by-side"]
LAYOUTS: tuple[str, ...] = get_args(Layout)
"""How several skeletons are placed: on top of each other or side by side."""

_INSTALL_HINT = "the 3D view needs PyVista: pip install 'pyvista>=0.43'"


def import_pyvista():
    """Import PyVista for off-screen-capable rendering, with an install hint.

    Sets ``VTK_DEFAULT_OPENGL_WINDOW`` to EGL first (unless already set) when there
    is no X display, so that a headless machine does not print an X warning.

    Returns
    -------
    module
        The ``pyvista`` module.
    """
    if not os.environ.get("DISPLAY"):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    try:
        import pyvista
    except ImportError as exc:  # pragma: no cover - pyvista is a dependency
        raise ImportError(_INSTALL_HINT) from exc
    return pyvista


def make_theme(window_size: tuple[int, int] = WINDOW_SIZE):
    """A fresh pinned PyVista theme (the global theme is never touched).

    Parameters
    ----------
    window_size
        (width, height) in pixels.

    Returns
    -------
    pyvista.plotting.themes.Theme
        White background, black text, no anti-aliasing, light kit lighting.

    Examples
    --------
    >>> theme = make_theme((320, 240))
    >>> theme.window_size
    [320, 240]
    """
    pv = import_pyvista()
    theme = pv.themes.Theme()
    theme.background = "white"
    theme.font.color = "black"
    theme.font.family = "arial"
    theme.font.size = 12
    theme.window_size = [int(window_size[0]), int(window_size[1])]
    theme.anti_aliasing = None
    theme.multi_samples = 0
    theme.smooth_shading = False
    theme.lighting = "light kit"
    theme.show_edges = False
    theme.render_points_as_spheres = False
    theme.render_lines_as_tubes = False
    return theme


def text_actor(renderer, position, justify: str, vertical: str, size: int, color: str):
    """A text actor at ``position`` (normalized viewport coordinates), justified there, empty.

    A plain ``vtkTextActor`` of a fixed font size: setting its text costs one glyph
    rasterization at the next render (a ``vtkCornerAnnotation`` fits its font to the
    viewport at each change: 25 ms per frame label measured).
    """
    from vtkmodules.vtkRenderingCore import vtkTextActor

    pv = import_pyvista()
    actor = vtkTextActor()
    actor.GetPositionCoordinate().SetCoordinateSystemToNormalizedViewport()
    actor.SetPosition(*position)
    prop = actor.GetTextProperty()
    getattr(prop, f"SetJustificationTo{justify.capitalize()}")()
    getattr(prop, f"SetVerticalJustificationTo{vertical.capitalize()}")()
    prop.SetFontSize(int(size))
    prop.SetFontFamilyToArial()
    prop.SetColor(pv.Color(color).float_rgb)
    actor.SetInput("")
    renderer.AddViewProp(actor)
    return actor
