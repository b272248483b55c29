"""Rotations and rigid (SE(3)) transforms: the one helper set every module builds poses with.

``T`` is a (4, 4) homogeneous transform ``[[R, t], [0, 0, 0, 1]]`` mapping points of one frame
into another (names say which: ``T_world_from_cam``); rotations are proper (det +1), angles in
radians, right-handed about the named axis.

Example:
    >>> T = rigid_transform(rotation_y(np.pi / 2), [1.0, 2.0, 3.0])
    >>> np.allclose(rigid_inverse(T) @ T, np.eye(4))
    True
    >>> np.round(rotation_z(np.pi / 2) @ [1.0, 0.0, 0.0], 12).tolist()
    [0.0, 1.0, 0.0]
"""

from __future__ import annotations

import numpy as np


def rotation_x(angle_rad: float) -> np.ndarray:
    """(3, 3) rotation about +x by ``angle_rad``."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rotation_y(angle_rad: float) -> np.ndarray:
    """(3, 3) rotation about +y by ``angle_rad``."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rotation_z(angle_rad: float) -> np.ndarray:
    """(3, 3) rotation about +z by ``angle_rad``."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rigid_transform(rotation: np.ndarray | None = None, translation=None) -> np.ndarray:
    """(4, 4) transform from a (3, 3) rotation (default identity) and a (3,) translation (default 0)."""
    T = np.eye(4)
    if rotation is not None:
        T[:3, :3] = rotation
    if translation is not None:
        T[:3, 3] = translation
    return T


def rigid_inverse(T: np.ndarray) -> np.ndarray:
    """Inverse of a (4, 4) rigid transform, in closed form: ``[[Rᵀ, −Rᵀ t], [0, 1]]``."""
    T = np.asarray(T, dtype=np.float64)
    R, t = T[:3, :3], T[:3, 3]
    return rigid_transform(R.T, -R.T @ t)
