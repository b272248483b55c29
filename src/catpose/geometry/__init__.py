"""Pure-numpy geometry: boxes, cameras and frames, 3D IoU, viewpoint and error metrics; and
:mod:`catpose.geometry.image` (letterbox / affine image transforms, numpy + OpenCV, imported on
its own).

Imports nothing from the rest of catpose.
"""

from catpose.geometry.box import (
    EDGES,
    FACES,
    FLIP_PERMUTATION,
    NUM_KEYPOINTS,
    UNIT_KEYPOINTS,
    Box,
    fit_box_parameters,
)
from catpose.geometry.camera import (
    M_CV_TO_GL,
    Camera,
    cv_to_gl,
    gl_to_cv,
    portrait_resize_factor,
    rotation_cv_to_gl,
    rotation_gl_to_cv,
)
from catpose.geometry.iou import (
    fit_box_parameters_batch,
    iou3d,
    iou3d_batch,
    iou3d_reference,
    keypoint_volume,
)
from catpose.geometry.metrics import (
    add,
    adds,
    angle_errors,
    box_points,
    camera_ray_batch,
    plane_scale,
    plane_scale_batch,
    projection_error_2d,
    projection_error_2d_batch,
    rotations_about_axis,
    symmetric_best_rotation,
    symmetric_iou3d,
    symmetric_rotations,
    viewpoint,
    viewpoint_batch,
    viewpoint_error,
)
from catpose.geometry.se3 import (
    rigid_inverse,
    rigid_transform,
    rotation_x,
    rotation_y,
    rotation_z,
)

__all__ = [
    "EDGES",
    "FACES",
    "FLIP_PERMUTATION",
    "M_CV_TO_GL",
    "NUM_KEYPOINTS",
    "UNIT_KEYPOINTS",
    "Box",
    "Camera",
    "cv_to_gl",
    "fit_box_parameters",
    "gl_to_cv",
    "portrait_resize_factor",
    "rotation_cv_to_gl",
    "rotation_gl_to_cv",
    # rotations and rigid transforms
    "rigid_inverse",
    "rigid_transform",
    "rotation_x",
    "rotation_y",
    "rotation_z",
    # 3D IoU and metrics
    "add",
    "adds",
    "angle_errors",
    "box_points",
    "camera_ray_batch",
    "fit_box_parameters_batch",
    "iou3d",
    "iou3d_batch",
    "iou3d_reference",
    "keypoint_volume",
    "plane_scale",
    "plane_scale_batch",
    "projection_error_2d",
    "projection_error_2d_batch",
    "rotations_about_axis",
    "symmetric_best_rotation",
    "symmetric_iou3d",
    "symmetric_rotations",
    "viewpoint",
    "viewpoint_batch",
    "viewpoint_error",
]
