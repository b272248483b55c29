"""Fixtures for the evaluation tests: small synthetic ground-truth / prediction frames."""

from __future__ import annotations

import numpy as np
import pytest

from catpose.evaluation.formats import FrameRecord, ObjectRecord
from catpose.geometry.box import Box
from catpose.geometry.camera import Camera, cv_to_gl
from catpose.geometry.se3 import rotation_y
from catpose.structures import Plane

CAMERA = Camera(500.0, 500.0, 240.0, 320.0, 480, 640)


def make_object(
    category="shoe",
    t_cv=(0.0, 0.05, 1.2),
    yaw=0.3,
    dims=(0.1, 0.12, 0.27),
    visibility=1.0,
    score=None,
    scale_factor=1.0,
    symmetric=None,
) -> ObjectRecord:
    """An object standing upright (+y up = -y_cv) at ``t_cv`` (OpenCV frame, metres).

    ``scale_factor`` scales the 3D keypoints about the camera (a prediction "up to scale").
    """
    flip = np.diag([1.0, -1.0, -1.0])  # object +y up → camera -y (OpenCV y points down)
    box = Box(flip @ rotation_y(yaw), np.asarray(t_cv, float), np.asarray(dims, float))
    kp_cv = box.keypoints
    return ObjectRecord(
        category=category,
        keypoints_2d=CAMERA.project(kp_cv),
        keypoints_3d=cv_to_gl(kp_cv) * scale_factor,
        scale=np.asarray(dims, float) * scale_factor,
        visibility=visibility,
        symmetric=symmetric,
        score=score,
        scale_source=None if score is None else "none",
    )


def as_prediction(obj: ObjectRecord, score=0.9, scale_factor=1.0) -> ObjectRecord:
    return ObjectRecord(
        obj.category,
        obj.keypoints_2d,
        obj.keypoints_3d * scale_factor,
        obj.scale * scale_factor,
        score=score,
        scale_source="none",
    )


def floor_plane(objects_cv_bottom_y: float) -> Plane:
    """Horizontal floor y_cv = const (OpenCV), in the Objectron frame."""
    return Plane(
        cv_to_gl(np.array([0.0, objects_cv_bottom_y, 1.0])), cv_to_gl(np.array([0.0, -1.0, 0.0]))
    )


def frame(objects, fid=0, seq="s", plane=None, camera=CAMERA) -> FrameRecord:
    return FrameRecord(seq, fid, tuple(objects), camera, plane)


@pytest.fixture
def helpers():
    class H:
        pass

    h = H()
    h.camera = CAMERA
    h.make_object = staticmethod(make_object)
    h.as_prediction = staticmethod(as_prediction)
    h.frame = staticmethod(frame)
    h.floor_plane = staticmethod(floor_plane)
    return h
