"""Rotations and rigid transforms (geometry.se3): proper rotations, exact inverses."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from catpose.geometry.se3 import rigid_inverse, rigid_transform, rotation_x, rotation_y, rotation_z

angles = st.floats(-7.0, 7.0, allow_nan=False)


@settings(max_examples=30, deadline=None)
@given(a=angles, b=angles, c=angles, t=st.lists(st.floats(-5, 5), min_size=3, max_size=3))
def test_rotations_are_proper_and_inverse_is_exact(a, b, c, t):
    R = rotation_z(c) @ rotation_y(b) @ rotation_x(a)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) > 0
    T = rigid_transform(R, t)
    np.testing.assert_allclose(rigid_inverse(T) @ T, np.eye(4), atol=1e-12)
    np.testing.assert_allclose(rigid_inverse(T), np.linalg.inv(T), atol=1e-12)


def test_axes_and_defaults():
    np.testing.assert_allclose(rotation_x(np.pi / 2) @ [0, 1, 0], [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(rotation_y(np.pi / 2) @ [0, 0, 1], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(rotation_z(np.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    assert np.array_equal(rigid_transform(), np.eye(4))
