"""The visual explorer's front end (PyVista 3D scene, off-screen rendering).

Importing this package is light: PyVista is imported only when a name below is
first used (``from explorer.view import SkeletonScene``) or a submodule is imported.
The back end never imports this package.
"""

from __future__ import annotations

import importlib

__all__ = ["SkeletonScene", "SkeletonActor", "render_frame", "render_gif", "build_scene"]

_LAZY = {
    "SkeletonScene": "explorer.view.scene",
    "SkeletonActor": "explorer.view.scene",
    "render_frame": "explorer.view.render",
    "render_gif": "explorer.view.render",
    "build_scene": "explorer.view.render",
}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'explorer.view' has no attribute {name!r}")
