"""Rotation helpers, vectorized over leading axes.

Glossary of conventions (shared by the whole package)
-----------------------------------------------------
- Rotation matrices act on column vectors: ``v_world = R @ v_local``. Arrays of
  them have shape (..., 3, 3).
- Euler angles are in degrees, as in BVH. A BVH channel list such as
  ``Zrotation Yrotation Xrotation`` means ``R = Rz(z) @ Ry(y) @ Rx(x)``: the
  rotations compose in the order listed (intrinsic axes). In scipy terms that is
  ``Rotation.from_euler("ZYX", [z, y, x], degrees=True)``.
- A joint's global rotation is ``R_global[j] = R_global[parent] @ R_local[j]``.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = [
    "axis_rotation",
    "euler_to_matrix",
    "matrix_to_euler",
    "minimal_rotation",
    "best_fit_rotation",
    "rotation_about_axis",
]

_AXIS = {"X": 0, "Y": 1, "Z": 2}


def axis_rotation(axis: int, angle_rad: np.ndarray) -> np.ndarray:
    """Rotation matrices about coordinate axis 0, 1 or 2 by ``angle_rad``.

    Parameters
    ----------
    axis
        0, 1 or 2 for X, Y or Z.
    angle_rad
        Angles in radians, any shape S.

    Returns
    -------
    numpy.ndarray
        Shape S + (3, 3).

    Examples
    --------
    >>> np.round(axis_rotation(2, np.pi / 2) @ [1.0, 0, 0], 12)
    array([0., 1., 0.])
    """
    angle = np.asarray(angle_rad, dtype=np.float64)
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros(angle.shape + (3, 3))
    i, j = (axis + 1) % 3, (axis + 2) % 3
    out[..., axis, axis] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


def rotation_about_axis(axis_vectors: np.ndarray, angle_rad: np.ndarray) -> np.ndarray:
    """Rotation matrices about arbitrary unit axes (Rodrigues), shape (..., 3, 3)."""
    rotvec = np.asarray(axis_vectors, float) * np.asarray(angle_rad, float)[..., None]
    flat = rotvec.reshape(-1, 3)
    return Rotation.from_rotvec(flat).as_matrix().reshape(rotvec.shape[:-1] + (3, 3))


def euler_to_matrix(angles_deg: np.ndarray, order: str) -> np.ndarray:
    """Rotation matrices from intrinsic Euler angles in degrees.

    Parameters
    ----------
    angles_deg
        Shape (..., k), one column per letter of ``order``.
    order
        Axis letters in BVH channel order, for example ``"ZYX"``; one to three letters.

    Returns
    -------
    numpy.ndarray
        Shape (..., 3, 3), ``R = R_order[0] @ R_order[1] @ ...``.
    """
    angles = np.deg2rad(np.asarray(angles_deg, dtype=np.float64))
    out = np.broadcast_to(np.eye(3), angles.shape[:-1] + (3, 3)).copy()
    for k, letter in enumerate(order):
        out = out @ axis_rotation(_AXIS[letter], angles[..., k])
    return out


def matrix_to_euler(matrices: np.ndarray, order: str, unwrap: bool = True) -> np.ndarray:
    """Intrinsic Euler angles in degrees from rotation matrices.

    Parameters
    ----------
    matrices
        Shape (T, 3, 3); time on axis 0.
    order
        Three distinct axis letters in BVH channel order, for example ``"ZYX"``.
    unwrap
        Remove 360-degree jumps along time, so angles are continuous.

    Returns
    -------
    numpy.ndarray
        Shape (T, 3), in ``order``.
    """
    mats = np.asarray(matrices, dtype=np.float64)
    angles = Rotation.from_matrix(mats.reshape(-1, 3, 3)).as_euler(order.upper(), degrees=True)
    angles = angles.reshape(mats.shape[:-2] + (3,))
    if unwrap and angles.ndim == 2 and len(angles) > 1:
        angles = np.unwrap(angles, period=360.0, axis=0)
    return angles


def minimal_rotation(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The smallest rotation taking direction ``source`` onto direction ``target``.

    Parameters
    ----------
    source, target
        Shape (..., 3); need not be unit length. Zero vectors give the identity.

    Returns
    -------
    numpy.ndarray
        Shape (..., 3, 3).
    """
    a = np.asarray(source, float)
    b = np.asarray(target, float)
    a, b = np.broadcast_arrays(a, b)
    na = np.linalg.norm(a, axis=-1, keepdims=True)
    nb = np.linalg.norm(b, axis=-1, keepdims=True)
    ok = (na[..., 0] > 1e-12) & (nb[..., 0] > 1e-12)
    a = np.where(na > 1e-12, a / np.where(na > 1e-12, na, 1.0), 0.0)
    b = np.where(nb > 1e-12, b / np.where(nb > 1e-12, nb, 1.0), 0.0)
    axis = np.cross(a, b)
    sin = np.linalg.norm(axis, axis=-1)
    cos = np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)
    angle = np.arctan2(sin, cos)
    # opposite directions: any axis perpendicular to a
    opposite = ok & (sin < 1e-12) & (cos < 0)
    if np.any(opposite):
        helper = np.where(np.abs(a[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
        perp = np.cross(a, helper)
        axis = np.where(opposite[..., None], perp, axis)
        sin = np.where(opposite, np.linalg.norm(perp, axis=-1), sin)
    unit = axis / np.where(sin > 1e-12, sin, 1.0)[..., None]
    angle = np.where(ok & ((sin > 1e-12) | opposite), angle, 0.0)
    return rotation_about_axis(unit, angle)


def best_fit_rotation(
    source: np.ndarray, target: np.ndarray, weights: np.ndarray | None = None
) -> np.ndarray:
    """Least-squares rotation R minimizing sum_k w_k |R s_k - t_k|^2 (Kabsch).

    Parameters
    ----------
    source
        Shape (K, 3) or (T, K, 3): vectors in the local frame.
    target
        Shape (T, K, 3): the observed vectors.
    weights
        Shape (K,), optional.

    Returns
    -------
    numpy.ndarray
        Shape (T, 3, 3), proper rotations.
    """
    src = np.asarray(source, float)
    tgt = np.asarray(target, float)
    if src.ndim == 2:
        src = np.broadcast_to(src, tgt.shape)
    w = np.ones(src.shape[-2]) if weights is None else np.asarray(weights, float)
    h = np.einsum("k,tki,tkj->tij", w, tgt, src)
    u, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(u @ vt))
    d = np.where(d == 0, 1.0, d)
    fix = np.ones(h.shape[:-1])
    fix[..., -1] = d
    return (u * fix[..., None, :]) @ vt
