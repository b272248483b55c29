"""Image transforms shared by training augmentation and the predictor (numpy + OpenCV, no torch).

All 2D affine maps here act on **continuous pixel coordinates** (pixel-corner model: the centre
of pixel index ``i`` is at ``i + 0.5``, as :class:`~catpose.geometry.camera.Camera` uses).
``A`` is ``(2, 3)`` with ``[u', v'] = A @ [u, v, 1]``, axis-aligned (scale + shift). The
predictor letterboxes with :func:`letterbox_affine` + :func:`warp_image` +
:func:`normalize_image`; training's augmentation (:mod:`catpose.data.transforms`) uses the same
functions, so inference sees exactly what evaluation-mode training sees.

Example:
    >>> A = letterbox_affine((480, 640), (96, 128))
    >>> apply_affine(A, [240, 320]).tolist()
    [48.0, 64.0]
"""

from __future__ import annotations

import cv2
import numpy as np


def letterbox_affine(
    src_size: tuple[int, int], dst_size: tuple[int, int], scale: float = 1.0,
    center: tuple[float, float] | None = None,
) -> np.ndarray:
    """(2, 3) map from source to destination pixels: centre → centre, aspect kept, fit inside.

    The source point ``center`` (default: the image centre) goes to the destination centre and
    the image is scaled by ``min(W/w, H/h) / scale`` (for a square destination that is
    CenterNet's ``W / max(h, w)``). ``scale > 1`` zooms out (shows more), ``< 1`` zooms in.
    The inverse map (:func:`invert_affine`) takes network pixels back to image pixels.

    Args:
        src_size: (w, h) of the source image.
        dst_size: (W, H) of the destination.
    """
    w, h = src_size
    W, H = dst_size
    cx, cy = (w / 2.0, h / 2.0) if center is None else center
    k = min(W / w, H / h) / scale
    return np.array([[k, 0.0, W / 2.0 - k * cx], [0.0, k, H / 2.0 - k * cy]])


def invert_affine(A: np.ndarray) -> np.ndarray:
    """Inverse of an axis-aligned (2, 3) affine map."""
    A = np.asarray(A, dtype=np.float64)
    sx, sy = A[0, 0], A[1, 1]
    return np.array([[1 / sx, 0.0, -A[0, 2] / sx], [0.0, 1 / sy, -A[1, 2] / sy]])


def apply_affine(A: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Points (..., 2) mapped by the (2, 3) affine ``A``."""
    p = np.asarray(points, dtype=np.float64)
    return p @ A[:, :2].T + A[:, 2]


def warp_image(image: np.ndarray, A: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Warp an (H, W, 3) image by the continuous-coordinate map ``A`` to ``size`` (W, H).

    Strong down-scaling (factor < 0.5) first resizes with INTER_AREA (anti-aliased), then
    applies the remaining shift/scale with a bilinear warp. Outside the source: black.
    """
    A = np.asarray(A, dtype=np.float64)
    if min(abs(A[0, 0]), abs(A[1, 1])) < 0.5:
        h, w = image.shape[:2]
        nw, nh = max(1, round(w * A[0, 0])), max(1, round(h * A[1, 1]))
        image = cv2.resize(image, (nw, nh), interpolation=cv2.INTER_AREA)
        # continuous map from the resized image: A ∘ diag(w/nw, h/nh)
        A = np.array([[A[0, 0] * w / nw, 0.0, A[0, 2]], [0.0, A[1, 1] * h / nh, A[1, 2]]])
    # Pixel indices: index' + 0.5 = k (index + 0.5) + b  →  index' = k index + b + 0.5 k − 0.5.
    M = A.copy()
    M[0, 2] += 0.5 * A[0, 0] - 0.5
    M[1, 2] += 0.5 * A[1, 1] - 0.5
    return cv2.warpAffine(image, M, (int(size[0]), int(size[1])), flags=cv2.INTER_LINEAR,
                          borderMode=cv2.BORDER_CONSTANT, borderValue=(0, 0, 0))


def normalize_image(image: np.ndarray, mean, std) -> np.ndarray:
    """(H, W, 3) uint8 RGB → (H, W, 3) float32 ``(img/255 − mean)/std``.

    Done in numpy (for one image a few small torch ops cost more in thread start-up than in
    arithmetic).
    """
    m = np.asarray(mean, dtype=np.float32)
    s = np.asarray(std, dtype=np.float32)
    return (image.astype(np.float32) * np.float32(1.0 / 255.0) - m) / s
