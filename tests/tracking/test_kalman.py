"""The corner Kalman filter and inverse-variance fusion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from catpose.tracking.kalman import (
    CornerKalman,
    KalmanConfig,
    ScaleFusion,
    default_corner_variance,
    fuse_inverse_variance,
)

BASE = np.array([[0, 0], [0, 40], [30, 0], [30, 40], [5, 5], [5, 45], [35, 5], [35, 45]], dtype=float)


def _track(steps=60, noise=3.0, velocity=(2.0, -1.0), seed=0, cfg=None):
    rng = np.random.default_rng(seed)
    cfg = cfg or KalmanConfig(accel_sigma_px=0.05, accel_sigma_rel=0.0)
    v = np.asarray(velocity)
    truth = [BASE + 100 + v * t for t in range(steps)]
    meas = [t + rng.normal(0, noise, t.shape) for t in truth]
    var = np.full((8, 2), noise**2)
    f = CornerKalman(meas[0], var, cfg)
    est = [f.positions]
    for t in range(1, steps):
        f.predict()
        f.update(meas[t], var)
        est.append(f.positions)
    err_f = np.array([np.linalg.norm(e - t, axis=1).mean() for e, t in zip(est, truth, strict=True)])
    err_m = np.array([np.linalg.norm(m - t, axis=1).mean() for m, t in zip(meas, truth, strict=True)])
    return f, err_f, err_m, v


def test_constant_velocity_target_error_shrinks():
    f, err_f, err_m, v = _track()
    early, late = err_f[1:6].mean(), err_f[40:].mean()
    assert late < 0.6 * early
    assert late < 0.5 * err_m[40:].mean()  # far better than the raw measurements
    assert np.allclose(f.velocities, v, atol=0.3)
    # the filter's own uncertainty shrinks too
    assert f.position_variance.max() < 0.5 * 9.0


def test_prediction_without_measurement_extrapolates_velocity():
    f, *_ , v = _track(noise=0.01)
    before = f.positions
    f.predict()
    f.predict()
    assert np.allclose(f.positions, before + 2 * v, atol=0.2)
    assert (f.position_variance > 0).all()


def test_partial_and_nan_measurements():
    cfg = KalmanConfig()
    var = np.full((8, 2), 1.0)
    f = CornerKalman(BASE, var, cfg)
    z = BASE + 10.0
    z[3] = np.nan
    mask = np.ones(8, bool)
    mask[0] = False
    f.update(z, var, mask)
    pos = f.positions
    assert np.allclose(pos[[0, 3]], BASE[[0, 3]])  # masked / NaN corners untouched
    assert (pos[1:3] > BASE[1:3]).all()
    # one update with equal variances moves halfway (prior var = meas var = 1)
    assert np.allclose(pos[1], BASE[1] + 5.0)


def test_update_is_the_exact_kalman_update():
    cfg = KalmanConfig(accel_sigma_px=0.7, accel_sigma_rel=0.0, init_velocity_sigma_px=1.5,
                       init_velocity_sigma_rel=0.0)
    f = CornerKalman(BASE, np.full((8, 2), 2.0), cfg)
    f.predict()
    z = BASE + 1.0
    # by hand for one coordinate: P0 = diag(2, 2.25); P⁻ = F P0 Fᵀ + Q
    q = 0.49
    Pm = np.array([[2 + 2.25 + q / 4, 2.25 + q / 2], [2.25 + q / 2, 2.25 + q]])
    K = Pm[:, 0] / (Pm[0, 0] + 3.0)
    f.update(z, np.full((8, 2), 3.0))
    assert f.positions[0, 0] == pytest.approx(0 + K[0] * 1.0)
    assert f.velocities[0, 0] == pytest.approx(K[1] * 1.0)
    assert f.position_variance[0, 0] == pytest.approx((1 - K[0]) * Pm[0, 0])


def test_fuse_inverse_variance_formula():
    mu, var = fuse_inverse_variance(np.array([1.0]), np.array([1.0]), np.array([4.0]), np.array([4.0]))
    sigma = (1.0 + 0.25) ** -0.5
    assert math.sqrt(var[0]) == pytest.approx(sigma)
    assert mu[0] == pytest.approx(sigma**2 * (1.0 + 4.0 / 4.0))
    # a missing estimate leaves the other
    mu, var = fuse_inverse_variance(np.array([1.0, 2.0]), np.array([1.0, 1.0]),
                                    np.array([np.nan, 5.0]), np.array([1.0, np.inf]))
    assert mu.tolist() == [1.0, 2.0] and var.tolist() == [1.0, 1.0]


def test_scale_fusion_is_inverse_variance_mean():
    cfg = KalmanConfig(scale_process_var=0.0)
    s = ScaleFusion(np.array([1.0, 1.0, 2.0]), 1.0, cfg)
    s.predict()
    s.update(np.array([2.0, 1.0, 2.0]), 0.25)
    s.update(np.array([1.5, 1.0, 2.0]), 1.0)
    w = np.array([1.0, 4.0, 1.0])
    assert s.mean[0] == pytest.approx((w * [1.0, 2.0, 1.5]).sum() / w.sum())
    assert s.var[0] == pytest.approx(1.0 / w.sum())
    assert s.dims[1] == 1.0
    # process noise lets later measurements weigh more
    s2 = ScaleFusion(np.array([1.0, 1.0, 1.0]), 0.01, KalmanConfig(scale_process_var=1.0))
    s2.predict()
    s2.update(np.array([2.0, 1.0, 1.0]), 0.01)
    assert s2.mean[0] > 1.9


def test_default_variance_scales_with_size_and_bad_input():
    cfg = KalmanConfig(meas_sigma_rel=0.1, meas_sigma_min_px=0.5)
    v = default_corner_variance(BASE, cfg)  # box 35 x 45 → s = 39.7 → σ = 3.97
    assert v[0, 0] == pytest.approx((0.1 * math.sqrt(35 * 45)) ** 2)
    with pytest.raises(ValueError, match=r"corners must have shape \(8, 2\)"):
        CornerKalman(np.zeros((9, 2)), np.ones((8, 2)), cfg)
    with pytest.raises(ValueError, match="accel_sigma_px"):
        KalmanConfig(accel_sigma_px=-1)


def _turn(cfg, steps=40, turn=20, noise=1.0, seed=1):
    """Constant velocity, then at frame ``turn`` a sudden new velocity; errors per frame."""
    rng = np.random.default_rng(seed)
    truth, p = [], BASE + 100.0
    for t in range(steps):
        p = p + (np.array([2.0, 0.0]) if t < turn else np.array([-4.0, 3.0]))
        truth.append(p)
    var = np.full((8, 2), noise**2)
    f = CornerKalman(truth[0] + rng.normal(0, noise, BASE.shape), var, cfg)
    err = [0.0]
    for t in range(1, steps):
        f.predict()
        f.update(truth[t] + rng.normal(0, noise, BASE.shape), var)
        err.append(np.linalg.norm(f.positions - truth[t], axis=1).mean())
    return np.array(err)


def test_fading_memory_follows_a_manoeuvre_and_keeps_smoothing_otherwise():
    plain = KalmanConfig(accel_sigma_px=0.05, accel_sigma_rel=0.0)
    fading = KalmanConfig(accel_sigma_px=0.05, accel_sigma_rel=0.0, fading_nis=3.0)
    a, b = _turn(plain), _turn(fading)
    after = slice(21, 28)  # the frames right after the turn
    assert b[after].mean() < 0.6 * a[after].mean()
    # on the steady part both filters smooth alike (the test rarely fires)
    assert abs(b[8:20].mean() - a[8:20].mean()) < 0.3 * a[8:20].mean() + 0.05
    _, err_f, err_m, _ = _track(cfg=fading)
    assert err_f[40:].mean() < 0.5 * err_m[40:].mean()
    with pytest.raises(ValueError, match="fading_nis"):
        KalmanConfig(fading_nis=-1)
