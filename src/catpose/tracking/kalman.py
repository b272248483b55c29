"""Filtering over time: a constant-velocity Kalman filter on the 8 projected corners, and
inverse-variance fusion (of displacement and heatmap keypoints; of relative scale over frames).

All positions are pixels of the input image (x along columns); time is in frames.

The corner filter's state is, per corner, ``(x, y, vx, vy)`` — 32 numbers for the 8 corners —
with the constant-velocity model ``p_t = p_{t-1} + v_{t-1}·dt``, ``v_t = v_{t-1}`` and white
acceleration noise of standard deviation ``σ_a`` (pixels / frame²). The model treats the x and y
coordinates of every corner as independent, so the 32-state filter is block-diagonal: it is
computed as 16 two-state (position, velocity) filters at once, exactly equal to the full filter.

Example:
    >>> import numpy as np
    >>> f = CornerKalman(np.zeros((8, 2)), np.full((8, 2), 4.0), KalmanConfig())
    >>> f.predict()
    >>> f.update(np.ones((8, 2)), np.full((8, 2), 4.0))
    >>> f.positions.shape
    (8, 2)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

NUM_CORNERS = 8


@dataclass(frozen=True)
class KalmanConfig:
    """Noise model of the corner filter and of the scale fusion.

    Attributes:
        accel_sigma_px: process noise: standard deviation of a corner's acceleration,
            pixels / frame², added to ``accel_sigma_rel · s`` (``s`` = the object's projected size,
            ``sqrt(w·h)`` of its corners' 2D box).
        accel_sigma_rel: the size-relative part of the acceleration noise.
        init_velocity_sigma_px: standard deviation of the unknown initial velocity, px / frame,
            added to ``init_velocity_sigma_rel · s``.
        init_velocity_sigma_rel: its size-relative part.
        meas_sigma_rel: measurement noise when no variances are given: σ = ``meas_sigma_rel · s``
            (pixels), at least ``meas_sigma_min_px``.
        meas_sigma_min_px: lower bound of that σ.
        scale_process_var: variance added to the fused relative scale per frame (lets the scale
            follow slow changes; 0 = a pure running inverse-variance mean).
        scale_meas_var: variance of one frame's relative-scale measurement when the model gives none.
        fading_nis: adaptive (fading-memory) filtering: when a measurement's mean normalised
            innovation squared ``mean(ν² / S)`` over the corner coordinates exceeds this value
            (its expectation is 1 for a consistent filter), the predicted covariance is inflated
            by ``λ = NIS / fading_nis`` before the update, so the filter follows a manoeuvre
            (a turn of the camera) instead of lagging behind it; 0 = off (a plain Kalman filter).
    """

    accel_sigma_px: float = 0.1
    accel_sigma_rel: float = 0.01
    init_velocity_sigma_px: float = 2.0
    init_velocity_sigma_rel: float = 0.05
    meas_sigma_rel: float = 0.03
    meas_sigma_min_px: float = 0.5
    scale_process_var: float = 0.01
    scale_meas_var: float = 0.01
    fading_nis: float = 0.0

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            v = float(value)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"KalmanConfig.{name}: expected a finite number >= 0, got {value!r}")
        if self.meas_sigma_rel <= 0 and self.meas_sigma_min_px <= 0:
            raise ValueError("KalmanConfig: meas_sigma_rel and meas_sigma_min_px cannot both be 0")
        if self.scale_meas_var <= 0:
            raise ValueError(f"KalmanConfig.scale_meas_var: expected > 0, got {self.scale_meas_var}")


def corners_size(corners: np.ndarray) -> float:
    """``s = sqrt(w · h)`` of the 2D box of ``corners`` (8, 2), pixels (at least 1)."""
    c = np.asarray(corners, dtype=np.float64)
    wh = np.nanmax(c, axis=0) - np.nanmin(c, axis=0)
    return float(max(math.sqrt(max(wh[0], 0.0) * max(wh[1], 0.0)), 1.0))


def default_corner_variance(corners: np.ndarray, cfg: KalmanConfig) -> np.ndarray:
    """(8, 2) measurement variance from the object's size: ``max(meas_sigma_rel · s, min)²``."""
    sigma = max(cfg.meas_sigma_rel * corners_size(corners), cfg.meas_sigma_min_px)
    return np.full((NUM_CORNERS, 2), sigma * sigma)


def _check(name: str, a, shape: tuple[int, ...]) -> np.ndarray:
    arr = np.asarray(a, dtype=np.float64)
    if arr.shape != shape:
        raise ValueError(f"CornerKalman: {name} must have shape {shape}, got {arr.shape}")
    return arr


class CornerKalman:
    """Constant-velocity Kalman filter over the 8 projected corners of one track.

    Args:
        corners: (8, 2) first measurement, pixels.
        variance: (8, 2) its per-coordinate variance, px².
        cfg: noise model.

    Attributes:
        x: (16, 2) state, row ``2k + c`` = corner k's coordinate c (0 = x, 1 = y) as
            (position, velocity).
        P: (16, 2, 2) covariance of each row.
    """

    def __init__(self, corners: np.ndarray, variance: np.ndarray, cfg: KalmanConfig) -> None:
        z = _check("corners", corners, (NUM_CORNERS, 2)).reshape(-1)
        r = _check("variance", variance, (NUM_CORNERS, 2)).reshape(-1)
        if not (np.isfinite(z).all() and np.isfinite(r).all() and (r > 0).all()):
            raise ValueError("CornerKalman: the first measurement must be finite with positive variances")
        self.cfg = cfg
        self.size = corners_size(corners)
        self.x = np.stack([z, np.zeros_like(z)], axis=1)
        v0 = cfg.init_velocity_sigma_px + cfg.init_velocity_sigma_rel * self.size
        self.P = np.zeros((z.size, 2, 2))
        self.P[:, 0, 0] = r
        self.P[:, 1, 1] = v0 * v0

    # ---------------------------------------------------------------- state
    @property
    def positions(self) -> np.ndarray:
        """(8, 2) filtered corner positions, pixels."""
        return self.x[:, 0].reshape(NUM_CORNERS, 2).copy()

    @property
    def velocities(self) -> np.ndarray:
        """(8, 2) corner velocities, pixels / frame."""
        return self.x[:, 1].reshape(NUM_CORNERS, 2).copy()

    @property
    def position_variance(self) -> np.ndarray:
        """(8, 2) variance of each filtered coordinate, px²."""
        return self.P[:, 0, 0].reshape(NUM_CORNERS, 2).copy()

    @property
    def center(self) -> np.ndarray:
        """(2,) centre of the 2D box of the filtered corners (CenterPose's detection centre)."""
        c = self.positions
        return (c.max(axis=0) + c.min(axis=0)) / 2.0

    # ---------------------------------------------------------------- steps
    def predict(self, dt: float = 1.0) -> None:
        """Propagate by ``dt`` frames: ``x ← F x``, ``P ← F P Fᵀ + Q``."""
        sa = self.cfg.accel_sigma_px + self.cfg.accel_sigma_rel * self.size
        q = sa * sa
        F = np.array([[1.0, dt], [0.0, 1.0]])
        Q = q * np.array([[dt**4 / 4.0, dt**3 / 2.0], [dt**3 / 2.0, dt**2]])
        self.x = self.x @ F.T
        self.P = F @ self.P @ F.T + Q

    def update(self, corners: np.ndarray, variance: np.ndarray, mask: np.ndarray | None = None) -> None:
        """Fuse a measurement of the corner positions (H = [1, 0] per coordinate).

        Args:
            corners: (8, 2) measured corners, pixels; NaN entries are skipped.
            variance: (8, 2) measurement variance per coordinate, px² (> 0).
            mask: (8,) corners to use (None = every finite one).
        """
        z = _check("corners", corners, (NUM_CORNERS, 2)).reshape(-1)
        r = _check("variance", variance, (NUM_CORNERS, 2)).reshape(-1)
        use = np.isfinite(z) & np.isfinite(r) & (r > 0)
        if mask is not None:
            use &= np.repeat(_check("mask", mask, (NUM_CORNERS,)).astype(bool), 2)
        if not use.any():
            return
        P = self.P[use]
        S = P[:, 0, 0] + r[use]
        innov = z[use] - self.x[use, 0]
        if self.cfg.fading_nis > 0:
            nis = float(np.mean(innov * innov / S))
            if nis > self.cfg.fading_nis:  # a manoeuvre: trust the prediction less
                P = P * (nis / self.cfg.fading_nis)
                S = P[:, 0, 0] + r[use]
        K = P[:, :, 0] / S[:, None]  # (M, 2)
        self.x[use] += K * innov[:, None]
        # P ← (I − K H) P, written so that it stays symmetric
        self.P[use] = P - K[:, :, None] * P[:, None, 0, :]
        self.P[use] = 0.5 * (self.P[use] + np.swapaxes(self.P[use], 1, 2))
        self.size = corners_size(self.positions)

    def mahalanobis(self, corners: np.ndarray, variance: np.ndarray) -> float:
        """Mean squared Mahalanobis distance per coordinate of a measurement to the prediction."""
        z = _check("corners", corners, (NUM_CORNERS, 2)).reshape(-1)
        r = _check("variance", variance, (NUM_CORNERS, 2)).reshape(-1)
        ok = np.isfinite(z)
        if not ok.any():
            return math.inf
        d2 = (z[ok] - self.x[ok, 0]) ** 2 / (self.P[ok, 0, 0] + r[ok])
        return float(d2.mean())


# -------------------------------------------------------------------- inverse-variance fusion
def fuse_inverse_variance(
    mu_a: np.ndarray, var_a: np.ndarray, mu_b: np.ndarray, var_b: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Inverse-variance fusion of two estimates, element-wise (any matching shapes).

    ``σ² = (σa⁻² + σb⁻²)⁻¹`` and ``μ = σ² (σa⁻² μa + σb⁻² μb)`` — CenterPoseTrack's fusion of a
    displacement keypoint (a) and a heatmap keypoint (b). Where one estimate is missing (NaN mean
    or a non-finite / non-positive variance) the other is returned unchanged.

    Returns:
        (mu, var) of the fused estimate.
    """
    mu_a, var_a = np.asarray(mu_a, dtype=np.float64), np.asarray(var_a, dtype=np.float64)
    mu_b, var_b = np.asarray(mu_b, dtype=np.float64), np.asarray(var_b, dtype=np.float64)
    ok_a = np.isfinite(mu_a) & np.isfinite(var_a) & (var_a > 0)
    ok_b = np.isfinite(mu_b) & np.isfinite(var_b) & (var_b > 0)
    wa = np.where(ok_a, 1.0 / np.where(ok_a, var_a, 1.0), 0.0)
    wb = np.where(ok_b, 1.0 / np.where(ok_b, var_b, 1.0), 0.0)
    total = wa + wb
    with np.errstate(invalid="ignore", divide="ignore"):
        var = np.where(total > 0, 1.0 / total, np.nan)
        mu = var * (wa * np.nan_to_num(mu_a) + wb * np.nan_to_num(mu_b))
    return mu, var


class ScaleFusion:
    """Relative cuboid dimensions ``[sx/sy, 1, sz/sy]`` fused over time by inverse variance.

    Each frame: ``predict()`` adds ``scale_process_var`` to the variance, ``update(d, var)`` fuses
    a new measurement with :func:`fuse_inverse_variance`. With ``scale_process_var = 0`` the result
    is the inverse-variance weighted mean of all measurements so far.
    """

    def __init__(self, dims: np.ndarray, variance: np.ndarray | float, cfg: KalmanConfig) -> None:
        self.cfg = cfg
        self.mean = np.asarray(dims, dtype=np.float64).reshape(3).copy()
        self.var = np.broadcast_to(np.asarray(variance, dtype=np.float64), (3,)).copy()

    def predict(self) -> None:
        self.var = self.var + self.cfg.scale_process_var

    def update(self, dims: np.ndarray, variance: np.ndarray | float) -> None:
        d = np.asarray(dims, dtype=np.float64).reshape(3)
        v = np.broadcast_to(np.asarray(variance, dtype=np.float64), (3,))
        self.mean, var = fuse_inverse_variance(self.mean, self.var, d, v)
        self.var = np.asarray(var)

    @property
    def dims(self) -> np.ndarray:
        """(3,) fused relative dims, renormalised to height 1."""
        d = np.maximum(self.mean, 1e-3)
        return d / d[1]
