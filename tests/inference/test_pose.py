"""PnP, keypoint lifting, sampling PnP and metric scale on exact and perturbed keypoints."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from catpose.geometry.box import Box
from catpose.geometry.camera import Camera, gl_to_cv
from catpose.inference import pose as pose_mod
from catpose.inference.pose import (
    ground_plane_scale,
    lift_keypoints,
    metric_scale,
    solve_pnp,
    solve_pose_sampling,
)
from catpose.structures import Plane

CAM = Camera(500.0, 520.0, 240.0, 320.0, 480, 640)
IDS = np.arange(1, 9)


def _scene(euler=(20, 35, -10), t=(0.1, -0.05, 2.0), scale=(0.35, 0.5, 0.65)):
    R = Rotation.from_euler("xyz", euler, degrees=True).as_matrix()
    box = Box(R, np.asarray(t), np.asarray(scale))
    return box, CAM.project(box.keypoints)


def _rot_err_deg(Ra, Rb):
    return float(np.degrees(Rotation.from_matrix(Ra.T @ Rb).magnitude()))


@pytest.mark.parametrize("method", ["iterative", "epnp", "sqpnp"])
def test_pnp_recovers_exact_pose(method):
    box, uv = _scene()
    h = box.scale[1]
    sol = solve_pnp(uv[1:], IDS, box.scale / h, CAM, method)
    assert sol is not None and sol.method == method
    assert _rot_err_deg(sol.rotation_cv, box.rotation) < 1e-6
    np.testing.assert_allclose(sol.translation_cv * h, box.translation, rtol=1e-8)
    assert sol.reprojection_error_px < 1e-6


@settings(max_examples=25, deadline=None)
@given(
    euler=st.tuples(st.floats(-80, 80), st.floats(-180, 180), st.floats(-80, 80)),
    tx=st.floats(-0.3, 0.3), ty=st.floats(-0.3, 0.3), tz=st.floats(1.0, 4.0),
    sx=st.floats(0.3, 2.0), sz=st.floats(0.3, 2.0),
)
def test_pnp_property_random_poses(euler, tx, ty, tz, sx, sz):
    box, uv = _scene(euler, (tx, ty, tz), (sx, 1.0, sz))
    sol = solve_pnp(uv, np.arange(9), box.scale, CAM, "iterative")
    assert sol is not None
    assert _rot_err_deg(sol.rotation_cv, box.rotation) < 1e-4
    np.testing.assert_allclose(sol.translation_cv, box.translation, rtol=1e-6, atol=1e-6 * tz)  # float noise ~1e-9 m


def test_iterative_uses_epnp_below_6_points():
    box, uv = _scene()
    sel = np.array([1, 2, 4, 8, 7])  # non-coplanar
    sol = solve_pnp(uv[sel], sel, box.scale / box.scale[1], CAM, "iterative")
    assert sol is not None and sol.method == "epnp" and sol.num_points == 5
    assert _rot_err_deg(sol.rotation_cv, box.rotation) < 1e-4


def test_pnp_too_few_points_and_non_finite_rows():
    box, uv = _scene()
    assert solve_pnp(uv[1:4], IDS[:3], [1, 1, 1], CAM) is None
    pts = uv[1:].copy()
    pts[0] = np.nan  # dropped, 7 left
    sol = solve_pnp(pts, IDS, box.scale / box.scale[1], CAM)
    assert sol is not None and sol.num_points == 7
    with pytest.raises(ValueError, match="unknown method"):
        solve_pnp(uv[1:], IDS, [1, 1, 1], CAM, "p3p")
    with pytest.raises(ValueError, match="corner ids must be in 0..8"):
        solve_pnp(uv[1:], IDS + 1, [1, 1, 1], CAM)


def test_pnp_rejects_pose_behind_camera(monkeypatch):
    box, uv = _scene()

    def behind(obj, img, K, dist, *args, **kwargs):
        return True, np.zeros((3, 1)), np.array([[0.0], [0.0], [-2.0]])

    monkeypatch.setattr(pose_mod.cv2, "solvePnP", behind)
    for method in ("iterative", "epnp", "sqpnp"):
        assert solve_pnp(uv[1:], IDS, [1, 1, 1], CAM, method) is None


@pytest.mark.parametrize("scale", [(0.35, 0.5, 0.65), (1.2, 0.3, 0.4), (0.1, 0.9, 0.1)])
def test_lifting_recovers_box_shape_up_to_scale(scale):
    box, uv = _scene(scale=scale)
    h = box.scale[1]
    sol = lift_keypoints(uv[1:], IDS, CAM)
    assert sol is not None and sol.method.startswith("lifting")
    np.testing.assert_allclose(sol.dims, box.scale / h, rtol=1e-6)
    assert _rot_err_deg(sol.rotation_cv, box.rotation) < 1e-5
    np.testing.assert_allclose(sol.translation_cv * h, box.translation, rtol=1e-6)


def test_lifting_is_stable_under_pixel_noise_and_needs_6_corners():
    box, uv = _scene()
    rng = np.random.default_rng(0)
    sol = lift_keypoints(uv[1:] + rng.normal(0, 0.3, (8, 2)), IDS, CAM)
    np.testing.assert_allclose(sol.dims, box.scale / box.scale[1], rtol=0.05)
    assert lift_keypoints(uv[1:6], IDS[:5], CAM) is None


def test_sampling_pnp_ignores_outlier_candidates():
    box, uv = _scene()
    dims = box.scale / box.scale[1]
    rng = np.random.default_rng(1)
    heatmap = uv[1:] + rng.normal(0, 0.2, (8, 2))
    heatmap[[0, 3, 6]] += [[35, -30], [-40, 25], [30, 40]]  # three wrong heatmap peaks
    pts = np.concatenate([uv[1:], heatmap])
    ids = np.concatenate([IDS, IDS])
    weights = np.concatenate([np.full(8, 0.5), np.full(8, 0.6)])  # the wrong ones even look better
    sol = solve_pose_sampling(pts, ids, weights, dims, CAM, num_samples=32, inlier_px=2.0, seed=0)
    assert sol is not None and sol.num_points == 13
    assert _rot_err_deg(sol.rotation_cv, box.rotation) < 0.2
    plain = solve_pnp(pts, ids, dims, CAM)
    assert _rot_err_deg(plain.rotation_cv, box.rotation) > 1.0  # the outliers hurt plain PnP


# The Objectron IoU tutorial fixture (evaluation.md): ground-plane scale of v1 = 0.8104950298726317.
V1_GL = np.array([
    [-0.33968984, -0.05288385, -1.17507233], [-0.40124338, 0.05014238, -1.2934148],
    [-0.43014634, -0.06355323, -1.33895528], [-0.47653974, 0.04960908, -1.17049374],
    [-0.5054427, -0.06408653, -1.21603422], [-0.17393698, -0.04168116, -1.13411044],
    [-0.20283994, -0.15537677, -1.17965092], [-0.24923333, -0.04221446, -1.01118938],
    [-0.27813629, -0.15591008, -1.05672986],
])
PLANE = Plane([-0.18802881, 0.13143663, -0.937361], [-0.63777405, -0.07697788, 0.7663672])


def test_ground_plane_scale_matches_the_objectron_fixture():
    assert ground_plane_scale(V1_GL, PLANE) == pytest.approx(0.8104950298726317, abs=1e-7)
    factor, source = metric_scale(gl_to_cv(V1_GL), plane=PLANE)
    assert source == "ground_plane" and factor == pytest.approx(0.8104950298726317, abs=1e-7)


def test_ground_plane_scale_puts_a_relative_box_on_the_plane():
    box, uv = _scene()  # metric box; its bottom face (-y object axis) ...
    sol = solve_pnp(uv[1:], IDS, box.scale / box.scale[1], CAM)
    # ... rests on a plane through the bottom-face centre, normal = the object's up (+y), GL frame
    from catpose.geometry.camera import cv_to_gl

    bottom_cv = box.keypoints[[1, 2, 5, 6]].mean(axis=0)
    up_cv = box.rotation[:, 1]  # object +y is up
    plane = Plane(cv_to_gl(bottom_cv), cv_to_gl(up_cv))
    factor, source = metric_scale(sol.keypoints_3d_cv, plane=plane)
    assert source == "ground_plane"
    assert factor == pytest.approx(box.scale[1], rel=1e-6)


def test_metric_scale_object_height_wins_and_none_is_relative():
    box, uv = _scene()
    assert metric_scale(gl_to_cv(V1_GL), object_height=0.3, plane=PLANE) == (0.3, "object_height")
    assert metric_scale(gl_to_cv(V1_GL)) == (1.0, "none")
    with pytest.raises(ValueError, match="object_height"):
        metric_scale(gl_to_cv(V1_GL), object_height=-1)
