"""World-anchored fusion (catpose.tracking.world): frames, relabelling, gate, reset, forgetting,
the robust (median) estimator."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from catpose.geometry.camera import cv_to_gl
from catpose.geometry.se3 import rotation_y
from catpose.tracking.world import (
    WorldBox,
    WorldFusionConfig,
    geometric_median,
    project_to_rotation,
    to_world,
    world_from_cv,
)


def _T(rot, t):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = rot, t
    return T


def test_world_from_cv_agrees_with_the_objectron_camera_frame():
    rng = np.random.default_rng(0)
    T = _T(Rotation.random(random_state=1).as_matrix(), rng.normal(size=3))
    R, t = world_from_cv(T)
    p_cv = rng.normal(size=(5, 3))
    np.testing.assert_allclose(p_cv @ R.T + t, cv_to_gl(p_cv) @ T[:3, :3].T + T[:3, 3], atol=1e-12)
    with pytest.raises(ValueError, match="not a rotation"):
        world_from_cv(_T(2 * np.eye(3), np.zeros(3)))
    with pytest.raises(ValueError, match=r"\(4, 4\)"):
        world_from_cv(np.eye(3))


def test_camera_round_trip_and_noise_averages_out():
    """A static box seen from 40 cameras with noisy estimates: the fused box is nearer than each."""
    rng = np.random.default_rng(0)
    R_obj, c_obj, s_obj = rotation_y(0.4), np.array([0.2, 0.15, -0.1]), np.array([0.2, 0.3, 0.25])
    box, errors = None, []
    for k in range(40):
        R_wc = Rotation.from_euler("yx", (k * 4.0, -30), degrees=True).as_matrix()
        t_wc = R_wc @ np.array([0.0, 0.0, -1.5])
        R_c = R_wc.T @ R_obj
        t_c = R_wc.T @ (c_obj - t_wc)
        noisy_t = t_c + rng.normal(0, 0.03, 3)
        noisy_R = Rotation.from_rotvec(rng.normal(0, 0.05, 3)).as_matrix() @ R_c
        R_w, c_w = to_world(noisy_R, noisy_t, R_wc, t_wc)
        if box is None:
            box = WorldBox(R_w, c_w, s_obj, 1.0, symmetric=False)
        else:
            assert box.update(R_w, c_w, s_obj, 1.0)
        errors.append(np.linalg.norm(c_w - c_obj))
        R_back, t_back, s_back = box.in_camera(R_wc, t_wc)
    assert box.count == 40
    assert np.linalg.norm(box.center - c_obj) < 0.25 * np.mean(errors)
    np.testing.assert_allclose(R_back, R_wc.T @ box.rotation)
    np.testing.assert_allclose(t_back, R_wc.T @ (box.center - t_wc))
    assert np.degrees(np.arccos(np.clip((np.trace(box.rotation.T @ R_obj) - 1) / 2, -1, 1))) < 2.0


def test_a_half_turn_is_relabelled_and_a_quarter_turn_only_for_symmetric_objects():
    s = np.array([0.2, 0.3, 0.4])
    R0 = rotation_y(0.1)
    box = WorldBox(R0, np.zeros(3), s, 1.0, symmetric=False)
    box.update(R0 @ rotation_y(np.pi), np.zeros(3), s, 1.0)  # the same box, described half a turn on
    np.testing.assert_allclose(box.rotation, R0, atol=1e-12)
    np.testing.assert_allclose(box.scale, s)
    sym = WorldBox(R0, np.zeros(3), s, 1.0, symmetric=True)
    sym.update(R0 @ rotation_y(np.pi / 2), np.zeros(3), s[[2, 1, 0]], 1.0)  # a quarter turn, x/z swapped
    np.testing.assert_allclose(sym.rotation, R0, atol=1e-12)
    np.testing.assert_allclose(sym.scale, s)
    plain = WorldBox(R0, np.zeros(3), s, 1.0, symmetric=False)
    plain.update(R0 @ rotation_y(np.pi / 2), np.zeros(3), s, 1.0)  # not a symmetry: averaged (45° off)
    assert not np.allclose(plain.rotation, R0, atol=0.1)


def test_the_gate_rejects_outliers_and_a_moved_object_restarts_the_box():
    s = np.array([0.2, 0.3, 0.2])  # diagonal 0.41 m: gate 0.5 → 0.21 m
    box = WorldBox(np.eye(3), np.zeros(3), s, 1.0, symmetric=False, config=WorldFusionConfig(reset_after=3))
    assert box.update(np.eye(3), np.array([0.1, 0, 0]), s, 1.0)
    far = np.array([1.0, 0.0, 0.0])
    assert not box.update(np.eye(3), far, s, 1.0)
    assert not box.update(np.eye(3), far, s, 1.0)
    np.testing.assert_allclose(box.center, [0.05, 0, 0])
    assert box.update(np.eye(3), far, s, 1.0)  # the third in a row: the object moved
    np.testing.assert_allclose(box.center, far)
    assert box.count == 1 and box.outliers == 0


def test_a_window_forgets_old_estimates_and_weights_count():
    s = np.ones(3)
    cum = WorldBox(np.eye(3), np.zeros(3), s, 1.0, symmetric=False, config=WorldFusionConfig(gate=100))
    win = WorldBox(np.eye(3), np.zeros(3), s, 1.0, symmetric=False, config=WorldFusionConfig(window=2, gate=100))
    for _ in range(10):
        cum.update(np.eye(3), np.array([1.0, 0, 0]), s, 1.0)
        win.update(np.eye(3), np.array([1.0, 0, 0]), s, 1.0)
    assert cum.center[0] == pytest.approx(10 / 11)
    assert win.center[0] > 0.999  # the first estimate's weight halves per frame
    heavy = WorldBox(np.eye(3), np.zeros(3), s, 1.0, symmetric=False, config=WorldFusionConfig(gate=100))
    heavy.update(np.eye(3), np.array([1.0, 0, 0]), s, 3.0)
    assert heavy.center[0] == pytest.approx(0.75)


def test_project_to_rotation_and_config_errors():
    R = Rotation.random(random_state=3).as_matrix()
    np.testing.assert_allclose(project_to_rotation(R + 1e-3 * np.ones((3, 3))), R, atol=2e-3)
    assert np.linalg.det(project_to_rotation(-np.eye(3))) == pytest.approx(1.0)
    for kw, name in (({"window": -1}, "window"), ({"window": 1.5}, "window"), ({"gate": 0}, "gate"),
                     ({"reset_after": 0}, "reset_after"), ({"estimator": "mode"}, "estimator")):
        with pytest.raises(ValueError, match=f"WorldFusionConfig.{name}"):
            WorldFusionConfig(**kw)


def test_geometric_median_next_to_a_heavy_point_and_on_one():
    # seed 35, n 3: the minimiser lies 0.07 from a heavy point without being it, where Weiszfeld's
    # iteration alone crawled (its result was 5e-6 above a nearby point's sum of distances)
    rng = np.random.default_rng(35)
    X, w = rng.normal(size=(3, 3)), rng.uniform(0.1, 1.0, size=3)
    y = geometric_median(X, w)
    cost = lambda p: float(w @ np.linalg.norm(X - p, axis=1))  # noqa: E731
    assert not any(np.allclose(y, x) for x in X)
    assert all(cost(y) <= cost(y + d) + 1e-9 for d in rng.normal(size=(50, 3)) * 1e-4)
    # a point heavier than the others' pull is the minimiser itself, exactly
    heavy = np.array([[0.0, 0, 0], [1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]])
    assert geometric_median(heavy, np.array([3.0, 1, 1, 1])).tolist() == [0.0, 0.0, 0.0]


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.integers(3, 12))
def test_geometric_median_minimises_the_sum_of_distances(seed, n):
    rng = np.random.default_rng(seed)
    X, w = rng.normal(size=(n, 3)), rng.uniform(0.1, 1.0, size=n)
    y = geometric_median(X, w, iters=200, tol=1e-10)
    cost = lambda p: float(w @ np.linalg.norm(X - p, axis=1))  # noqa: E731
    for d in rng.normal(size=(8, 3)) * 1e-3:
        assert cost(y) <= cost(y + d) + 1e-9
    shift = rng.normal(size=3)  # equivariant under translation
    np.testing.assert_allclose(geometric_median(X + shift, w, iters=200, tol=1e-10), y + shift, atol=1e-5)


def test_the_median_ignores_a_minority_of_bad_estimates_the_mean_does_not():
    s_true, s_bad = np.array([0.5, 0.8, 0.5]), np.array([0.9, 1.4, 0.9])
    R_bad = Rotation.from_euler("y", 40, degrees=True).as_matrix()
    boxes = {est: WorldBox(R_bad, np.array([0.2, 0, 0]), s_bad, 1.0, symmetric=False,
                           config=WorldFusionConfig(estimator=est, gate=100)) for est in ("mean", "median")}
    rng = np.random.default_rng(0)
    for k in range(12):
        bad = k < 2  # the first three estimates (the box's first one too) are off
        R = R_bad if bad else Rotation.from_rotvec(rng.normal(size=3) * 0.01).as_matrix()
        c = np.array([0.2, 0, 0]) if bad else rng.normal(size=3) * 0.005
        for box in boxes.values():
            box.update(R, c, s_bad if bad else s_true, 1.0)
    med, mean = boxes["median"], boxes["mean"]
    assert np.linalg.norm(med.center) < 0.01 < np.linalg.norm(mean.center)
    np.testing.assert_allclose(med.scale, s_true, atol=0.01)
    assert np.abs(mean.scale - s_true).max() > 0.05
    angle = lambda R: np.degrees(Rotation.from_matrix(R).magnitude())  # noqa: E731
    assert angle(med.rotation) < 1.5 < angle(mean.rotation)
    assert med.count == mean.count == 13


def test_median_and_mean_agree_on_consistent_estimates_and_the_window_applies_to_both():
    s = np.ones(3)
    for window in (0, 3):
        boxes = [WorldBox(np.eye(3), np.zeros(3), s, 1.0, symmetric=False,
                          config=WorldFusionConfig(estimator=e, window=window, gate=100)) for e in ("mean", "median")]
        for _ in range(6):
            for box in boxes:
                box.update(np.eye(3), np.zeros(3), 2 * s, 1.0)
        np.testing.assert_allclose(boxes[1].scale, 2 * s, atol=1e-6)  # 6 of 7 agree: the median is theirs
        assert boxes[0].scale[0] == pytest.approx(2.0 - (1.0 if window == 0 else (2 / 3) ** 6) / (
            7 if window == 0 else sum((2 / 3) ** k for k in range(7))))
