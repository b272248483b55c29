"""catpose.viz.overlay (drawn by `catpose data show` and by other areas)."""

from __future__ import annotations

import numpy as np
import pytest

from catpose.viz.overlay import (
    contact_sheet,
    draw_axes,
    draw_box_axes,
    draw_cuboid,
    draw_sample,
    project_box,
)


def test_draw_cuboid_draws_edges_without_touching_input(frames):
    s = frames[0]
    img = np.zeros_like(s.image)
    out = draw_cuboid(img, s.objects[0].keypoints_2d, (0, 255, 0), 1, draw_indices=False)
    assert img.sum() == 0 and out[..., 1].sum() > 0
    # a point on edge (1, 5) is green
    a, b = s.objects[0].keypoints_2d[[1, 5]]
    m = np.round((a + b) / 2).astype(int)
    if 0 <= m[0] < img.shape[1] and 0 <= m[1] < img.shape[0]:
        assert out[m[1], m[0], 1] > 0
    with pytest.raises(ValueError, match=r"expected shape \(9, 2\)"):
        draw_cuboid(img, np.zeros((8, 2)))


def test_non_finite_and_far_points_are_safe(frames):
    kp = frames[0].objects[0].keypoints_2d.copy()
    kp[3] = np.nan
    kp[4] = [1e12, -1e12]
    draw_cuboid(frames[0].image, kp)
    draw_box_axes(frames[0].image, kp)


def test_axes_sample_and_sheet(frames):
    s = frames[0]
    o = s.objects[0]
    img = draw_axes(np.zeros_like(s.image), s.camera, o.rotation_cv, o.translation_cv, o.scale / 2)
    assert img[..., 0].sum() > 0 and img[..., 2].sum() > 0
    np.testing.assert_allclose(
        project_box(s.camera, o.rotation_cv, o.translation_cv, o.scale), o.keypoints_2d, atol=1e-6
    )
    big = draw_sample(s, scale_to=256)
    assert min(big.shape[:2]) == 256
    sheet = contact_sheet(
        [s.image, big, s.image], cols=2, tile_size=(48, 64), labels=["a", "b", "c"]
    )
    assert sheet.shape == (2 * 66 + 2, 2 * 50 + 2, 3)
