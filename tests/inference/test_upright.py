"""The upright pose fit: a box standing on a known ground plane, from its 2D keypoints."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from catpose.config import DecodeConfig
from catpose.geometry.box import Box
from catpose.geometry.camera import Camera, cv_to_gl
from catpose.inference.pose import (
    PoseSolution,
    keypoint_size,
    metric_scale,
    plane_basis_cv,
    solve_pnp,
    solve_upright,
    upright_or_free,
)
from catpose.structures import Plane

CAM = Camera(500.0, 500.0, 240.0, 320.0, 480, 640)
IDS = np.arange(1, 9)


def _standing_box(tilt_deg: float, yaw_deg: float, scale=(0.3, 0.4, 0.2), tilt_box_deg: float = 0.0):
    """A box on a plane seen from above, OpenCV frame; ``tilt_box_deg`` tips the box on the plane."""
    # plane normal (object up) tipped toward the camera: the camera looks down at the table
    tip = Rotation.from_euler("x", tilt_deg, degrees=True).as_matrix()
    up = tip @ np.array([0.0, -1.0, 0.0])  # OpenCV: image up is -y
    foot = np.array([0.05, 0.1, 1.6])
    R_up = tip @ Rotation.from_euler("x", 180, degrees=True).as_matrix()  # object +y -> camera -y
    R = R_up @ Rotation.from_euler("y", yaw_deg, degrees=True).as_matrix()
    R = R @ Rotation.from_euler("z", tilt_box_deg, degrees=True).as_matrix()
    s = np.asarray(scale)
    center = foot + 0.5 * s[1] * up
    box = Box(R, center, s)
    plane = Plane(cv_to_gl(foot), cv_to_gl(up))
    return box, plane


def _rot_err_deg(Ra, Rb):
    return float(np.degrees(Rotation.from_matrix(Ra.T @ Rb).magnitude()))


def test_plane_basis_is_orthonormal_and_faces_the_camera():
    _, plane = _standing_box(40, 10)
    c, n, e1, e2 = plane_basis_cv(plane)
    B = np.stack([e1, e2, n], axis=1)
    np.testing.assert_allclose(B.T @ B, np.eye(3), atol=1e-12)
    assert np.linalg.det(B) == pytest.approx(1.0)
    assert float(-c @ n) > 0  # the camera is on the normal's side
    flipped = Plane(plane.center_gl, -plane.normal_gl)  # the sign of the given normal does not matter
    np.testing.assert_allclose(plane_basis_cv(flipped)[1], n)


@settings(max_examples=20, deadline=None)
@given(tilt=st.floats(15, 75), yaw=st.floats(-180, 180), sx=st.floats(0.1, 0.6), sz=st.floats(0.1, 0.6))
def test_upright_fit_recovers_a_standing_box_exactly(tilt, yaw, sx, sz):
    box, plane = _standing_box(tilt, yaw, (sx, 0.35, sz))
    uv = CAM.project(box.keypoints)
    dims = box.scale / box.scale[1]
    free = solve_pnp(uv[1:], IDS, dims, CAM)
    up = solve_upright(uv[1:], IDS, dims, CAM, plane, free)
    assert up is not None and up.method == "upright"
    assert up.reprojection_error_px < 1e-4
    factor, source = metric_scale(up.keypoints_3d_cv, plane=plane)  # it already stands on the plane
    assert source == "ground_plane" and factor == pytest.approx(box.scale[1], rel=1e-5)
    np.testing.assert_allclose(up.keypoints_3d_cv * factor, box.keypoints, atol=1e-5)


def test_upright_fit_halves_the_rotation_error_of_free_pnp_on_noisy_keypoints():
    rng = np.random.default_rng(0)
    rot = {"free": [], "upright": []}
    depth = {"free": [], "upright": []}
    for k in range(40):
        box, plane = _standing_box(20 + k, 9 * k)
        uv = CAM.project(box.keypoints)[1:] + rng.normal(0, 3.0, (8, 2))
        dims = box.scale / box.scale[1]
        free = solve_pnp(uv, IDS, dims, CAM)
        up = solve_upright(uv, IDS, dims, CAM, plane, free)
        for name, sol in (("free", free), ("upright", up)):
            factor, _ = metric_scale(sol.keypoints_3d_cv, plane=plane)
            rot[name].append(_rot_err_deg(sol.rotation_cv, box.rotation))
            depth[name].append(abs(np.linalg.norm(sol.translation_cv * factor) / np.linalg.norm(box.translation) - 1))
    # two of the three rotation angles are given by the plane: only the yaw is left to the noise
    assert np.median(rot["upright"]) < 0.5 * np.median(rot["free"])
    assert np.median(depth["upright"]) < 1.25 * np.median(depth["free"]) + 1e-3


def test_a_tilted_box_keeps_its_free_pose():
    box, plane = _standing_box(35, 30, tilt_box_deg=25)  # leaning at 25 degrees
    uv = CAM.project(box.keypoints)[1:]
    dims = box.scale / box.scale[1]
    free = solve_pnp(uv, IDS, dims, CAM)
    span = keypoint_size(uv)
    assert span == pytest.approx(float(np.max(np.ptp(uv, axis=0))))
    kept = upright_or_free(free, uv, IDS, CAM, plane, 0.05 * span)
    assert kept is free and _rot_err_deg(kept.rotation_cv, box.rotation) < 1e-4
    forced = upright_or_free(free, uv, IDS, CAM, plane, np.inf)
    assert forced.method == "upright" and forced.reprojection_error_px > 0.05 * span
    # a missing keypoint (NaN row) does not make the size NaN (which would accept any fit)
    holed = uv.copy()
    holed[2] = np.nan
    assert np.isfinite(keypoint_size(holed)) and keypoint_size(np.full((3, 2), np.nan)) == 0.0
    assert upright_or_free(free, holed, IDS, CAM, plane, 0.05 * keypoint_size(holed)) is free


def test_upright_decode_options_are_validated():
    assert DecodeConfig().upright is False
    assert DecodeConfig(upright=True, upright_tolerance=0.1).upright_tolerance == 0.1
    with pytest.raises(ValueError, match="upright"):
        DecodeConfig(upright="yes")
    with pytest.raises(ValueError, match="upright_tolerance"):
        DecodeConfig(upright_tolerance=-0.1)
    with pytest.raises(ValueError, match="upright_robust"):
        DecodeConfig(upright_robust=-0.05)
    with pytest.raises(ValueError, match="upright_yaw_starts"):
        DecodeConfig(upright_yaw_starts=0)
    with pytest.raises(ValueError, match="upright_yaw_starts: expected an integer"):
        DecodeConfig(upright_yaw_starts=2.5)
    box, plane = _standing_box(35, 30)
    uv = CAM.project(box.keypoints)[1:]
    free = solve_pnp(uv, IDS, box.scale / box.scale[1], CAM)
    with pytest.raises(ValueError, match="robust_scale_px"):
        solve_upright(uv, IDS, free.dims, CAM, plane, free, robust_scale_px=0.0)
    with pytest.raises(ValueError, match="yaw_starts"):
        solve_upright(uv, IDS, free.dims, CAM, plane, free, yaw_starts=0)


def test_the_robust_fit_is_pulled_less_by_one_misplaced_corner():
    rng = np.random.default_rng(1)
    err = {"squares": [], "cauchy": []}
    for k in range(12):
        box, plane = _standing_box(25 + 3 * k, 17 * k)
        uv = CAM.project(box.keypoints)[1:] + rng.normal(0, 0.5, (8, 2))
        uv[k % 8] += 0.3 * keypoint_size(uv) * np.array([1.0, -0.6])  # one corner far off
        dims = box.scale / box.scale[1]
        free = solve_pnp(uv, IDS, dims, CAM)
        for name, c in (("squares", None), ("cauchy", 0.05 * keypoint_size(uv))):
            up = solve_upright(uv, IDS, dims, CAM, plane, free, robust_scale_px=c)
            factor, _ = metric_scale(up.keypoints_3d_cv, plane=plane)
            err[name].append(np.linalg.norm(up.translation_cv * factor - box.translation))
    assert np.median(err["cauchy"]) < 0.5 * np.median(err["squares"])


def test_more_yaw_starts_find_the_box_from_a_free_pose_half_a_turn_off():
    box, plane = _standing_box(40, 20, (0.3, 0.4, 0.4))
    uv = CAM.project(box.keypoints)[1:]
    dims = box.scale / box.scale[1]
    exact = solve_pnp(uv, IDS, dims, CAM)
    turn = Rotation.from_euler("y", 180, degrees=True).as_matrix()
    wrong = PoseSolution(exact.rotation_cv @ turn, exact.translation_cv, dims, 0.0, 8, "iterative")
    one = solve_upright(uv, IDS, dims, CAM, plane, wrong)
    four = solve_upright(uv, IDS, dims, CAM, plane, wrong, yaw_starts=4)
    assert four.reprojection_error_px < 1e-3 and _rot_err_deg(four.rotation_cv, box.rotation) < 1e-2
    # one start: stuck in the wrong basin, where the box shrinks toward a point (refused as collapsed)
    assert one is None


def test_an_upright_fit_that_collapses_to_a_point_is_refused():
    # A false book detection of a 480x640 val frame (session 30): keypoints bunched in ~40 px, a free
    # pose 8 px across; unguarded, the fit shrank the box to a point (1e-13 px, metric scale 0).
    pts = np.array([[210.55, 268.86], [205.81, 275.86], [209.96, 257.29], [205.11, 265.25],
                    [211.08, 269.94], [198.06, 277.75], [211.77, 257.15], [197.63, 265.84],
                    [207.50, 278.14], [205.39, 265.39], [238.62, 280.67], [238.62, 280.67],
                    [225.68, 279.10], [205.39, 265.39], [238.62, 280.67], [238.62, 280.67]])
    ids = np.tile(np.arange(1, 9), 2)
    dims = np.array([7.5136, 1.0, 10.6656])
    cam = Camera(480.4614, 480.4614, 240.2316, 330.8763, 480, 640)
    plane = Plane(np.array([0.0016, 0.0344, -1.6128]), np.array([-0.9461, -0.0697, 0.3164]))
    R = np.array([[0.0345, 0.2501, -0.9676], [-0.0322, 0.968, 0.249], [0.9989, 0.0226, 0.0415]])
    R = Rotation.from_matrix(R).as_matrix()  # re-orthonormalised after rounding
    free = PoseSolution(R, np.array([-35.5684, -85.0573, 691.669]), dims, 14.97, 16, "iterative")
    assert solve_upright(pts, ids, dims, cam, plane, free) is None
    assert upright_or_free(free, pts, ids, cam, plane, tolerance_px=2.0) is free
