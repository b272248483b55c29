"""Pinhole cameras and the OpenCV ⇄ Objectron camera-frame conventions.

Frames (see ``docs/conventions.md``):

- **OpenCV camera frame** (``*_cv``): x right, y down, z forward; objects in front have z > 0.
- **Objectron camera frame** (``*_gl``): Objectron's ``point_3d``; objects in front have z < 0.
  For Objectron's portrait frames +x points down the image rows and +y right along the columns.

``M_CV_TO_GL`` maps one to the other (it is its own inverse).

Portrait intrinsics (``docs/conventions.md``). Objectron stores, per frame, the landscape
1920x1440 sensor's intrinsics ``K`` (``px``, ``py`` along the 1920 and 1440 axes) and ARKit's
OpenGL projection matrix ``P``. The annotated ``point_2d`` follow ``P`` (the Objectron notebook:
``ndc = P·[X, Y, Z, 1]``, column ``= (1 + ndc_y)/2·W``, row ``= (1 + ndc_x)/2·H``). ARKit builds
``P`` from ``K`` as ``P00 = 2fx/1920, P02 = 1 − (2px + 1)/1920, P11 = 2fy/1440,
P12 = (2py + 1)/1440 − 1`` (the ``+ 1`` is the half-pixel between K's pixel-centre principal
point and the continuous NDC; it reproduces ARKit's published ``projectionMatrix`` values), so
for a portrait frame ``f = 1440/W`` times smaller, in the continuous pixel coordinates of
``point_2d · [W, H]``:

- ``"arkit"`` (the default, what ``P`` and the annotations give): ``fx' = K11/f, fy' = K00/f,
  cx' = (1440 − 0.5 − K12)/f, cy' = (K02 + 0.5)/f`` — the short sensor axis is mirrored.
  From ``P`` directly: ``fx' = P11·W/2, fy' = P00·H/2, cx' = (1 − P12)·W/2, cy' = (1 − P02)·H/2``.
- ``"centerpose"`` (CenterPose and the notebook's ``project_by_intrinsics``; kept for parity
  with CenterPose's published numbers): ``cx' = K12/f, cy' = K02/f``. Its principal point is
  ``(1439.5 − 2·K12)/f`` px off in x and ``0.5/f`` in y (2.4 px on a typical Objectron record at 480x640).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

#: x_gl = y_cv, y_gl = x_cv, z_gl = -z_cv (det = +1, an involution).
M_CV_TO_GL = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
M_CV_TO_GL.setflags(write=False)

#: Objectron's landscape sensor size (width, height) that ``camera/intrinsics`` refers to.
OBJECTRON_SENSOR_SIZE = (1920, 1440)

#: How landscape ``K`` becomes portrait intrinsics (see the module docstring).
PortraitConvention = Literal["arkit", "centerpose"]
PORTRAIT_CONVENTIONS: tuple[str, ...] = ("arkit", "centerpose")

#: Near/far planes ARKit's ``ARCamera.projectionMatrix`` uses.
ARKIT_NEAR, ARKIT_FAR = 0.001, 1000.0


def _check_convention(convention: str) -> None:
    if convention not in PORTRAIT_CONVENTIONS:
        raise ValueError(
            f"portrait intrinsics convention: expected one of {', '.join(PORTRAIT_CONVENTIONS)}, "
            f"got {convention!r}"
        )


def portrait_intrinsics_from_landscape_K(
    K_landscape: np.ndarray, width: int, factor: float, convention: str = "arkit"
) -> tuple[float, float, float, float]:
    """``(fx, fy, cx, cy)`` of a portrait image ``width`` px wide, ``factor`` times the sensor.

    The landscape sensor's short side is ``width · factor`` px (1440 for Objectron).
    ``K_landscape`` is (3, 3). See the module docstring for the two conventions.
    """
    _check_convention(convention)
    K = np.asarray(K_landscape, dtype=np.float64).reshape(3, 3)
    f = float(factor)
    if convention == "centerpose":
        return K[1, 1] / f, K[0, 0] / f, K[1, 2] / f, K[0, 2] / f
    short = width * f
    return K[1, 1] / f, K[0, 0] / f, (short - 0.5 - K[1, 2]) / f, (K[0, 2] + 0.5) / f


def landscape_K_from_portrait(camera: Camera, factor: float, convention: str = "arkit") -> np.ndarray:
    """(3, 3) landscape-sensor intrinsics whose portrait conversion is ``camera`` (the inverse)."""
    _check_convention(convention)
    f = float(factor)
    if convention == "centerpose":
        px, py = camera.cy * f, camera.cx * f
    else:
        px, py = camera.cy * f - 0.5, camera.width * f - 0.5 - camera.cx * f
    return np.array([[camera.fy * f, 0.0, px], [0.0, camera.fx * f, py], [0.0, 0.0, 1.0]])


def arkit_projection_matrix(
    K_landscape: np.ndarray,
    sensor_size: tuple[int, int] = OBJECTRON_SENSOR_SIZE,
    near: float = ARKIT_NEAR,
    far: float = ARKIT_FAR,
) -> np.ndarray:
    """(4, 4) OpenGL projection that ARKit builds from landscape ``K`` for the whole sensor.

    ``sensor_size`` is the landscape (width, height) in pixels. Row-major, for column vectors in
    the Objectron/OpenGL camera frame (looking down −z). E.g. ARKit reports
    ``P02 = 0.034053326`` for ``K02 = 617.7059`` on a 1280-px-wide image:
    ``1 − (2·617.7059 + 1)/1280 = 0.0340533``.
    """
    K = np.asarray(K_landscape, dtype=np.float64).reshape(3, 3)
    Ws, Hs = sensor_size
    P = np.zeros((4, 4))
    P[0, 0] = 2.0 * K[0, 0] / Ws
    P[0, 2] = 1.0 - (2.0 * K[0, 2] + 1.0) / Ws
    P[1, 1] = 2.0 * K[1, 1] / Hs
    P[1, 2] = (2.0 * K[1, 2] + 1.0) / Hs - 1.0
    P[2, 2] = -(far + near) / (far - near)
    P[2, 3] = -2.0 * far * near / (far - near)
    P[3, 2] = -1.0
    return P


def project_objectron(P: np.ndarray, points_gl: np.ndarray, width: int, height: int) -> np.ndarray:
    """Objectron's own projection of points (..., 3) (Objectron camera frame) → portrait px (..., 2).

    ``ndc = (P · [X, 1])[:3] / w``; column ``= (1 + ndc_y)/2 · width``, row
    ``= (1 + ndc_x)/2 · height`` (P is landscape, hence the swap).
    """
    X = np.asarray(points_gl, dtype=np.float64)
    P = np.asarray(P, dtype=np.float64).reshape(4, 4)
    clip = X @ P[:, :3].T + P[:, 3]
    ndc = clip[..., :3] / clip[..., 3:4]
    return np.stack([(1 + ndc[..., 1]) / 2 * width, (1 + ndc[..., 0]) / 2 * height], axis=-1)


def reprojection_error_px(
    camera: Camera, points_gl: np.ndarray, uv_px: np.ndarray, min_depth_m: float = 1e-3
) -> float:
    """Largest distance (px) between ``points_gl`` (N, 3) projected with ``camera`` and ``uv_px``.

    Points closer than ``min_depth_m`` in front of the camera (or behind it) are left out;
    returns 0.0 when none is left.
    """
    X = np.asarray(points_gl, dtype=np.float64).reshape(-1, 3)
    uv = np.asarray(uv_px, dtype=np.float64).reshape(-1, 2)
    front = -X[:, 2] > min_depth_m
    if not front.any():
        return 0.0
    d = camera.project_gl(X[front]) - uv[front]
    return float(np.sqrt((d * d).sum(axis=1)).max())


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
        cls,
        K_landscape: np.ndarray,
        width: int,
        height: int,
        convention: PortraitConvention = "arkit",
    ) -> Camera:
        """Portrait OpenCV intrinsics from Objectron's landscape ``camera/intrinsics``.

        Objectron stores K (3x3, row-major) for the landscape 1920x1440 sensor. A portrait
        frame of ``width`` x ``height`` pixels is that sensor rotated and resized by
        ``f = 1440 / width``. ``convention="arkit"`` (default) gives what Objectron's
        projection matrix and annotations give: ``fx = K[1][1]/f, fy = K[0][0]/f,
        cx = (1439.5 − K[1][2])/f, cy = (K[0][2] + 0.5)/f``; ``"centerpose"`` gives CenterPose's
        ``cx = K[1][2]/f, cy = K[0][2]/f`` (see the module docstring).

        Args:
            K_landscape: (3, 3) or (9,) row-major landscape intrinsics.
            width, height: portrait image size in pixels (e.g. 480x640 or 1440x1920).
            convention: ``"arkit"`` or ``"centerpose"``.
        """
        K = np.asarray(K_landscape, dtype=np.float64).reshape(-1)
        if K.shape != (9,):
            raise ValueError(f"camera/intrinsics: expected 9 values, got {K.size}")
        f = portrait_resize_factor(width, height)
        return cls(*portrait_intrinsics_from_landscape_K(K, width, f, convention), width, height)

    @classmethod
    def from_objectron_projection(cls, P: np.ndarray, width: int, height: int) -> Camera:
        """Portrait OpenCV intrinsics from Objectron's landscape ``camera/projection`` (4x4).

        ``fx = P11·W/2, fy = P00·H/2, cx = (1 − P12)·W/2, cy = (1 − P02)·H/2``: exactly the
        projection rule that produced ``point_2d`` (:func:`project_objectron`). Any portrait
        size (the projection matrix is in NDC, so no sensor size is needed).
        """
        P = np.asarray(P, dtype=np.float64).reshape(-1)
        if P.shape != (16,):
            raise ValueError(f"camera/projection: expected 16 values, got {P.size}")
        P = P.reshape(4, 4)
        return cls(
            P[1, 1] * width / 2.0,
            P[0, 0] * height / 2.0,
            (1.0 - P[1, 2]) * width / 2.0,
            (1.0 - P[0, 2]) * height / 2.0,
            width,
            height,
        )

    def to_objectron(self, convention: PortraitConvention = "arkit") -> np.ndarray:
        """Inverse of :meth:`from_objectron`: (3, 3) landscape intrinsics of the full sensor."""
        f = portrait_resize_factor(self.width, self.height)
        return landscape_K_from_portrait(self, f, convention)

    def to_objectron_projection(
        self, near: float = ARKIT_NEAR, far: float = ARKIT_FAR
    ) -> np.ndarray:
        """Inverse of :meth:`from_objectron_projection`: the (4, 4) landscape OpenGL projection.

        Equal to :func:`arkit_projection_matrix` of ``to_objectron()`` (ARKit's ``P`` of the
        landscape ``K``), for any portrait size.
        """
        W, H = self.width, self.height
        P = np.zeros((4, 4))
        P[0, 0] = 2.0 * self.fy / H  # row    = fy·x_gl/(−z_gl) + cy  ⇔  ndc_x = 2·row/H − 1
        P[0, 2] = 1.0 - 2.0 * self.cy / H
        P[1, 1] = 2.0 * self.fx / W  # column = fx·y_gl/(−z_gl) + cx  ⇔  ndc_y = 2·col/W − 1
        P[1, 2] = 1.0 - 2.0 * self.cx / W
        P[2, 2] = -(far + near) / (far - near)
        P[2, 3] = -2.0 * far * near / (far - near)
        P[3, 2] = -1.0
        return P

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
