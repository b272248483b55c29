"""Letterbox, affine maps, warping and normalisation (shared by augmentation and the predictor)."""

from __future__ import annotations

import numpy as np
import pytest

from catpose.config import IMAGENET_MEAN, IMAGENET_STD
from catpose.geometry.image import (
    apply_affine,
    invert_affine,
    letterbox_affine,
    normalize_image,
    warp_image,
)


def test_letterbox_centre_fit_and_inverse():
    A = letterbox_affine((480, 640), (96, 128))
    np.testing.assert_allclose(apply_affine(A, [240, 320]), [48, 64])
    np.testing.assert_allclose(apply_affine(A, [[0, 0], [480, 640]]), [[0, 0], [96, 128]])
    A = letterbox_affine((640, 480), (256, 256))  # landscape into a square: CenterNet's W / max(h, w)
    assert A[0, 0] == pytest.approx(256 / 640)
    np.testing.assert_allclose(apply_affine(invert_affine(A), apply_affine(A, [[3.0, 7.0]])), [[3.0, 7.0]])


def test_warp_uses_pixel_centre_model():
    img = np.zeros((20, 20, 3), np.uint8)
    img[5, 8] = 255  # pixel centre at continuous (8.5, 5.5)
    A = np.array([[2.0, 0.0, 3.0], [0.0, 2.0, 1.0]])
    out = warp_image(img, A, (50, 50))[..., 0].astype(float)
    ys, xs = np.nonzero(out)
    cx = (out[ys, xs] * (xs + 0.5)).sum() / out[ys, xs].sum()
    cy = (out[ys, xs] * (ys + 0.5)).sum() / out[ys, xs].sum()
    np.testing.assert_allclose([cx, cy], apply_affine(A, [8.5, 5.5]), atol=0.05)
    small = warp_image(np.full((400, 300, 3), 77, np.uint8), letterbox_affine((300, 400), (30, 40)), (30, 40))
    assert small.shape == (40, 30, 3) and np.all(small == 77)  # INTER_AREA path, no border


def test_normalize_image():
    x = normalize_image(np.zeros((4, 3, 3), np.uint8), IMAGENET_MEAN, IMAGENET_STD)
    assert x.shape == (4, 3, 3) and x.dtype == np.float32
    np.testing.assert_allclose(x[0, 0], -np.array(IMAGENET_MEAN) / np.array(IMAGENET_STD), rtol=1e-6)
    white = normalize_image(np.full((1, 1, 3), 255, np.uint8), (0, 0, 0), (1, 1, 1))
    np.testing.assert_allclose(white, 1.0)
