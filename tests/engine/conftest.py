"""Frames with the objects actually drawn (painted cuboid faces), for training tests."""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np
import pytest

from catpose.data.fixtures import make_fixture_sequence
from catpose.geometry.box import FACES

_FACE_COLOURS = {
    "+x": (230, 60, 60), "-x": (60, 200, 60), "+y": (240, 240, 80),
    "-y": (60, 60, 230), "+z": (230, 120, 230), "-z": (60, 220, 220),
}  # fmt: skip


def paint_objects(sample):
    """Draw each object's visible cuboid faces (back-face culled, far to near)."""
    img = (sample.image // 3).copy()
    order = sorted(sample.objects, key=lambda o: -o.translation_cv[2])
    for o in order:
        kp3 = o.keypoints_3d_cv
        kp2 = o.keypoints_2d
        for name, idx in FACES.items():
            idx = list(idx)
            p3 = kp3[idx]
            normal = np.cross(p3[1] - p3[0], p3[2] - p3[0])
            centre = p3.mean(axis=0)
            outward = centre - kp3[0]
            if np.dot(normal, outward) < 0:
                normal = -normal
            if np.dot(normal, centre) >= 0:  # facing away from the camera
                continue
            poly = np.round(kp2[idx]).astype(np.int32)
            cv2.fillConvexPoly(img, poly, _FACE_COLOURS[name])
    return dataclasses.replace(sample, image=img)


def painted_frames(n_frames: int, seed: int = 0, size=(96, 128), categories=("cup", "shoe"), n_objects=1):
    out = []
    per = max(1, n_frames // 4)
    s = seed
    while len(out) < n_frames:
        seq = make_fixture_sequence(per, n_objects, seed=s, size=size, categories=list(categories[s % len(categories):]) + list(categories[:s % len(categories)]))
        out += [paint_objects(f) for f in seq]
        s += 1
    return out[:n_frames]


@pytest.fixture(scope="session")
def painted():
    return painted_frames
