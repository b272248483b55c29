"""Plane rescaling, viewpoint, symmetric IoU, 2D projection error, ADD/ADD-S."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from catpose.geometry import (
    FLIP_PERMUTATION,
    Box,
    add,
    adds,
    angle_errors,
    box_points,
    camera_ray_batch,
    iou3d,
    plane_scale,
    plane_scale_batch,
    projection_error_2d,
    projection_error_2d_batch,
    symmetric_best_rotation,
    symmetric_iou3d,
    symmetric_rotations,
    viewpoint,
    viewpoint_batch,
    viewpoint_error,
)


def box_seen_from(ray_in_box: np.ndarray, rotation: np.ndarray, scale) -> np.ndarray:
    """Keypoints (camera frame) of a box whose frame sees the camera origin at ``ray_in_box``."""
    t = -rotation @ np.asarray(ray_in_box, float)
    return Box(rotation, t, np.asarray(scale, float)).keypoints


# -- plane rescaling ---------------------------------------------------------------------------


def test_plane_scale_seats_the_box_on_the_plane():
    rng = np.random.default_rng(0)
    normal = np.array([0.1, 0.95, -0.2])
    normal /= np.linalg.norm(normal)
    # A box resting on the plane n·x = c·n, then shrunk towards the camera by 0.4.
    R = Rotation.align_vectors([normal], [[0.0, 1.0, 0.0]])[0].as_matrix()
    R = R @ Rotation.from_euler("y", rng.uniform(0, 360), degrees=True).as_matrix()
    center = np.array([0.2, -0.8, -2.5])
    scale = np.array([0.4, 0.3, 0.5])
    resting = Box(R, center + normal * scale[1] / 2, scale).keypoints
    s = plane_scale(0.4 * resting, center, normal)
    assert abs(s - 1 / 0.4) < 1e-9
    seated = s * 0.4 * resting
    bottom = np.sort(seated[1:] @ normal)[:4]
    np.testing.assert_allclose(bottom, center @ normal, atol=1e-9)


def test_plane_scale_batch_matches_single():
    rng = np.random.default_rng(1)
    boxes = rng.normal(size=(5, 9, 3)) + [0, 0, -3]
    centers = rng.normal(size=(5, 3)) + [0, -1, -3]
    normals = rng.normal(size=(5, 3))
    got = plane_scale_batch(boxes, centers, normals)
    for i in range(5):
        assert got[i] == pytest.approx(plane_scale(boxes[i], centers[i], normals[i]), abs=1e-15)
    with pytest.raises(ValueError, match=r"\(5, 3\)"):
        plane_scale_batch(boxes, centers[:4], normals)


# -- viewpoint ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("ray", "azimuth", "elevation"),
    [
        ([0, 0, 2], 90.0, 0.0),  # camera straight in front of the +z (front) face
        ([3, 0, 0], 0.0, 0.0),  # in front of the +x face
        ([-3, 0, 0], 180.0, 0.0),  # in front of the -x face
        ([0, 0, -2], -90.0, 0.0),  # behind the box (-z face)
        ([0, 2, 2], 90.0, 45.0),  # front, 45° above
        ([1, -1, 0], 0.0, -45.0),  # +x side, 45° below
        ([1, 0, 1], 45.0, 0.0),
    ],
)
def test_viewpoint_of_constructed_cameras(ray, azimuth, elevation):
    rng = np.random.default_rng(2)
    R = Rotation.random(random_state=rng).as_matrix()
    kp = box_seen_from(ray, R, [0.3, 0.6, 0.45])
    np.testing.assert_allclose(camera_ray_batch(kp[None])[0], ray, atol=1e-9)
    az, el = viewpoint(kp)
    assert angle_errors(az, el, azimuth, elevation)[0] < 1e-9  # ±180 are the same azimuth
    assert el == pytest.approx(elevation, abs=1e-9)


def test_viewpoint_is_invariant_to_scale_about_the_camera():
    rng = np.random.default_rng(3)
    kp = box_seen_from(rng.normal(size=3), Rotation.random(random_state=rng).as_matrix(), [1, 2, 3])
    noisy = kp + rng.normal(size=kp.shape) * 0.01
    np.testing.assert_allclose(viewpoint(3.7 * noisy), viewpoint(noisy), atol=1e-9)
    both = viewpoint_batch(np.stack([kp, noisy]))
    assert both.shape == (2, 2)
    np.testing.assert_allclose(both[0], viewpoint(kp), atol=1e-12)


def test_viewpoint_error_wraps_azimuth():
    assert angle_errors(179.0, 10.0, -179.0, 4.0) == (pytest.approx(2.0), pytest.approx(6.0))
    assert angle_errors(-90.0, 0.0, 90.0, 0.0)[0] == pytest.approx(180.0)
    assert angle_errors(10.0, 0.0, 200.0 - 360.0, 0.0)[0] == pytest.approx(170.0)
    # 4-fold symmetry: errors are taken to the nearest symmetric copy (period 90°).
    assert angle_errors(0.0, 0.0, 89.0, 0.0, symmetric_n=4)[0] == pytest.approx(1.0)
    assert angle_errors(0.0, 0.0, 90.0, 0.0, symmetric_n=4)[0] == pytest.approx(0.0, abs=1e-12)
    assert angle_errors(0.0, 0.0, 135.0, 0.0, symmetric_n=4)[0] == pytest.approx(45.0)
    with pytest.raises(ValueError, match="symmetric_n"):
        angle_errors(0.0, 0.0, 1.0, 0.0, symmetric_n=0)


def test_viewpoint_error_of_boxes():
    R = np.eye(3)
    front = box_seen_from([0, 0, 2], R, [1, 1, 1])  # azimuth 90
    side = box_seen_from([2, 0, 0], R, [1, 1, 1])  # azimuth 0
    above = box_seen_from([0, 2, 2], R, [1, 1, 1])  # elevation 45
    assert viewpoint_error(front, side) == (pytest.approx(90.0), pytest.approx(0.0, abs=1e-9))
    assert viewpoint_error(front, side, symmetric_n=4)[0] == pytest.approx(0.0, abs=1e-9)
    assert viewpoint_error(front, above) == (pytest.approx(0.0, abs=1e-9), pytest.approx(45.0))


# -- symmetric IoU -----------------------------------------------------------------------------


def test_symmetric_rotations_turn_about_the_up_axis_through_the_centre():
    rng = np.random.default_rng(4)
    box = Box(Rotation.random(random_state=rng).as_matrix(), rng.normal(size=3), [0.5, 1.0, 0.3])
    rotated = symmetric_rotations(box.keypoints, 100)
    assert rotated.shape == (100, 9, 3)
    np.testing.assert_allclose(rotated[0], box.keypoints, atol=1e-12)
    np.testing.assert_allclose(rotated[-1], box.keypoints, atol=1e-12)  # 2π
    np.testing.assert_allclose(
        rotated[:, 0], np.broadcast_to(box.translation, (100, 3)), atol=1e-12
    )
    angle = 2 * np.pi * 17 / 99
    np.testing.assert_allclose(rotated[17], box.rotated_about_up(angle).keypoints, atol=1e-12)


def test_symmetric_iou_recovers_a_turn_on_the_grid():
    rng = np.random.default_rng(5)
    gt = Box(Rotation.random(random_state=rng).as_matrix(), [0, 0, -2], [0.3, 0.9, 0.6])
    pred = gt.rotated_about_up(-2 * np.pi * 23 / 99).keypoints
    plain = iou3d(pred, gt.keypoints)
    best, rotated = symmetric_best_rotation(pred, gt.keypoints)
    assert plain < 0.9
    assert best == pytest.approx(1.0, abs=1e-9)
    assert iou3d(rotated, gt.keypoints) == pytest.approx(best, abs=1e-12)
    assert symmetric_iou3d(pred, gt.keypoints) == pytest.approx(best, abs=1e-15)


def test_symmetric_iou_is_at_least_the_plain_iou():
    rng = np.random.default_rng(6)
    for _ in range(3):
        gt = Box(Rotation.random(random_state=rng).as_matrix(), rng.normal(size=3) * 0.1, [1, 2, 1])
        pred = Box(
            Rotation.random(random_state=rng).as_matrix(), rng.normal(size=3) * 0.1, [1, 2, 1]
        )
        sym = symmetric_iou3d(pred.keypoints, gt.keypoints, num_angles=30)
        assert sym >= iou3d(pred.keypoints, gt.keypoints) - 1e-15


# -- 2D and 3D errors --------------------------------------------------------------------------


def test_projection_error_2d_excludes_the_centre():
    rng = np.random.default_rng(7)
    gt = rng.uniform(size=(9, 2))
    pred = gt.copy()
    pred[1:] += [0.03, -0.04]
    pred[0] += 0.5  # the centre does not count
    assert projection_error_2d(pred, gt) == pytest.approx(0.05)
    pred[3] += [0.08, 0.0]  # one corner moved further: +0.08·? on its distance
    expected = (7 * 0.05 + np.hypot(0.11, -0.04)) / 8
    assert projection_error_2d(pred, gt) == pytest.approx(expected)
    assert projection_error_2d_batch(pred[None], gt[None])[0] == pytest.approx(expected)
    with pytest.raises(ValueError, match=r"\(9, 2\)"):
        projection_error_2d(pred[:8], gt[:8])


def test_add_and_adds():
    rng = np.random.default_rng(8)
    gt = Box(Rotation.random(random_state=rng).as_matrix(), [0, 0, -2], [0.3, 0.5, 0.4]).keypoints
    shift = np.array([0.01, -0.02, 0.02])
    assert add(gt + shift, gt) == pytest.approx(0.03)
    assert adds(gt + shift, gt) <= add(gt + shift, gt) + 1e-15
    mirrored = gt[list(FLIP_PERMUTATION)]  # same point set, other correspondence
    assert add(mirrored, gt) > 0.1
    assert adds(mirrored, gt) == pytest.approx(0.0, abs=1e-15)
    # Dense lattice: translation still gives ADD = |shift|; a quarter turn of a box with a
    # square cross-section maps the lattice onto itself, so ADD-S is 0 while ADD is not.
    assert add(gt + shift, gt, samples_per_axis=4) == pytest.approx(0.03)
    square = Box(np.eye(3), [0, 0, -2], [0.4, 0.5, 0.4])
    turned = square.rotated_about_up(np.pi / 2).keypoints
    assert add(turned, square.keypoints, samples_per_axis=4) > 0.1
    assert adds(turned, square.keypoints, samples_per_axis=4) == pytest.approx(0.0, abs=1e-12)
    assert box_points(gt, 2).shape == (8, 3)
    np.testing.assert_allclose(
        np.sort(box_points(gt, 2), axis=0), np.sort(gt[1:], axis=0), atol=1e-15
    )
    with pytest.raises(ValueError, match="samples_per_axis"):
        add(gt, gt, samples_per_axis=1)


def test_bad_shapes_are_rejected():
    with pytest.raises(ValueError, match=r"\(9, 3\)"):
        viewpoint(np.zeros((8, 3)))
    with pytest.raises(ValueError, match=r"\(9, 3\)"):
        plane_scale(np.zeros((9, 2)), np.zeros(3), np.ones(3))
    with pytest.raises(ValueError, match=r"\(9, 3\)"):
        symmetric_iou3d(np.zeros((9, 3)), np.zeros((3, 9)))
    with pytest.raises(ValueError, match=r"\(N, 9, 3\)"):
        viewpoint_batch(np.zeros((9, 3)))


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3),
    st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3).filter(
        lambda v: np.linalg.norm(v) > 0.1
    ),
    st.lists(st.floats(0.1, 2.0), min_size=3, max_size=3),
)
def test_viewpoint_recovers_the_ray(rotvec, ray, scale):
    kp = box_seen_from(ray, Rotation.from_rotvec(rotvec).as_matrix(), scale)
    x, y, z = ray
    az, el = viewpoint(kp)
    if np.hypot(x, z) > 1e-3:
        assert angle_errors(az, 0.0, np.degrees(np.arctan2(z, x)), 0.0)[0] < 1e-6
    assert el == pytest.approx(np.degrees(np.arctan2(y, np.hypot(x, z))), abs=1e-6)


def test_viewpoint_of_degenerate_box_is_nan_not_an_exception():
    from catpose.geometry import UNIT_KEYPOINTS, viewpoint_error
    from catpose.geometry.metrics import viewpoint_batch

    flat = UNIT_KEYPOINTS * [1.0, 0.0, 1.0] + [0.0, 0.0, -2.0]  # zero height
    good = UNIT_KEYPOINTS + [0.0, 0.0, -2.0]
    out = viewpoint_batch(np.stack([flat, good]))
    assert np.isnan(out[0]).all() and np.allclose(out[1], [90.0, 0.0])
    d_az, d_el = viewpoint_error(flat, good)
    assert np.isnan(d_az) and np.isnan(d_el)


def test_symmetric_iou_of_zero_height_box_is_zero_not_an_exception():
    from catpose.geometry import UNIT_KEYPOINTS, symmetric_iou3d

    flat = UNIT_KEYPOINTS * [1.0, 0.0, 1.0] + [0.0, 0.0, -2.0]
    assert symmetric_iou3d(flat, UNIT_KEYPOINTS + [0.0, 0.0, -2.0]) == 0.0
