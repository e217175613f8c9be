"""Style translation: state-space models and their subspace identification.

Kept light: import the submodules you need, for example
``from explorer.style.subspace import SubspaceIdentification`` and
``from explorer.style.statespace import StateSpace``.
"""

from __future__ import annotations
