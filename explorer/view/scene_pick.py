"""Which joint of which skeleton is under a pixel of the 3D scene (click-to-pick).

A VTK cell picker cast from the pixel through the scene, restricted to the joints'
sphere glyphs (the bones, the ground and the highlight do not stop it); the joint
of the skeleton hit that lies nearest the picked point is the answer.
"""

from __future__ import annotations

import numpy as np

__all__ = ["pick_joint", "joint_pixel", "PICK_TOLERANCE"]

PICK_TOLERANCE = 0.005
"""The picker's tolerance, a fraction of the window's diagonal."""


def pick_joint(scene, x: float, y: float) -> tuple[str, int] | None:
    """The skeleton and joint under display pixel ``(x, y)`` of ``scene``'s renderer.

    Parameters
    ----------
    scene
        A :class:`~explorer.view.scene.SkeletonScene`.
    x, y
        Display coordinates (pixels from the window's lower left corner, as VTK's
        events give them).

    Returns
    -------
    (str, int) or None
        The skeleton's name in the scene and the joint's index in its skeleton;
        None when no joint is there (or the pixel is outside the scene).
    """
    from vtkmodules.vtkRenderingCore import vtkCellPicker

    renderer = scene._renderer
    if not renderer.IsInViewport(int(x), int(y)):
        return None
    picker = vtkCellPicker()
    picker.SetTolerance(PICK_TOLERANCE)
    picker.PickFromListOn()
    for skeleton in scene.skeletons.values():
        picker.AddPickList(skeleton.joint_actor)
    if not picker.Pick(float(x), float(y), 0.0, renderer):
        return None
    hit = picker.GetActor()
    skeleton = next((a for a in scene.skeletons.values() if a.joint_actor is hit), None)
    if skeleton is None:
        return None
    point = np.asarray(picker.GetPickPosition())
    joint = int(np.argmin(np.linalg.norm(skeleton.shown_positions() - point, axis=1)))
    return skeleton.name, joint


def joint_pixel(scene, name: str, joint: int) -> tuple[float, float]:
    """The display pixel where joint ``joint`` of skeleton ``name`` is drawn (its centre)."""
    renderer = scene._renderer
    point = scene.skeletons[name].shown_positions()[joint]
    renderer.SetWorldPoint(*point, 1.0)
    renderer.WorldToDisplay()
    x, y, _ = renderer.GetDisplayPoint()
    return float(x), float(y)
