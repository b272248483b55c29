"""Letterbox / augmentation keep image, camera, 2D keypoints and 3D poses consistent."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from catpose.config import IMAGENET_MEAN, IMAGENET_STD, DataConfig
from catpose.data.fixtures import make_fixture_samples
from catpose.data.transforms import (
    Augmenter,
    affine_sample,
    camera_noise,
    color_jitter,
    flip_sample,
    image_to_tensor,
)
from catpose.geometry.image import letterbox_affine

torch.set_num_threads(1)


def _frame(seed=0, size=(120, 160), n=2):
    return make_fixture_samples(1, n, seed=seed, size=size, categories=["shoe", "cup"])[0]


def _assert_consistent(sample, atol=1e-6):
    for o in sample.objects:
        np.testing.assert_allclose(sample.camera.project(o.keypoints_3d_cv), o.keypoints_2d, atol=atol)
        np.testing.assert_allclose(o.box_cv.keypoints, o.keypoints_3d_cv, atol=1e-9)
        assert np.linalg.det(o.rotation_cv) == pytest.approx(1.0)


@settings(max_examples=25, deadline=None)
@given(scale=st.floats(0.5, 1.5), dx=st.floats(-20, 20), dy=st.floats(-20, 20), flip=st.booleans())
def test_affine_and_flip_keep_projection_consistent(scale, dx, dy, flip):
    s = _frame()
    A = letterbox_affine((120, 160), (96, 128), scale=scale, center=(60 + dx, 80 + dy))
    out = affine_sample(s, A, (96, 128))
    if flip:
        out = flip_sample(out)
    assert out.image.shape == (128, 96, 3) and out.camera.size == (96, 128)
    _assert_consistent(out)


def test_flip_swaps_corner_pairs_and_mirrors_box():
    s = _frame()
    f = flip_sample(s)
    o, fo = s.objects[0], f.objects[0]
    W = s.camera.width
    # corner 1 of the flipped box is the mirror of the old corner 5
    assert fo.keypoints_2d[1, 0] == pytest.approx(W - o.keypoints_2d[5, 0])
    assert fo.keypoints_2d[1, 1] == pytest.approx(o.keypoints_2d[5, 1])
    np.testing.assert_allclose(fo.scale, o.scale)
    np.testing.assert_array_equal(f.image, s.image[:, ::-1])
    _assert_consistent(f)
    _assert_consistent(flip_sample(f))
    np.testing.assert_allclose(flip_sample(f).objects[0].keypoints_2d, o.keypoints_2d, atol=1e-9)


def test_augmenter_train_and_eval():
    s = _frame()
    cfg = DataConfig()
    rng = np.random.default_rng(0)
    for _ in range(5):
        out = Augmenter(cfg, (96, 128), train=True)(s, rng)
        _assert_consistent(out)
    ev = Augmenter(cfg, (96, 128), train=False)(s)
    np.testing.assert_allclose(ev.camera.fx, s.camera.fx * 0.8)


def test_color_jitter_is_bounded_and_changes_image():
    img = np.random.default_rng(0).integers(0, 256, (16, 16, 3), dtype=np.uint8)
    out = color_jitter(img, np.random.default_rng(1), 0.4, 0.1)
    assert out.dtype == np.uint8 and out.shape == img.shape and not np.array_equal(out, img)
    assert np.array_equal(color_jitter(img, np.random.default_rng(1), 0.0, 0.0), img)


def test_camera_noise_blurs_and_adds_noise_of_the_asked_size():
    rng = np.random.default_rng(0)
    img = np.zeros((32, 32, 3), np.uint8)
    img[:, 16:] = 200                                              # a vertical edge
    blurred = camera_noise(img, np.random.default_rng(1), blur=1.0)
    assert blurred[0, 15, 0] > 0 and blurred[0, 16, 0] < 200       # the edge is softened
    assert np.array_equal(blurred[:, :8], img[:, :8])              # flat areas untouched
    flat = np.full((64, 64, 3), 128, np.uint8)
    std = [camera_noise(flat, np.random.default_rng(s), noise=0.04).astype(float).std() for s in range(20)]
    assert 0 < max(std) <= 0.04 * 255 * 1.1 and min(std) < max(std)   # std drawn in [0, noise]
    # disabled effects return the image unchanged and draw nothing from the generator
    state = rng.bit_generator.state
    assert camera_noise(img, rng, 0.0, 0.0) is img and rng.bit_generator.state == state


def test_image_to_tensor_normalises():
    black = image_to_tensor(np.zeros((16, 12, 3), np.uint8))
    assert black.shape == (3, 16, 12) and black.dtype == torch.float32
    np.testing.assert_allclose(black[:, 0, 0].numpy(), -np.array(IMAGENET_MEAN) / np.array(IMAGENET_STD), rtol=1e-5)
