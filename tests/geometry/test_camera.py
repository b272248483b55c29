"""Camera: Objectron intrinsics conversion, projection, the OpenCV ⇄ Objectron frame change."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from catpose.geometry import M_CV_TO_GL, Camera, cv_to_gl, gl_to_cv, rotation_cv_to_gl
from catpose.geometry.camera import (
    arkit_projection_matrix,
    project_objectron,
    reprojection_error_px,
)

PORTRAIT_SIZES = [(480, 640), (1440, 1920), (360, 480), (720, 960)]
LANDSCAPE_W, LANDSCAPE_H = 1920, 1440

focals = st.floats(800.0, 2000.0)
pp_x = st.floats(900.0, 1020.0)  # landscape principal point along the 1920 axis
pp_y = st.floats(680.0, 760.0)  # along the 1440 axis
sizes = st.sampled_from(PORTRAIT_SIZES)
points_gl = st.tuples(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5), st.floats(-4.0, -0.3))


def landscape_K(fx, fy, cx, cy) -> np.ndarray:
    return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])


def gl_projection(K: np.ndarray, near: float = 0.05, far: float = 100.0) -> np.ndarray:
    """ARKit's OpenGL projection for pinhole K of the landscape 1920x1440 image.

    Image u right, v down, K's principal point at pixel centres; GL camera x right, y up,
    looking down −z: ``ndc_x = 2(u + ½)/W − 1``, ``ndc_y = 1 − 2(v + ½)/H``. The half pixel is
    what ARKit does (:func:`test_arkit_projection_matches_apples_published_values`).
    """
    W, H = LANDSCAPE_W, LANDSCAPE_H
    return np.array([
        [2 * K[0, 0] / W, 0.0, 1 - (2 * K[0, 2] + 1) / W, 0.0],
        [0.0, 2 * K[1, 1] / H, (2 * K[1, 2] + 1) / H - 1, 0.0],
        [0.0, 0.0, -(far + near) / (far - near), -2 * far * near / (far - near)],
        [0.0, 0.0, -1.0, 0.0],
    ])  # fmt: skip


def objectron_pixel(P: np.ndarray, X_gl: np.ndarray, width: int, height: int) -> np.ndarray:
    """Objectron's rule: column = (1 + ndc_y)/2 · W, row = (1 + ndc_x)/2 · H (P is landscape)."""
    clip = P @ np.append(X_gl, 1.0)
    ndc = clip[:3] / clip[3]
    return np.array([(1 + ndc[1]) / 2 * width, (1 + ndc[0]) / 2 * height])


@settings(max_examples=60, deadline=None)
@given(focals, focals, pp_x, pp_y, sizes)
def test_from_objectron_to_objectron_round_trip(fx, fy, cx, cy, size):
    K = landscape_K(fx, fy, cx, cy)
    f = 1440 / size[0]
    for conv in ("arkit", "centerpose"):
        cam = Camera.from_objectron(K, *size, convention=conv)
        np.testing.assert_allclose(cam.to_objectron(conv), K, rtol=1e-12)
        np.testing.assert_allclose(
            Camera.from_objectron(K.reshape(-1), *size, convention=conv).K, cam.K
        )
        assert (cam.fx, cam.fy) == pytest.approx((fy / f, fx / f))  # focal lengths swap
    cam = Camera.from_objectron(K, *size)  # the default: ARKit's, what P gives
    assert (cam.cx, cam.cy) == pytest.approx(((1439.5 - cy) / f, (cx + 0.5) / f))
    cp = Camera.from_objectron(K, *size, convention="centerpose")
    assert (cp.cx, cp.cy) == pytest.approx((cy / f, cx / f))  # principal point swaps


def test_unknown_convention_is_rejected():
    with pytest.raises(ValueError, match="expected one of arkit, centerpose, got 'opencv'"):
        Camera.from_objectron(np.eye(3), 480, 640, convention="opencv")


@settings(max_examples=60, deadline=None)
@given(focals, focals, pp_x, pp_y, sizes)
def test_intrinsics_from_projection_equal_arkit_intrinsics(fx, fy, cx, cy, size):
    """fx' = P11·W/2, fy' = P00·H/2, cx' = (1 − P12)·W/2, cy' = (1 − P02)·H/2 on ARKit's P of K."""
    K = landscape_K(fx, fy, cx, cy)
    P = gl_projection(K)
    np.testing.assert_allclose(arkit_projection_matrix(K, near=0.05, far=100.0), P, atol=1e-15)
    cam = Camera.from_objectron_projection(P, *size)
    np.testing.assert_allclose(cam.K, Camera.from_objectron(K, *size).K, rtol=1e-12)
    np.testing.assert_allclose(cam.to_objectron_projection(0.05, 100.0), P, atol=1e-12)


def test_arkit_projection_matches_apples_published_values():
    """ARKit's ``projectionMatrix`` for a known K (a 1280x720 capture, shown aspect-filled in a
    700x300 viewport; values as printed by ARKit on a device, quoted on Stack Overflow
    question 60495004): ``m[0][2] = 0.034053326``, ``m[1][2] = 0.012987971``. The textbook
    ``1 − 2cx/W`` gives 0.034834: ARKit adds the half pixel."""
    K = np.array([[933.9137, 0.0, 617.7059], [0.0, 933.9137, 363.0624], [0.0, 0.0, 1.0]])
    P = arkit_projection_matrix(K, (1280, 720), near=0.007, far=1300.0)
    assert P[0, 2] == pytest.approx(0.034053326, abs=2e-7)
    visible_h = 1280 * 300 / 700  # aspect fill crops the 720 rows to 548.6: scales ndc_y
    assert P[1, 2] * 720 / visible_h == pytest.approx(0.012987971, abs=2e-7)
    assert P[0, 0] == pytest.approx(1.4592401, abs=1e-6)


