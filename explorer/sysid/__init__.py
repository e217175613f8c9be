"""System identification, motion-free: discrete linear state-space models and their
identification from input/output records by subspace methods (PO-MOESP).

Uses only numpy, scipy and :mod:`explorer.errors` / :mod:`explorer.threads`, so it could
be lifted out as its own distribution. Import each name from the module that defines it:

- :mod:`explorer.sysid.subspace`: :func:`~explorer.sysid.subspace.identify` (a
  :class:`~explorer.sysid.statespace.StateSpace` from ``u`` and ``y`` in one call) and
  :class:`~explorer.sysid.subspace.SubspaceIdentification` (one factorization, models of
  any order, the singular values for the choice of order).
- :mod:`explorer.sysid.statespace`: :class:`~explorer.sysid.statespace.StateSpace`, the
  simulation, the NRMSE fit and the reflection of unstable poles.
- :mod:`explorer.sysid.order_rule`: the block rows and the order the data allow and support.
- :mod:`explorer.sysid.hankel`: experiment checks, tiling and block-Hankel data matrices.
- :mod:`explorer.sysid.factor`: the triangular factor of the data (QR paths).
- :mod:`explorer.sysid.input_matrices`: B, D and the initial state by least squares.
- :mod:`explorer.sysid.equilibrium`: B and D refitted for a start at equilibrium.
- :mod:`explorer.sysid.signal_moments`: the same B and D from moments that sum over
  experiments and map into new coordinates (fits that share A and C and leave experiments out).

Examples
--------
>>> import numpy as np
>>> from explorer.sysid.statespace import StateSpace
>>> from explorer.sysid.subspace import identify
>>> true = StateSpace(np.array([[0.9]]), np.array([[1.0]]), np.array([[1.0]]), np.zeros((1, 1)))
>>> u = np.random.default_rng(0).standard_normal((400, 1))
>>> np.round(identify(u, true.simulate(u), 1).poles.real, 6).tolist()
[0.9]
"""
