"""Pinhole cameras and the OpenCV ⇄ Objectron camera-frame conventions.

Frames (see ``shared/spec/conventions.md``):

- **OpenCV camera frame** (``*_cv``): x right, y down, z forward; objects in front have z > 0.
- **Objectron camera frame** (``*_gl``): Objectron's ``point_3d``; objects in front have z < 0.
  For Objectron's portrait frames +x points down the image rows and +y right along the columns.

``M_CV_TO_GL`` maps one to the other (it is its own inverse).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: x_gl = y_cv, y_gl = x_cv, z_gl = -z_cv (det = +1, an involution).
M_CV_TO_GL = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
M_CV_TO_GL.setflags(write=False)

#: Objectron's landscape sensor size (width, height) that ``camera/intrinsics`` refers to.
OBJECTRON_SENSOR_SIZE = (1920, 1440)


def cv_to_gl(points_cv: np.ndarray) -> np.ndarray:
    """Points (..., 3) from the OpenCV camera frame to the Objectron camera frame."""
    return np.asarray(points_cv, dtype=np.float64) @ M_CV_TO_GL.T


def gl_to_cv(points_gl: np.ndarray) -> np.ndarray:
    """Points (..., 3) from the Objectron camera frame to the OpenCV camera frame."""
    return np.asarray(points_gl, dtype=np.float64) @ M_CV_TO_GL.T


def rotation_cv_to_gl(R_cv: np.ndarray) -> np.ndarray:
    """A pose rotation (3, 3) ``R_cam_from_obj`` in OpenCV → the same pose in the Objectron frame."""
    return M_CV_TO_GL @ np.asarray(R_cv, dtype=np.float64)


def rotation_gl_to_cv(R_gl: np.ndarray) -> np.ndarray:
    """A pose rotation (3, 3) in the Objectron camera frame → OpenCV camera frame."""
    return M_CV_TO_GL @ np.asarray(R_gl, dtype=np.float64)


@dataclass(frozen=True)
class Camera:
    """Pinhole intrinsics of an image in OpenCV convention, in pixels of that image.

    ``u = fx · X/Z + cx``, ``v = fy · Y/Z + cy`` for a point (X, Y, Z) in the OpenCV camera
    frame. ``width`` and ``height`` are the image size in pixels (portrait for Objectron).
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def __post_init__(self) -> None:
        for name in ("fx", "fy", "cx", "cy"):
            v = float(getattr(self, name))
            if not np.isfinite(v):
                raise ValueError(f"Camera.{name}: expected a finite number, got {v}")
            object.__setattr__(self, name, v)
        if self.fx <= 0 or self.fy <= 0:
            raise ValueError(f"Camera: focal lengths must be > 0, got fx={self.fx}, fy={self.fy}")
        for name in ("width", "height"):
            v = getattr(self, name)
            if int(v) != v or int(v) <= 0:
                raise ValueError(f"Camera.{name}: expected a positive integer, got {v!r}")
            object.__setattr__(self, name, int(v))

    @property
    def K(self) -> np.ndarray:
        """(3, 3) OpenCV intrinsic matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return self.width, self.height

    @classmethod
    def from_K(cls, K: np.ndarray, width: int, height: int) -> Camera:
        """From a (3, 3) OpenCV intrinsic matrix."""
        K = np.asarray(K, dtype=np.float64)
        if K.shape != (3, 3):
            raise ValueError(f"K: expected shape (3, 3), got {K.shape}")
        return cls(K[0, 0], K[1, 1], K[0, 2], K[1, 2], width, height)

    @classmethod
    def from_objectron(
        cls, K_landscape: np.ndarray, width: int, height: int
    ) -> Camera:
        """Portrait OpenCV intrinsics from Objectron's landscape ``camera/intrinsics``.

        Objectron stores K (3x3, row-major) for the landscape 1920x1440 sensor. A portrait
        frame of ``width`` x ``height`` pixels is that sensor rotated and resized by
        ``f = 1440 / width``: ``fx = K[1][1]/f, fy = K[0][0]/f, cx = K[1][2]/f, cy = K[0][2]/f``.

        Args:
            K_landscape: (3, 3) or (9,) row-major landscape intrinsics.
            width, height: portrait image size in pixels (e.g. 480x640 or 1440x1920).
        """
        K = np.asarray(K_landscape, dtype=np.float64).reshape(-1)
        if K.shape != (9,):
            raise ValueError(f"camera/intrinsics: expected 9 values, got {K.size}")
        K = K.reshape(3, 3)
        f = portrait_resize_factor(width, height)
        return cls(K[1, 1] / f, K[0, 0] / f, K[1, 2] / f, K[0, 2] / f, width, height)

    def to_objectron(self) -> np.ndarray:
        """Inverse of :meth:`from_objectron`: (3, 3) landscape intrinsics of the full sensor."""
        f = portrait_resize_factor(self.width, self.height)
        return np.array(
            [[self.fy * f, 0.0, self.cy * f], [0.0, self.fx * f, self.cx * f], [0.0, 0.0, 1.0]]
        )

    def project(self, points_cv: np.ndarray) -> np.ndarray:
        """Project points (..., 3) in the OpenCV camera frame to pixels (..., 2)."""
        p = np.asarray(points_cv, dtype=np.float64)
        if p.shape[-1] != 3:
            raise ValueError(f"points_cv: expected shape (..., 3), got {p.shape}")
        z = p[..., 2:3]
        uv = p[..., :2] / z
        return uv * np.array([self.fx, self.fy]) + np.array([self.cx, self.cy])

    def project_gl(self, points_gl: np.ndarray) -> np.ndarray:
        """Project points (..., 3) in the Objectron camera frame to pixels (..., 2)."""
        return self.project(gl_to_cv(points_gl))

    def unproject(self, uv_px: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """Pixels (..., 2) and OpenCV depths Z (...) → points (..., 3) in the OpenCV frame."""
        uv = np.asarray(uv_px, dtype=np.float64)
        z = np.asarray(depth, dtype=np.float64)[..., None]
        xy = (uv - np.array([self.cx, self.cy])) / np.array([self.fx, self.fy])
        return np.concatenate([xy * z, z], axis=-1)

    def normalize(self, uv_px: np.ndarray) -> np.ndarray:
        """Pixels (..., 2) → normalised image coordinates in [0, 1] (x along columns)."""
        return np.asarray(uv_px, dtype=np.float64) / np.array([self.width, self.height])

    def denormalize(self, uv_norm: np.ndarray) -> np.ndarray:
        """Normalised image coordinates (..., 2) → pixels."""
        return np.asarray(uv_norm, dtype=np.float64) * np.array([self.width, self.height])

    def resized(self, width: int, height: int) -> Camera:
        """Intrinsics of the same image resized to ``width`` x ``height`` (pixel-corner model)."""
        sx, sy = width / self.width, height / self.height
        return Camera(self.fx * sx, self.fy * sy, self.cx * sx, self.cy * sy, width, height)

    def cropped(self, x0: float, y0: float, width: int, height: int) -> Camera:
        """Intrinsics of the crop whose top-left pixel is (x0, y0) in this image."""
        return Camera(self.fx, self.fy, self.cx - x0, self.cy - y0, width, height)

    def flipped_horizontally(self) -> Camera:
        """Intrinsics after mirroring the image left-right (u ↦ width − u)."""
        return Camera(self.fx, self.fy, self.width - self.cx, self.cy, self.width, self.height)

    def affine(self, A: np.ndarray, width: int, height: int) -> Camera:
        """Intrinsics after a pixel affine warp ``A`` (2, 3) without rotation or shear."""
        A = np.asarray(A, dtype=np.float64)
        if A.shape != (2, 3) or abs(A[0, 1]) > 1e-9 or abs(A[1, 0]) > 1e-9:
            raise ValueError(f"affine: expected an axis-aligned (2, 3) warp, got {A.tolist()}")
        return Camera(
            self.fx * A[0, 0],
            self.fy * A[1, 1],
            self.cx * A[0, 0] + A[0, 2],
            self.cy * A[1, 1] + A[1, 2],
            width,
            height,
        )

    def to_dict(self) -> dict:
        return {"fx": self.fx, "fy": self.fy, "cx": self.cx, "cy": self.cy}


def portrait_resize_factor(width: int, height: int) -> float:
    """Factor ``f`` by which Objectron's 1440x1920 portrait frame was shrunk to ``width`` x ``height``.

    Raises if the aspect ratio is not Objectron's 3:4 portrait.
    """
    sensor_w, sensor_h = OBJECTRON_SENSOR_SIZE[1], OBJECTRON_SENSOR_SIZE[0]  # portrait 1440x1920
    fw, fh = sensor_w / width, sensor_h / height
    if abs(fw - fh) > 1e-3 * max(fw, fh) + 1.0 / min(width, height):
        raise ValueError(
            f"image size {width}x{height}: expected a 3:4 portrait frame of Objectron's "
            f"1440x1920 sensor (e.g. 480x640)"
        )
    return fw