@settings(max_examples=60, deadline=None)
@given(focals, focals, pp_x, pp_y, sizes, points_gl)
def test_project_unproject_round_trip(fx, fy, cx, cy, size, point):
    cam = Camera.from_objectron(landscape_K(fx, fy, cx, cy), *size)
    X_cv = gl_to_cv(np.array(point))
    uv = cam.project(X_cv)
    np.testing.assert_allclose(cam.unproject(uv, X_cv[2]), X_cv, atol=1e-9)
    np.testing.assert_allclose(cam.project_gl(np.array(point)), uv)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-10.0, 10.0), min_size=3, max_size=3))
def test_cv_to_gl_is_an_involution_and_a_rotation(p):
    p = np.array(p)
    np.testing.assert_allclose(cv_to_gl(cv_to_gl(p)), p)
    np.testing.assert_allclose(gl_to_cv(cv_to_gl(p)), p)
    assert np.linalg.det(M_CV_TO_GL) == pytest.approx(1.0)
    x_gl, y_gl, z_gl = cv_to_gl(p)
    assert (x_gl, y_gl, z_gl) == (p[1], p[0], -p[2])
    np.testing.assert_allclose(rotation_cv_to_gl(np.eye(3)), M_CV_TO_GL)


def test_objects_in_front_have_negative_gl_z():
    assert cv_to_gl(np.array([0.0, 0.0, 2.0]))[2] == -2.0


@settings(max_examples=60, deadline=None)
@given(focals, focals, pp_x, pp_y, sizes, points_gl)
def test_portrait_intrinsics_reproduce_objectron_projection(fx, fy, cx, cy, size, point):
    """Projecting with the converted portrait K equals Objectron's rule with ARKit's landscape P,
    for any principal point (the settled convention, ``docs/conventions.md``)."""
    K = landscape_K(fx, fy, cx, cy)
    X = np.array(point)
    expected = objectron_pixel(gl_projection(K), X, *size)
    np.testing.assert_allclose(project_objectron(gl_projection(K), X, *size), expected)
    np.testing.assert_allclose(Camera.from_objectron(K, *size).project_gl(X), expected, atol=1e-7)
    cam_p = Camera.from_objectron_projection(gl_projection(K), *size)
    np.testing.assert_allclose(cam_p.project_gl(X), expected, atol=1e-7)


def test_portrait_principal_point_column_off_centre():
    """Was a strict xfail: CenterPose's ``cx = K[1][2]/f`` misses Objectron's projection by
    ``(1439.5 − 2·K[1][2])/f`` px in x (and ``0.5/f`` in y); ARKit's convention hits it."""
    K = landscape_K(1580.0, 1581.0, 955.0, 713.0)
    X = np.array([0.1, -0.2, -1.5])
    expected = objectron_pixel(gl_projection(K), X, 480, 640)
    np.testing.assert_allclose(Camera.from_objectron(K, 480, 640).project_gl(X), expected, atol=1e-6)
    cp = Camera.from_objectron(K, 480, 640, convention="centerpose").project_gl(X)
    np.testing.assert_allclose(expected - cp, [(1439.5 - 2 * 713.0) / 3, 0.5 / 3], atol=1e-9)


def test_published_objectron_cup_record_conventions_differ_by_2_4_px():
    """A published Objectron cup record (f 1589.2, px 941.26, py 716.09) at 480x640: CenterPose's
    principal point is 2.44 px (x) and 0.17 px (y) from the projection matrix's."""
    K = landscape_K(1589.2, 1589.2, 941.26, 716.09)
    P = gl_projection(K)
    rng = np.random.default_rng(0)
    X = np.stack([rng.uniform(-0.3, 0.3, 50), rng.uniform(-0.3, 0.3, 50), rng.uniform(-2, -0.4, 50)], 1)
    uv = project_objectron(P, X, 480, 640)  # what the annotation's point_2d holds
    assert reprojection_error_px(Camera.from_objectron_projection(P, 480, 640), X, uv) < 1e-9
    assert reprojection_error_px(Camera.from_objectron(K, 480, 640), X, uv) < 1e-9
    err_cp = reprojection_error_px(Camera.from_objectron(K, 480, 640, convention="centerpose"), X, uv)
    assert err_cp == pytest.approx(np.hypot((1439.5 - 2 * 716.09) / 3, 0.5 / 3), abs=1e-9)
    assert err_cp == pytest.approx(2.446, abs=1e-3)


def test_reprojection_error_ignores_points_behind_the_camera():
    cam = Camera(100.0, 100.0, 50.0, 50.0, 100, 100)
    X = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]])
    uv = np.array([[50.0, 53.0], [0.0, 0.0]])
    assert reprojection_error_px(cam, X, uv) == pytest.approx(3.0)
    assert reprojection_error_px(cam, X[1:], uv[1:]) == 0.0


def test_bad_portrait_size_is_rejected():
    with pytest.raises(ValueError, match="3:4 portrait"):
        Camera.from_objectron(np.eye(3), 640, 480)
    with pytest.raises(ValueError, match="9 values"):
        Camera.from_objectron(np.eye(2), 480, 640)
