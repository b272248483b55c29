"""Draw cuboids, axes and keypoint indices on RGB images (ground truth or predictions).

Every function takes and returns ``(H, W, 3) uint8`` RGB arrays and never modifies its input
(a copy is drawn on). Keypoints follow the Objectron order (0 = centre, 1..8 corners; see
``docs/conventions.md``); edges come from :data:`catpose.geometry.box.EDGES`. Points
that are not finite are skipped, so a box partly behind the camera still draws what it can.

Example:
    >>> img = draw_cuboid(np.zeros((64, 48, 3), np.uint8), sample.objects[0].keypoints_2d)  # doctest: +SKIP
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import cv2
import numpy as np

from catpose.geometry.box import EDGES, FACES, NUM_KEYPOINTS, UNIT_KEYPOINTS
from catpose.geometry.camera import Camera

Color = tuple[int, int, int]

#: RGB colours of the x, y, z axes (red, green, blue).
AXIS_COLORS: tuple[Color, Color, Color] = ((230, 40, 40), (40, 200, 40), (40, 90, 255))
GT_COLOR: Color = (40, 220, 40)
PRED_COLOR: Color = (255, 60, 200)
_LIMIT = 1e5  # cv2 drawing needs int coordinates of moderate size

__all__ = [
    "AXIS_COLORS",
    "GT_COLOR",
    "PRED_COLOR",
    "contact_sheet",
    "draw_axes",
    "draw_box_axes",
    "draw_cuboid",
    "draw_label",
    "draw_sample",
    "project_box",
    "write_png",
]


def _check_image(image: np.ndarray) -> np.ndarray:
    if (
        not isinstance(image, np.ndarray)
        or image.ndim != 3
        or image.shape[2] != 3
        or image.dtype != np.uint8
    ):
        raise ValueError(
            f"image: expected (H, W, 3) uint8 RGB, got {getattr(image, 'shape', type(image))}"
        )
    return np.ascontiguousarray(image.copy())


def _pt(p: np.ndarray, shift: int) -> tuple[int, int] | None:
    if not np.all(np.isfinite(p)):
        return None
    q = np.clip(np.asarray(p, dtype=np.float64), -_LIMIT, _LIMIT) * (1 << shift)
    return int(round(q[0])), int(round(q[1]))


def _line(img, a, b, color, thickness, shift=4) -> None:
    pa, pb = _pt(a, shift), _pt(b, shift)
    if pa is not None and pb is not None:
        cv2.line(img, pa, pb, color, thickness, cv2.LINE_AA, shift)


def _auto_thickness(img: np.ndarray) -> int:
    return max(1, int(round(min(img.shape[:2]) / 240)))


def _font_scale(img: np.ndarray) -> float:
    return max(0.25, min(img.shape[:2]) / 900)


def track_color(track_id: int) -> tuple[int, int, int]:
    """A distinct, deterministic RGB colour per track id (golden-ratio hues)."""
    import colorsys

    h = (track_id * 0.618033988749895) % 1.0
    r, g, b = colorsys.hsv_to_rgb(h, 0.85, 1.0)
    return int(r * 255), int(g * 255), int(b * 255)


def draw_cuboid(
    image_rgb: np.ndarray,
    keypoints_2d: np.ndarray,
    color: Color = GT_COLOR,
    thickness: int | None = None,
    draw_indices: bool = True,
    *,
    axis_colored_edges: bool = False,
    mark_front: bool = True,
) -> np.ndarray:
    """Draw the 12 edges of a projected box, its centre and (optionally) keypoint indices.

    Args:
        image_rgb: (H, W, 3) uint8 RGB.
        keypoints_2d: (9, 2) pixels, Objectron order.
        color: RGB edge colour.
        thickness: line width in px (default: from the image size).
        draw_indices: write 0..8 next to the keypoints.
        axis_colored_edges: colour edges by the axis they run along (x red, y green, z blue).
        mark_front: cross the +z (front) face so the orientation is visible.

    Returns:
        A new (H, W, 3) uint8 image.
    """
    img = _check_image(image_rgb)
    kp = np.asarray(keypoints_2d, dtype=np.float64)
    if kp.shape != (NUM_KEYPOINTS, 2):
        raise ValueError(f"keypoints_2d: expected shape (9, 2), got {kp.shape}")
    t = thickness or _auto_thickness(img)
    for k, (i, j) in enumerate(EDGES):
        c = AXIS_COLORS[k // 4] if axis_colored_edges else color
        _line(img, kp[i], kp[j], c, t)
    if mark_front:
        a, b, c_, d = FACES["+z"]
        _line(img, kp[a], kp[c_], color, max(1, t // 2))
        _line(img, kp[b], kp[d], color, max(1, t // 2))
    centre = _pt(kp[0], 4)
    if centre is not None:
        cv2.circle(img, centre, max(2, 2 * t) << 4, color, -1, cv2.LINE_AA, 4)
    if draw_indices:
        fs = _font_scale(img)
        for idx in range(NUM_KEYPOINTS):
            p = _pt(kp[idx] + np.array([2.0, -2.0]), 0)
            if p is not None:
                cv2.putText(
                    img,
                    str(idx),
                    p,
                    cv2.FONT_HERSHEY_SIMPLEX,
                    fs,
                    (255, 255, 255),
                    max(1, t + 1),
                    cv2.LINE_AA,
                )
                cv2.putText(
                    img,
                    str(idx),
                    p,
                    cv2.FONT_HERSHEY_SIMPLEX,
                    fs,
                    (0, 0, 0),
                    max(1, t // 2),
                    cv2.LINE_AA,
                )
    return img


def draw_box_axes(
    image_rgb: np.ndarray, keypoints_2d: np.ndarray, thickness: int | None = None
) -> np.ndarray:
    """Object axes from the projected box alone: centre → the +x, +y, +z face centres (2D means).

    Approximate under perspective (the mean of 4 projected corners is not the projected face
    centre); use :func:`draw_axes` when the pose and camera are known.
    """
    img = _check_image(image_rgb)
    kp = np.asarray(keypoints_2d, dtype=np.float64)
    if kp.shape != (NUM_KEYPOINTS, 2):
        raise ValueError(f"keypoints_2d: expected shape (9, 2), got {kp.shape}")
    t = thickness or _auto_thickness(img) + 1
    for axis, face in enumerate(("+x", "+y", "+z")):
        end = kp[list(FACES[face])].mean(axis=0)
        _line(img, kp[0], end, AXIS_COLORS[axis], t)
    return img


def draw_axes(
    image_rgb: np.ndarray,
    camera: Camera,
    rotation_cv: np.ndarray,
    translation_cv: np.ndarray,
    length: float | np.ndarray = 0.1,
    thickness: int | None = None,
) -> np.ndarray:
    """Draw the object frame's x/y/z axes (red/green/blue) from its pose in the OpenCV frame.

    Args:
        camera: intrinsics of ``image_rgb``.
        rotation_cv: (3, 3) R_cam_from_obj; translation_cv: (3,) origin, OpenCV camera frame.
        length: axis length(s) in the units of ``translation_cv`` (scalar or (3,), e.g.
            ``scale / 2`` to reach the faces).
    """
    img = _check_image(image_rgb)
    R = np.asarray(rotation_cv, dtype=np.float64).reshape(3, 3)
    t = np.asarray(translation_cv, dtype=np.float64).reshape(3)
    L = np.broadcast_to(np.asarray(length, dtype=np.float64), (3,))
    pts = np.vstack([t, t + (R * L).T])  # origin, then the three axis tips
    if np.any(pts[:, 2] <= 1e-6):
        return img  # behind the camera: nothing sensible to draw
    uv = camera.project(pts)
    th = thickness or _auto_thickness(img) + 1
    for axis in range(3):
        _line(img, uv[0], uv[axis + 1], AXIS_COLORS[axis], th)
    return img


def draw_label(
    image_rgb: np.ndarray, text: str, at: Sequence[float], color: Color = (255, 255, 255)
) -> np.ndarray:
    """Write ``text`` with a dark outline at pixel ``at`` (x, y)."""
    img = _check_image(image_rgb)
    p = _pt(np.asarray(at, dtype=np.float64), 0)
    if p is None:
        return img
    fs, t = _font_scale(img), _auto_thickness(img)
    cv2.putText(img, text, p, cv2.FONT_HERSHEY_SIMPLEX, fs, (0, 0, 0), t + 2, cv2.LINE_AA)
    cv2.putText(img, text, p, cv2.FONT_HERSHEY_SIMPLEX, fs, color, t, cv2.LINE_AA)
    return img


def draw_sample(
    sample,
    *,
    color: Color = GT_COLOR,
    draw_indices: bool = True,
    axes: bool = True,
    labels: bool = True,
    scale_to: int | None = None,
) -> np.ndarray:
    """The frame of a :class:`~catpose.structures.Sample` with every GT cuboid, axes and index.

    Args:
        scale_to: upscale small images so that the shorter side is at least this many pixels
            (drawing is done at that size so lines and digits stay legible).
    """
    img = sample.image
    camera = sample.camera
    f = 1.0
    if scale_to and min(img.shape[:2]) < scale_to:
        f = scale_to / min(img.shape[:2])
        w, h = int(round(img.shape[1] * f)), int(round(img.shape[0] * f))
        img = cv2.resize(img, (w, h), interpolation=cv2.INTER_NEAREST)
        camera = camera.resized(w, h)
    out = _check_image(img)
    for obj in sample.objects:
        kp = obj.keypoints_2d * f
        out = draw_cuboid(out, kp, color, draw_indices=draw_indices)
        if axes:
            out = draw_axes(out, camera, obj.rotation_cv, obj.translation_cv, obj.scale / 2)
        if labels:
            tag = obj.category + (" (sym)" if obj.symmetric else "") + (" (mug)" if obj.mug else "")
            top = kp[1:][np.isfinite(kp[1:]).all(1)]
            if len(top):
                out = draw_label(out, tag, (top[:, 0].min(), max(10.0, top[:, 1].min() - 4)), color)
    return out


def project_box(
    camera: Camera, rotation_cv: np.ndarray, translation_cv: np.ndarray, scale: np.ndarray
) -> np.ndarray:
    """(9, 2) pixels of the box ``R · (scale ⊙ unit) + t`` (OpenCV frame); NaN behind the camera."""
    kp = (UNIT_KEYPOINTS * np.asarray(scale, dtype=np.float64)) @ np.asarray(
        rotation_cv
    ).T + np.asarray(translation_cv)
    uv = camera.project(kp)
    uv[kp[:, 2] <= 1e-6] = np.nan
    return uv


def contact_sheet(
    images: Sequence[np.ndarray],
    cols: int = 4,
    tile_size: tuple[int, int] | None = None,
    labels: Sequence[str] | None = None,
    pad: int = 2,
) -> np.ndarray:
    """Tile images into one RGB grid.

    Args:
        images: (H, W, 3) uint8 RGB arrays (any sizes; each is resized to ``tile_size``).
        cols: tiles per row.
        tile_size: (width, height) of each tile (default: the first image's size).
        labels: optional caption per tile.
        pad: pixels of dark border between tiles.
    """
    if not images:
        raise ValueError("contact_sheet: no images")
    tw, th = tile_size or (images[0].shape[1], images[0].shape[0])
    rows = (len(images) + cols - 1) // cols
    sheet = np.full((rows * (th + pad) + pad, cols * (tw + pad) + pad, 3), 24, np.uint8)
    for k, im in enumerate(images):
        tile = _check_image(im)
        if tile.shape[:2] != (th, tw):
            tile = cv2.resize(tile, (tw, th), interpolation=cv2.INTER_AREA)
        if labels is not None and k < len(labels):
            tile = draw_label(tile, labels[k], (3, max(10, th // 12)))
        r, c = divmod(k, cols)
        y, x = pad + r * (th + pad), pad + c * (tw + pad)
        sheet[y : y + th, x : x + tw] = tile
    return sheet


def write_png(path: str | os.PathLike, image_rgb: np.ndarray) -> None:
    """Write an RGB image as PNG (parent folders created)."""
    img = _check_image(image_rgb)
    p = os.fspath(path)
    parent = os.path.dirname(p)
    if parent:
        os.makedirs(parent, exist_ok=True)
    if not cv2.imwrite(p, cv2.cvtColor(img, cv2.COLOR_RGB2BGR)):
        raise ValueError(f"{p}: could not write the image (is the extension .png?)")
