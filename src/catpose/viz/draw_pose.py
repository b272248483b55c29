"""Overlays of predicted poses: projected cuboid, object axes and a label.

Colours (RGB): edges along the object's x / y / z axes in red / green / blue tones, the front
face (+z) crossed, axes x red, y green, z blue from the box centre; label = category and score.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from catpose.geometry.box import EDGES, FACES
from catpose.geometry.camera import Camera
from catpose.structures import ObjectPose

_EDGE_COLORS = ((230, 60, 60), (60, 200, 60), (70, 110, 240))  # x, y, z edge groups
_AXIS_COLORS = ((255, 0, 0), (0, 255, 0), (0, 0, 255))


def _pt(p: np.ndarray) -> tuple[int, int]:
    return int(round(float(p[0]))), int(round(float(p[1])))


def _finite(p: np.ndarray) -> bool:
    return bool(np.all(np.isfinite(p))) and bool(np.all(np.abs(p) < 1e6))


def draw_cuboid_2d(image: np.ndarray, keypoints_2d: np.ndarray, thickness: int = 2) -> np.ndarray:
    """Draw the 12 edges of a projected cuboid (9, 2) px into ``image`` (H, W, 3) uint8, in place."""
    kp = np.asarray(keypoints_2d, dtype=np.float64)
    for e, (a, b) in enumerate(EDGES):
        if _finite(kp[a]) and _finite(kp[b]):
            cv2.line(image, _pt(kp[a]), _pt(kp[b]), _EDGE_COLORS[e // 4], thickness, cv2.LINE_AA)
    front = FACES["+z"]
    for a, b in ((front[0], front[2]), (front[1], front[3])):
        if _finite(kp[a]) and _finite(kp[b]):
            cv2.line(image, _pt(kp[a]), _pt(kp[b]), _EDGE_COLORS[2], max(1, thickness // 2), cv2.LINE_AA)
    return image


def draw_pose(image: np.ndarray, pose: ObjectPose, camera: Camera, thickness: int = 2,
              label: bool = True) -> np.ndarray:
    """Draw one pose (cuboid, axes, label) into ``image`` (H, W, 3) uint8 RGB, in place."""
    draw_cuboid_2d(image, pose.keypoints_2d, thickness)
    R, t, s = pose.rotation_cv, pose.translation_cv, np.asarray(pose.scale, dtype=np.float64)
    ends = t + (R * (0.5 * s)).T  # (3, 3): end of each half axis
    if t[2] > 0 and np.all(ends[:, 2] > 0):
        o = camera.project(t)
        for axis, end in enumerate(camera.project(ends)):
            if _finite(o) and _finite(end):
                cv2.arrowedLine(image, _pt(o), _pt(end), _AXIS_COLORS[axis], thickness, cv2.LINE_AA,
                                tipLength=0.15)
    if label:
        top = pose.keypoints_2d[np.argmin(pose.keypoints_2d[:, 1])]
        if _finite(top):
            x, y = _pt(top)
            text = f"{pose.category} {pose.score:.2f}"
            cv2.putText(image, text, (x, max(12, y - 4)), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                        (255, 255, 255), 1, cv2.LINE_AA)
    return image


def draw_poses(image_rgb: np.ndarray, poses: Sequence[ObjectPose], camera: Camera,
               thickness: int = 2) -> np.ndarray:
    """A copy of ``image_rgb`` (H, W, 3) uint8 with every pose drawn on it."""
    out = np.ascontiguousarray(image_rgb).copy()
    for p in poses:
        draw_pose(out, p, camera, thickness)
    return out
