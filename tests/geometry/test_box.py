"""Box: the Objectron fit round-trips exact boxes; batch fit, volume, flips, rotations."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from catpose.geometry import (
    EDGES,
    FACES,
    FLIP_PERMUTATION,
    UNIT_KEYPOINTS,
    Box,
    fit_box_parameters,
    fit_box_parameters_batch,
    keypoint_volume,
    rotation_y,
)

rotvecs = st.lists(st.floats(-3.1, 3.1), min_size=3, max_size=3)
vectors = st.lists(st.floats(-5.0, 5.0), min_size=3, max_size=3)
scales = st.lists(st.floats(0.01, 3.0), min_size=3, max_size=3)


@settings(max_examples=100, deadline=None)
@given(rotvecs, vectors, scales)
def test_fit_round_trip(rotvec, t, scale):
    R = Rotation.from_rotvec(rotvec).as_matrix()
    box = Box(R, t, scale)
    R_fit, t_fit, s_fit = fit_box_parameters(box.keypoints)
    np.testing.assert_allclose(R_fit, R, atol=1e-9)
    np.testing.assert_allclose(t_fit, t, atol=1e-9)
    np.testing.assert_allclose(s_fit, scale, atol=1e-9)
    np.testing.assert_allclose(
        Box.from_keypoints(box.keypoints).keypoints, box.keypoints, atol=1e-9
    )
    assert box.volume == pytest.approx(np.prod(scale), rel=1e-9)
    assert float(keypoint_volume(box.keypoints)) == pytest.approx(np.prod(scale), rel=1e-9)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_batch_fit_equals_lstsq_fit_on_noisy_keypoints(seed):
    rng = np.random.default_rng(seed)
    kp = rng.normal(size=(4, 9, 3))
    R, t, s = fit_box_parameters_batch(kp)
    for i in range(4):
        R_i, t_i, s_i = fit_box_parameters(kp[i])
        np.testing.assert_allclose(R[i], R_i, atol=1e-12)
        np.testing.assert_allclose(t[i], t_i, atol=1e-12)
        np.testing.assert_allclose(s[i], s_i, atol=1e-12)


def test_unit_box_tables_are_consistent():
    # Edges join keypoints differing in exactly their axis; faces hold 4 corners of one side.
    for axis, group in enumerate(np.asarray(EDGES).reshape(3, 4, 2)):
        for i, j in group:
            diff = UNIT_KEYPOINTS[j] - UNIT_KEYPOINTS[i]
            assert diff[axis] == 1.0 and np.count_nonzero(diff) == 1
    for name, corners in FACES.items():
        axis, sign = "xyz".index(name[1]), 1.0 if name[0] == "+" else -1.0
        assert np.all(UNIT_KEYPOINTS[list(corners), axis] == sign * 0.5)
    flipped = UNIT_KEYPOINTS[list(FLIP_PERMUTATION)]
    np.testing.assert_array_equal(flipped, UNIT_KEYPOINTS * [-1, 1, 1])


def test_rotated_about_up_and_scaled_about_origin():
    box = Box(Rotation.random(random_state=0).as_matrix(), [0.1, 0.2, -2.0], [1.0, 2.0, 3.0])
    turned = box.rotated_about_up(0.7)
    np.testing.assert_allclose(turned.rotation, box.rotation @ rotation_y(0.7))
    np.testing.assert_allclose(turned.keypoints[0], box.keypoints[0])
    up = box.keypoints[3] - box.keypoints[1]
    np.testing.assert_allclose(turned.keypoints[3] - turned.keypoints[1], up, atol=1e-12)
    np.testing.assert_allclose(box.scaled_about_origin(2.0).keypoints, 2.0 * box.keypoints)


def test_box_rejects_bad_shapes():
    with pytest.raises(ValueError, match=r"\(3, 3\)"):
        Box(np.eye(4), np.zeros(3), np.ones(3))
    with pytest.raises(ValueError, match=r"\(9, 3\)"):
        fit_box_parameters(np.zeros((8, 3)))
    with pytest.raises(ValueError, match=r"\(N, 9, 3\)"):
        fit_box_parameters_batch(np.zeros((9, 3)))
