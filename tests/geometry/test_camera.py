"""Camera: Objectron intrinsics conversion, projection, the OpenCV ⇄ Objectron frame change."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from catpose.geometry import M_CV_TO_GL, Camera, cv_to_gl, gl_to_cv, rotation_cv_to_gl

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
    """The textbook OpenGL projection for pinhole K of the landscape 1920x1440 image.

    Image u right, v down; GL camera x right, y up, looking down −z:
    ``ndc_x = 2u/W − 1``, ``ndc_y = 1 − 2v/H`` (ARKit's ``projectionMatrix`` has this form).
    """
    W, H = LANDSCAPE_W, LANDSCAPE_H
    return np.array([
        [2 * K[0, 0] / W, 0.0, 1 - 2 * K[0, 2] / W, 0.0],
        [0.0, 2 * K[1, 1] / H, 2 * K[1, 2] / H - 1, 0.0],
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
    cam = Camera.from_objectron(K, *size)
    np.testing.assert_allclose(cam.to_objectron(), K, rtol=1e-12)
    np.testing.assert_allclose(Camera.from_objectron(K.reshape(-1), *size).K, cam.K)
    f = 1440 / size[0]
    assert (cam.fx, cam.fy) == pytest.approx((fy / f, fx / f))  # focal lengths swap
    assert (cam.cx, cam.cy) == pytest.approx((cy / f, cx / f))  # principal point swaps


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
@given(focals, focals, pp_x, sizes, points_gl)
def test_portrait_intrinsics_reproduce_objectron_projection(fx, fy, cx, size, point):
    """Projecting with the converted portrait K equals Objectron's rule with the landscape P.

    The landscape principal point along the 1440 axis is centred here (K[1][2] = 720); the
    off-centre case is :func:`test_portrait_principal_point_column_off_centre`.
    """
    K = landscape_K(fx, fy, cx, LANDSCAPE_H / 2)
    X = np.array(point)
    expected = objectron_pixel(gl_projection(K), X, *size)
    np.testing.assert_allclose(Camera.from_objectron(K, *size).project_gl(X), expected, atol=1e-7)


@settings(max_examples=30, deadline=None)
@given(focals, focals, pp_x, pp_y, sizes, points_gl)
def test_portrait_rows_match_for_any_principal_point(fx, fy, cx, cy, size, point):
    K = landscape_K(fx, fy, cx, cy)
    X = np.array(point)
    expected = objectron_pixel(gl_projection(K), X, *size)
    assert Camera.from_objectron(K, *size).project_gl(X)[1] == pytest.approx(expected[1], abs=1e-7)


@pytest.mark.xfail(
    strict=True,
    reason=(
        "With the textbook/ARKit GL projection (ndc_y = 1 − 2v/H) the landscape v axis maps to "
        "portrait columns mirrored, so the portrait cx consistent with Objectron's projection "
        "rule is W − K[1][2]/f, not K[1][2]/f as conventions.md states; they differ by "
        "(1440 − 2·K[1][2])/f px (≈ 1–5 px at 480x640 for typical Objectron K). Reported to "
        "the lead; this test flips to passing once the convention is settled on real data."
    ),
)
def test_portrait_principal_point_column_off_centre():
    K = landscape_K(1580.0, 1581.0, 955.0, 713.0)
    X = np.array([0.1, -0.2, -1.5])
    expected = objectron_pixel(gl_projection(K), X, 480, 640)
    np.testing.assert_allclose(
        Camera.from_objectron(K, 480, 640).project_gl(X), expected, atol=1e-6
    )


def test_bad_portrait_size_is_rejected():
    with pytest.raises(ValueError, match="3:4 portrait"):
        Camera.from_objectron(np.eye(3), 640, 480)
    with pytest.raises(ValueError, match="9 values"):
        Camera.from_objectron(np.eye(2), 480, 640)
