"""explorer: adult motion capture to child-like motion, with a visual explorer.

The package is layered; data flows one way::

    formats -> motion -> align -> style -> (evaluate, export)

``explorer.view`` (PyVista, matplotlib, ipywidgets) reads one
:class:`explorer.session.Session` and is never imported by the back end.
"""

from __future__ import annotations

__version__ = "0.1.0"
