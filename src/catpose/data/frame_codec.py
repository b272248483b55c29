"""Pieces shared by every Objectron form: image coding, the landscape camera, object decoding.

Frames and units (``docs/conventions.md``):

- ``camera/intrinsics`` / ``ARCamera.intrinsics`` are 3x3 row-major for Objectron's landscape
  sensor; :func:`camera_from_landscape_K` turns them into portrait OpenCV intrinsics.
- ``point_2d`` is normalised ``[x, y, depth]`` (x along columns, y along rows, depth in metres,
  positive in front of the camera); ``point_3d``, ``object/translation`` and
  ``object/orientation`` are in the Objectron (OpenGL) camera frame.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import cv2
import numpy as np

from catpose.data.errors import DataFormatError
from catpose.geometry.box import NUM_KEYPOINTS, UNIT_KEYPOINTS, fit_box_parameters
from catpose.geometry.camera import (
    M_CV_TO_GL,
    OBJECTRON_SENSOR_SIZE,
    Camera,
    PortraitConvention,
    landscape_K_from_portrait,
    portrait_intrinsics_from_landscape_K,
    reprojection_error_px,
)
from catpose.structures import ObjectAnnotation, is_symmetric

log = logging.getLogger(__name__)

#: Near/far planes of the OpenGL projection matrices the writers emit (ARKit's defaults).
GL_NEAR, GL_FAR = 0.001, 1000.0

IMAGE_FORMATS = {"png": ".png", "jpeg": ".jpg", "jpg": ".jpg"}


# ----------------------------------------------------------------------------- images
def encode_image(image_rgb: np.ndarray, image_format: str = "png", jpeg_quality: int = 95) -> bytes:
    """(H, W, 3) uint8 RGB → encoded PNG/JPEG bytes."""
    ext = IMAGE_FORMATS.get(image_format.lower())
    if ext is None:
        raise ValueError(f"image_format: expected one of png, jpeg; got {image_format!r}")
    params = (
        [cv2.IMWRITE_JPEG_QUALITY, jpeg_quality]
        if ext == ".jpg"
        else [cv2.IMWRITE_PNG_COMPRESSION, 1]
    )
    ok, buf = cv2.imencode(ext, cv2.cvtColor(image_rgb, cv2.COLOR_RGB2BGR), params)
    if not ok:  # pragma: no cover - cv2 only fails on invalid arrays
        raise ValueError(f"could not encode a {image_rgb.shape} image as {image_format}")
    return buf.tobytes()


_JPEG_SOI, _JPEG_EOI = b"\xff\xd8", b"\xff\xd9"


def check_jpeg(data: bytes, where: str) -> None:
    """Raise DataFormatError if JPEG ``data`` is truncated or its entropy-coded data is corrupt.

    OpenCV's decoder (libjpeg) only *warns* on corrupt or truncated data and returns an image
    (a zeroed second half decodes grey), so two checks run before it: the stream must end with
    the end-of-image marker FFD9, and FFmpeg's MJPEG decoder (PyAV) with ``err_detect=explode``
    — which turns every detected bitstream error into a failure — must decode it (at 1/8
    resolution, ``lowres=3``: the entropy decoding is complete, the IDCT is skipped; ~2 ms for
    a 480x640 frame). Not detected: a corruption that leaves a parsable bitstream (a flipped
    byte, or a short zeroed stretch that libjpeg only reports as a warning on stderr, which
    OpenCV does not expose).
    """
    if not data.endswith(_JPEG_EOI):
        raise DataFormatError(
            f"{where}: image/encoded: JPEG ({len(data)} bytes) does not end with the "
            f"end-of-image marker FFD9 (ends {data[-4:].hex()}): truncated or overwritten"
        )
    import av  # PyAV: already a dependency (raw videos)

    ctx = av.CodecContext.create("mjpeg", "r")
    ctx.options = {"err_detect": "explode", "lowres": "3"}
    try:
        frames = ctx.decode(av.Packet(data))
    except av.error.FFmpegError as err:
        raise DataFormatError(
            f"{where}: image/encoded: JPEG ({len(data)} bytes) has corrupt data (FFmpeg's "
            f"decoder: {err})"
        ) from None
    if not frames:
        raise DataFormatError(f"{where}: image/encoded: JPEG ({len(data)} bytes) holds no image")


def decode_image(data: bytes, where: str) -> np.ndarray:
    """Encoded image bytes → (H, W, 3) uint8 RGB; raises DataFormatError naming ``where``.

    A JPEG is first checked for truncation and corrupt data (:func:`check_jpeg`); a PNG's own
    CRCs are checked by libpng (a broken PNG does not decode).
    """
    if not data:
        raise DataFormatError(f"{where}: image/encoded is empty")
    if data.startswith(_JPEG_SOI):
        check_jpeg(data, where)
    bgr = cv2.imdecode(np.frombuffer(data, dtype=np.uint8), cv2.IMREAD_COLOR)
    if bgr is None:
        raise DataFormatError(
            f"{where}: image/encoded ({len(data)} bytes, starts {data[:8].hex()}) does not decode "
            "as an image"
        )
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


# ----------------------------------------------------------------------------- camera
def landscape_factor(width: int, height: int) -> float:
    """Factor f with portrait image = sensor / f. Objectron: 1440 / width (3:4 portrait frames).

    For other aspect ratios (our own synthetic frames) the same rule defines a virtual
    landscape sensor of ``(height·f) x 1440``; the conversion stays exactly invertible.
    """
    return OBJECTRON_SENSOR_SIZE[1] / float(width)


def camera_from_landscape_K(
    K_landscape: np.ndarray, width: int, height: int, convention: PortraitConvention = "arkit"
) -> Camera:
    """Portrait OpenCV intrinsics of a ``width`` x ``height`` image from landscape ``K`` (9,).

    ``f = 1440/width``; ``convention`` as in :meth:`Camera.from_objectron` (``"arkit"``:
    ``cx = (1439.5 − K[1][2])/f, cy = (K[0][2] + 0.5)/f``; ``"centerpose"``: ``cx = K[1][2]/f,
    cy = K[0][2]/f``); identical to it for 3:4 portrait frames.
    """
    K = np.asarray(K_landscape, dtype=np.float64).reshape(-1)
    if K.size != 9:
        raise ValueError(f"camera/intrinsics: expected 9 values, got {K.size}")
    f = landscape_factor(width, height)
    return Camera(*portrait_intrinsics_from_landscape_K(K, width, f, convention), width, height)


def camera_to_landscape_K(camera: Camera, convention: PortraitConvention = "arkit") -> np.ndarray:
    """(3, 3) landscape-sensor intrinsics (inverse of :func:`camera_from_landscape_K`)."""
    return landscape_K_from_portrait(camera, landscape_factor(camera.width, camera.height), convention)


def landscape_projection_matrix(
    camera: Camera, near: float = GL_NEAR, far: float = GL_FAR
) -> np.ndarray:
    """(4, 4) OpenGL projection for the landscape sensor, consistent with ``camera``.

    For a point ``X`` in the Objectron camera frame, ``ndc = (P · X)[:3] / w`` gives the portrait
    pixel ``column = (1 + ndc_y)/2 · W``, ``row = (1 + ndc_x)/2 · H`` (conventions.md). It equals
    ARKit's ``P`` (:func:`catpose.geometry.camera.arkit_projection_matrix`) of
    :func:`camera_to_landscape_K` ``(camera)``, so K and P of a written record agree.
    """
    return camera.to_objectron_projection(near, far)


def camera_from_projection(P: np.ndarray, width: int, height: int) -> Camera:
    """Inverse of :func:`landscape_projection_matrix` (:meth:`Camera.from_objectron_projection`)."""
    return Camera.from_objectron_projection(P, width, height)


#: Largest reprojection error (px) of ``point_3d`` onto ``point_2d`` accepted for a camera.
REPROJECTION_TOLERANCE_PX = 0.5


@dataclass(frozen=True)
class ResolvedCamera:
    """The portrait camera of one frame and how it was checked against the annotation.

    Attributes:
        camera: the intrinsics to use.
        source: which stored matrix and convention gave them (``"camera/projection"``,
            ``"camera/intrinsics (arkit)"`` or ``"camera/intrinsics (centerpose)"``).
        outcome: ``"ok"`` (the preferred source reprojects ``point_3d`` onto ``point_2d``
            within :data:`REPROJECTION_TOLERANCE_PX`), ``"fallback"`` (it did not, a later one
            did and is used), ``"mismatch"`` (none did; the preferred one is used) or
            ``"unchecked"`` (no keypoints in front of the camera).
        errors_px: the largest reprojection error of each source tried.
    """

    camera: Camera
    source: str
    outcome: str
    errors_px: dict[str, float]

    def message(self, where: str) -> str:
        errs = ", ".join(f"{k} {v:.2f} px" for k, v in self.errors_px.items())
        if self.outcome == "fallback":
            return (
                f"{where}: point_3d reprojects onto point_2d only with {self.source} "
                f"(largest error per source: {errs})"
            )
        return (
            f"{where}: no intrinsics convention reprojects point_3d onto point_2d within "
            f"{REPROJECTION_TOLERANCE_PX} px (largest error per source: {errs}); using "
            f"{self.source}"
        )


def resolve_camera(
    K_landscape: np.ndarray | None,
    P_landscape: np.ndarray | None,
    width: int,
    height: int,
    keypoints: list[tuple[np.ndarray, np.ndarray]],
    where: str,
) -> ResolvedCamera:
    """The portrait camera of a frame: from ``P`` when present, else from ``K``; checked.

    Candidates in order: ``camera/projection`` (exact: the rule that made the annotations),
    ``camera/intrinsics`` with ARKit's convention, then with CenterPose's. The first one is
    used unless it fails the reprojection check and a later one passes.

    Args:
        K_landscape: (9,) landscape intrinsics or None.
        P_landscape: (16,) landscape OpenGL projection or None.
        width, height: portrait image size (px).
        keypoints: per object ``(point_3d (9, 3) Objectron frame, point_2d (9, 2) px)``.
        where: names the frame in errors.
    """
    # every stored matrix is decoded (and so validated: a non-finite K is an error even when P
    # is used)
    candidates: list[tuple[str, Camera]] = []
    if P_landscape is not None:
        candidates.append(("camera/projection", camera_from_projection(P_landscape, width, height)))
    if K_landscape is not None:
        for conv in ("arkit", "centerpose"):
            cam = camera_from_landscape_K(K_landscape, width, height, conv)
            candidates.append((f"camera/intrinsics ({conv})", cam))
    if not candidates:
        raise DataFormatError(f"{where}: missing feature 'camera/intrinsics'")
    X = np.concatenate([k[0] for k in keypoints]) if keypoints else np.zeros((0, 3))
    uv = np.concatenate([k[1] for k in keypoints]) if keypoints else np.zeros((0, 2))
    first = candidates[0][1]
    if not (-X[:, 2] > 1e-3).any():
        return ResolvedCamera(first, candidates[0][0], "unchecked", {})
    errors: dict[str, float] = {}
    for k, (name, cam) in enumerate(candidates):
        errors[name] = reprojection_error_px(cam, X, uv)
        if errors[name] <= REPROJECTION_TOLERANCE_PX:
            return ResolvedCamera(cam, name, "ok" if k == 0 else "fallback", errors)
    return ResolvedCamera(first, candidates[0][0], "mismatch", errors)


# ----------------------------------------------------------------------------- objects
def _box_keypoints(R: np.ndarray, t: np.ndarray, scale: np.ndarray) -> np.ndarray:
    return (UNIT_KEYPOINTS * scale) @ R.T + t


def pose_gl_from_keypoints(
    kp3d_gl: np.ndarray,
    rotation_gl: np.ndarray | None,
    translation_gl: np.ndarray | None,
    scale: np.ndarray | None,
    where: str,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The object pose (R, t, scale) in the Objectron camera frame.

    Uses the stored ``object/orientation`` (3x3; row-major expected, a column-major matrix is
    detected by comparing both against ``point_3d``), ``object/translation`` and
    ``object/scale`` when present; otherwise fits them to the 9 ``point_3d`` keypoints with
    Objectron's box fit.
    """
    if rotation_gl is None or translation_gl is None or scale is None:
        R, t, s = fit_box_parameters(kp3d_gl)
        if scale is not None:
            s = np.asarray(scale, dtype=np.float64)
        # Orthonormalise the least-squares rotation (exact for exact keypoints).
        u, _, vt = np.linalg.svd(R)
        R = u @ vt
        if np.linalg.det(R) < 0:
            u[:, -1] *= -1
            R = u @ vt
        return R, t, s
    R = np.asarray(rotation_gl, dtype=np.float64).reshape(3, 3)
    t = np.asarray(translation_gl, dtype=np.float64).reshape(3)
    s = np.asarray(scale, dtype=np.float64).reshape(3)
    err = np.abs(_box_keypoints(R, t, s) - kp3d_gl).max()
    if err > 1e-3 * max(1.0, float(np.abs(kp3d_gl).max())):
        err_t = np.abs(_box_keypoints(R.T, t, s) - kp3d_gl).max()
        if err_t < err:
            log.debug("%s: object/orientation is column-major; transposing", where)
            R = R.T
    return R, t, s


