"""Overlays of predicted poses: projected cuboid, object axes and a label.

Built on :mod:`catpose.viz.overlay`: edges coloured by the object axis they run along (x red,
y green, z blue), the front face (+z) crossed, the object axes from the box centre to the
faces, and the category and score above the box.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from catpose.geometry.camera import Camera
from catpose.structures import ObjectPose
from catpose.viz.overlay import PRED_COLOR, draw_axes, draw_cuboid, draw_label


def draw_pose(image: np.ndarray, pose: ObjectPose, camera: Camera, thickness: int = 2,
              label: bool = True) -> np.ndarray:
    """A copy of ``image`` (H, W, 3) uint8 RGB with one pose (cuboid, axes, label) drawn."""
    out = draw_cuboid(image, pose.keypoints_2d, PRED_COLOR, thickness, draw_indices=False,
                      axis_colored_edges=True)
    out = draw_axes(out, camera, pose.rotation_cv, pose.translation_cv,
                    0.5 * np.asarray(pose.scale, dtype=np.float64), thickness)
    if label:
        kp = np.asarray(pose.keypoints_2d, dtype=np.float64)
        top = kp[np.argmin(kp[:, 1])]
        if np.all(np.isfinite(top)):
            name = f"{pose.category} ({pose.subclass})" if pose.subclass else pose.category
            out = draw_label(out, f"{name} {pose.score:.2f}", (top[0], max(12.0, top[1] - 4)))
    return out


def draw_poses(image_rgb: np.ndarray, poses: Sequence[ObjectPose], camera: Camera,
               thickness: int = 2) -> np.ndarray:
    """A copy of ``image_rgb`` (H, W, 3) uint8 with every pose drawn on it."""
    out = np.ascontiguousarray(image_rgb)
    for p in poses:
        out = draw_pose(out, p, camera, thickness)
    return out
