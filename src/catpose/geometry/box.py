"""Oriented 3D boxes in the Objectron 9-keypoint convention.

A box is ``R · (scale ⊙ unit_corner) + t``. Keypoint 0 is the centre, 1..8 the corners in
the fixed order of ``UNIT_KEYPOINTS`` (see ``docs/conventions.md``). The frame the box
lives in is whatever frame ``R`` and ``t`` map into; callers name it (``*_cv`` for the OpenCV
camera frame, ``*_gl`` for the Objectron/OpenGL camera frame).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from catpose.geometry.se3 import rigid_transform, rotation_y

NUM_KEYPOINTS = 9

#: (9, 3) keypoints of the unit box (half-extent 0.5): centre, then corners 1..8.
UNIT_KEYPOINTS = np.array(
    [
        [0.0, 0.0, 0.0],
        [-0.5, -0.5, -0.5],
        [-0.5, -0.5, 0.5],
        [-0.5, 0.5, -0.5],
        [-0.5, 0.5, 0.5],
        [0.5, -0.5, -0.5],
        [0.5, -0.5, 0.5],
        [0.5, 0.5, -0.5],
        [0.5, 0.5, 0.5],
    ]
)
UNIT_KEYPOINTS.setflags(write=False)

#: 12 edges as keypoint index pairs, grouped 4 per axis (x, then y, then z).
EDGES = (
    (1, 5), (2, 6), (3, 7), (4, 8),  # along x
    (1, 3), (5, 7), (2, 4), (6, 8),  # along y
    (1, 2), (3, 4), (5, 6), (7, 8),  # along z
)  # fmt: skip

#: 6 faces as corner index quadruples (in order around the face).
FACES = {
    "+x": (5, 6, 8, 7),
    "-x": (1, 3, 4, 2),
    "+y": (3, 7, 8, 4),
    "-y": (1, 2, 6, 5),
    "+z": (2, 4, 8, 6),
    "-z": (1, 5, 7, 3),
}

#: Keypoint permutation applied by a horizontal image flip (swaps the -x/+x corners).
FLIP_PERMUTATION = (0, 5, 6, 7, 8, 1, 2, 3, 4)


def _as_array(x, shape: tuple[int, ...], name: str) -> np.ndarray:
    arr = np.asarray(x, dtype=np.float64)
    if arr.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: contains non-finite values")
    return arr


def fit_box_parameters(keypoints: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fit (R, t, scale) to 9 (possibly noisy) keypoints, exactly as Objectron does.

    ``scale[a]`` is the mean length of the 4 edges along axis ``a``; then ``R`` and ``t`` solve
    ``[unit ⊙ scale | 1] X = keypoints`` in the least-squares sense (``R = X[:3].T``,
    ``t = X[3]``). For noisy input ``R`` is not exactly orthonormal (as in Objectron).

    Args:
        keypoints: (9, 3) box keypoints in Objectron order.

    Returns:
        rotation (3, 3), translation (3,), scale (3,).

    Example:
        >>> R, t, s = fit_box_parameters(Box(np.eye(3), np.zeros(3), [1, 2, 3]).keypoints)
        >>> np.allclose(s, [1, 2, 3])
        True
    """
    kp = _as_array(keypoints, (NUM_KEYPOINTS, 3), "keypoints")
    edges = np.asarray(EDGES).reshape(3, 4, 2)
    lengths = np.linalg.norm(kp[edges[..., 0]] - kp[edges[..., 1]], axis=-1)  # (3, 4)
    scale = lengths.mean(axis=1)
    system = np.concatenate([UNIT_KEYPOINTS * scale, np.ones((NUM_KEYPOINTS, 1))], axis=1)
    solution, *_ = np.linalg.lstsq(system, kp, rcond=None)
    return solution[:3, :3].T.copy(), solution[3, :3].copy(), scale


@dataclass(frozen=True, eq=False)
class Box:
    """An oriented box: ``keypoints = rotation · (scale ⊙ UNIT_KEYPOINTS) + translation``.

    Attributes:
        rotation: (3, 3) maps object-frame directions into the box's frame.
        translation: (3,) box centre.
        scale: (3,) full side lengths [sx, sy, sz] (sy is the height).
    """

    rotation: np.ndarray
    translation: np.ndarray
    scale: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "rotation", _as_array(self.rotation, (3, 3), "rotation"))
        object.__setattr__(self, "translation", _as_array(self.translation, (3,), "translation"))
        object.__setattr__(self, "scale", _as_array(self.scale, (3,), "scale"))

    @classmethod
    def from_keypoints(cls, keypoints: np.ndarray) -> Box:
        """Fit a box to (9, 3) keypoints (Objectron's fit; see :func:`fit_box_parameters`)."""
        return cls(*fit_box_parameters(keypoints))

    @property
    def keypoints(self) -> np.ndarray:
        """(9, 3) centre and corners."""
        return (UNIT_KEYPOINTS * self.scale) @ self.rotation.T + self.translation

    @property
    def vertices(self) -> np.ndarray:
        """(8, 3) corners 1..8."""
        return self.keypoints[1:]

    @property
    def volume(self) -> float:
        """|det(v2 − v1, v3 − v1, v5 − v1)| (Objectron's definition)."""
        kp = self.keypoints
        return float(abs(np.linalg.det(np.stack([kp[2] - kp[1], kp[3] - kp[1], kp[5] - kp[1]]))))

    @property
    def transform(self) -> np.ndarray:
        """(4, 4) homogeneous transform [R | t] (scale not included)."""
        return rigid_transform(self.rotation, self.translation)

    def transformed(self, rotation: np.ndarray, translation: np.ndarray) -> Box:
        """The box after the rigid motion ``x ↦ rotation · x + translation``."""
        R = _as_array(rotation, (3, 3), "rotation")
        t = _as_array(translation, (3,), "translation")
        return Box(R @ self.rotation, R @ self.translation + t, self.scale)

    def scaled_about_origin(self, factor: float) -> Box:
        """Scale the whole box about the frame origin (the camera, for camera-frame boxes)."""
        return Box(self.rotation, self.translation * factor, self.scale * factor)

    def with_scale(self, scale: np.ndarray) -> Box:
        """Same pose, new side lengths."""
        return Box(self.rotation, self.translation, scale)

    def rotated_about_up(self, angle_rad: float) -> Box:
        """Rotate the box about its own y (up) axis through its centre."""
        return Box(self.rotation @ rotation_y(angle_rad), self.translation, self.scale)

    def __repr__(self) -> str:
        return (
            f"Box(translation={np.round(self.translation, 4).tolist()}, "
            f"scale={np.round(self.scale, 4).tolist()})"
        )