def decode_object(
    *,
    category: str,
    point_2d: np.ndarray,
    point_3d: np.ndarray,
    width: int,
    height: int,
    rotation_gl: np.ndarray | None = None,
    translation_gl: np.ndarray | None = None,
    scale: np.ndarray | None = None,
    visibility: float = 1.0,
    mug: bool = False,
    object_id: int = 0,
    instance_id: str = "",
    where: str = "",
) -> ObjectAnnotation:
    """One :class:`ObjectAnnotation` from Objectron's per-instance values.

    Args:
        point_2d: (9, 3) normalised [x, y, depth] (or (9, 2)).
        point_3d: (9, 3) keypoints in the Objectron camera frame, metres.
        width, height: image size in pixels (to denormalise ``point_2d``).
        rotation_gl, translation_gl, scale: the stored pose (Objectron camera frame), or None.
    """
    p2 = np.asarray(point_2d, dtype=np.float64).reshape(NUM_KEYPOINTS, -1)
    p3 = np.asarray(point_3d, dtype=np.float64).reshape(NUM_KEYPOINTS, 3)
    if not (np.all(np.isfinite(p2)) and np.all(np.isfinite(p3))):
        raise DataFormatError(f"{where}: non-finite keypoints")
    R_gl, t_gl, s = pose_gl_from_keypoints(p3, rotation_gl, translation_gl, scale, where)
    return ObjectAnnotation(
        category=category,
        rotation_cv=M_CV_TO_GL @ R_gl,
        translation_cv=M_CV_TO_GL @ t_gl,
        scale=s,
        keypoints_2d=p2[:, :2] * np.array([width, height], dtype=np.float64),
        keypoints_3d_gl=p3,
        visibility=float(visibility),
        symmetric=is_symmetric(category, mug),
        mug=bool(mug),
        object_id=int(object_id),
        instance_id=instance_id,
    )


def encode_object_points(obj: ObjectAnnotation, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """(9, 3) normalised point_2d [x, y, depth] and (9, 3) point_3d (Objectron frame) of ``obj``.

    depth is the OpenCV depth Z (metres, positive in front of the camera).
    """
    uv = camera.normalize(obj.keypoints_2d)
    depth = -obj.keypoints_3d_gl[:, 2]
    return np.concatenate([uv, depth[:, None]], axis=1), obj.keypoints_3d_gl


def pose_gl(obj: ObjectAnnotation) -> tuple[np.ndarray, np.ndarray]:
    """(R_gl (3, 3), t_gl (3,)) of ``obj`` in the Objectron camera frame."""
    return M_CV_TO_GL @ obj.rotation_cv, M_CV_TO_GL @ obj.translation_cv
