"""Pure-numpy geometry: boxes, cameras and frames, 3D IoU, viewpoint and error metrics.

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
    rotation_y,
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
    "rotation_y",
]
