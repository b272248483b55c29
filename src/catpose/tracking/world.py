"""World-anchored fusion of a track's poses (``TrackerConfig.smoothing="world"``).

Objectron's objects stand still while the phone moves, and the phone knows how it moved (the AR
session's camera pose, Objectron ``camera/extrinsics``; a robot's odometry). Carried into the
world frame, every frame's single-frame estimate of a static object is a measurement of the *same*
box, so the track's box is their running (weighted) mean there — or their geometric median, which
a minority of bad estimates does not move — and each frame's output is that box seen from the
frame's camera. The image-space Kalman filter of the other modes has to follow
the box's image as the camera moves; this one has nothing to follow, so it neither lags nor drifts.

Pure numpy. Frames:
- poses come in and go out in the **OpenCV camera frame** (``ObjectPose`` convention);
- the camera pose is ``T_world_from_cam`` with the **Objectron camera frame** (looking down −z;
  for portrait frames +x down the image rows, +y right; what :class:`catpose.structures.Sample`
  carries), so ``R_world_from_cv = R_world_from_cam · M_CV_TO_GL``
  (:data:`catpose.geometry.camera.M_CV_TO_GL`);
- the object frame is the box's (its y axis is the height), translation = box centre, metres.

A box is its own image under a half turn about its height axis (dims unchanged), and a box of a
category symmetric about that axis (bottle, cup) under a quarter turn too (dims x and z swapped):
each measurement is relabelled by the turn that brings it closest to the fused rotation before it
is averaged, so that two descriptions of one box are never averaged into a third.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from catpose.geometry.camera import M_CV_TO_GL
from catpose.geometry.se3 import rotation_y


@dataclass(frozen=True)
class WorldFusionConfig:
    """Options of the world-frame fusion.

    Attributes:
        window: 0 = every matched frame of the track counts alike (a static object: the running
            mean of all its estimates); N > 0 = earlier estimates fade with weight (1 − 1/N) per
            frame (an effective memory of about N frames, for objects that may be moved).
        gate: a measurement whose world centre lies farther from the fused centre than ``gate`` ×
            the fused box's diagonal is an outlier: not fused (the fused box is output).
        reset_after: this many consecutive outliers restart the track's box from the latest one
            (the object was moved, or the first estimates were wrong).
        estimator: ``"mean"`` = the weighted mean of the measurements (chordal mean of the
            rotations); ``"median"`` = their weighted geometric median (:func:`geometric_median`:
            of the centres, of the side lengths, and of the rotations as 9-vectors, projected onto
            SO(3)), which a minority of bad estimates does not move.
    """

    window: int = 0
    gate: float = 0.5
    reset_after: int = 3
    estimator: str = "mean"

    def __post_init__(self) -> None:
        if self.estimator not in ("mean", "median"):
            raise ValueError(f"WorldFusionConfig.estimator: expected 'mean' or 'median', got {self.estimator!r}")
        if int(self.window) != self.window or self.window < 0:
            raise ValueError(f"WorldFusionConfig.window: expected an integer >= 0, got {self.window}")
        if not (math.isfinite(float(self.gate)) and self.gate > 0):
            raise ValueError(f"WorldFusionConfig.gate: expected a number > 0, got {self.gate}")
        if int(self.reset_after) != self.reset_after or self.reset_after < 1:
            raise ValueError(f"WorldFusionConfig.reset_after: expected an integer >= 1, got {self.reset_after}")


def world_from_cv(T_world_from_cam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R, t) of the OpenCV camera frame in the world, from the (4, 4) ``T_world_from_cam`` of the
    Objectron camera frame; ValueError for a matrix that is not a finite rigid transform."""
    T = np.asarray(T_world_from_cam, dtype=np.float64)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError(f"T_world_from_cam: expected a finite (4, 4) matrix, got shape {T.shape}")
    R = T[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-3) or np.linalg.det(R) < 0.99:
        raise ValueError("T_world_from_cam: its (3, 3) block is not a rotation (orthonormal, det +1)")
    return R @ M_CV_TO_GL, T[:3, 3].copy()


def project_to_rotation(M: np.ndarray) -> np.ndarray:
    """The rotation nearest to a (3, 3) matrix in the Frobenius norm (the chordal mean of the
    rotations summed into ``M``).

    >>> np.allclose(project_to_rotation(2.0 * rotation_y(0.3)), rotation_y(0.3))
    True
    """
    U, _, Vt = np.linalg.svd(M)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt)) or 1.0])
    return U @ D @ Vt


def _optimal_sample(X: np.ndarray, w: np.ndarray) -> int | None:
    """The index of a sample point that minimises sum_i w_i ||x − X_i||, or None when none does.

    X_k is the minimiser iff the other points' weighted unit vectors from it sum to a vector no
    longer than its own weight (points coinciding with X_k add theirs): the subgradient condition,
    which the smooth iteration never reaches exactly.
    """
    for k in range(len(X)):
        diff = X - X[k]
        d = np.linalg.norm(diff, axis=1)
        same = d < 1e-12
        pull = (w[~same] / d[~same]) @ diff[~same]
        if np.linalg.norm(pull) <= w[same].sum():
            return k
    return None


def geometric_median(X: np.ndarray, w: np.ndarray, iters: int = 30, tol: float = 1e-7) -> np.ndarray:
    """The weighted geometric median of points.

    A sample point is returned exactly when it is the minimiser (:func:`_optimal_sample`);
    otherwise the objective is smooth and strictly convex near the minimiser (unless every
    point is on one line, where the minimiser is a sample point), and Newton's method from the
    weighted mean, each step halved until the sum of distances falls (Weiszfeld's step, which
    always descends, where no halving does), converges in a few steps even where Weiszfeld's
    iteration alone crawls (a minimiser next to a heavy point).

    Args:
        X: (N, D) points.
        w: (N,) weights > 0.
        iters: at most this many Newton steps.
        tol: stop when a step moves less than ``tol`` × (1 + ‖x‖).
    Returns:
        (D,) the point minimising sum_i w_i ||x − X_i||.

    >>> geometric_median(np.array([[0.0], [1.0], [10.0]]), np.ones(3)).round(3).tolist()
    [1.0]
    """
    X = np.asarray(X, dtype=np.float64)
    w = np.asarray(w, dtype=np.float64)
    y = (w @ X) / w.sum()
    if len(X) < 3:
        return y
    k = _optimal_sample(X, w)
    if k is not None:
        return X[k].copy()

    def cost(p: np.ndarray) -> float:
        return float(w @ np.linalg.norm(X - p, axis=1))

    eye = np.eye(X.shape[1])
    for _ in range(iters):
        diff = y - X
        d = np.maximum(np.linalg.norm(diff, axis=1), 1e-12)
        a = w / d
        grad = a @ diff
        hess = a.sum() * eye - (diff.T * (a / d**2)) @ diff
        try:
            step = np.linalg.solve(hess, grad)
        except np.linalg.LinAlgError:
            step = grad / a.sum()
        c0, t = cost(y), 1.0
        while t > 1e-4 and cost(y - t * step) >= c0:
            t /= 2
        y_next = y - t * step if t > 1e-4 else y - grad / a.sum()
        if np.linalg.norm(y_next - y) <= tol * (1.0 + np.linalg.norm(y)):
            return y_next
        y = y_next
    return y


def relabelings(symmetric: bool) -> list[tuple[np.ndarray, bool]]:
    """The turns about the box's height axis that map it onto itself: (R_y, dims x/z swapped) —
    0° and 180°, and for an object symmetric about its height also 90° and 270°."""
    steps = (0, 1, 2, 3) if symmetric else (0, 2)
    return [(rotation_y(k * math.pi / 2), k % 2 == 1) for k in steps]


class WorldBox:
    """One track's box in the world frame: the weighted mean (or, with ``estimator="median"``,
    the weighted geometric median) of its measurements.

    Args:
        rotation_w: (3, 3) R_world_from_obj of the first measurement.
        center_w: (3,) its box centre in the world, metres.
        scale: (3,) its side lengths [x, y (height), z], metres.
        weight: its weight (the detection's score).
        symmetric: the object is symmetric about its height axis (quarter turns relabel it).
        config: :class:`WorldFusionConfig`.
    """

    def __init__(self, rotation_w, center_w, scale, weight: float, symmetric: bool,
                 config: WorldFusionConfig | None = None) -> None:
        self.config = config or WorldFusionConfig()
        self.symmetric = bool(symmetric)
        self._turns = relabelings(self.symmetric)
        self._restart(rotation_w, center_w, scale, weight)

    def _restart(self, rotation_w, center_w, scale, weight: float) -> None:
        w = max(float(weight), 1e-6)
        R = np.asarray(rotation_w, dtype=np.float64).reshape(9)
        c = np.asarray(center_w, dtype=np.float64).reshape(3)
        s = np.asarray(scale, dtype=np.float64).reshape(3)
        # estimator "mean": running weighted sums (constant cost per frame); "median": every
        # measurement fused since the last (re)start (weights, rotations as row-major 9-vectors,
        # centres, side lengths), in order
        self._sums = [w, w * R, w * c, w * s]
        self._rows: list[list] = [[w], [R], [c], [s]] if self.config.estimator == "median" else []
        self._fused: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.outliers = 0  # consecutive measurements rejected by the gate
        self.count = 1  # measurements fused since the last (re)start

    def _fuse(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self._fused is None:
            if self.config.estimator == "median":
                w = np.asarray(self._rows[0])
                R, c, s = (geometric_median(np.asarray(rows), w) for rows in self._rows[1:])
            else:
                total = self._sums[0]
                R, c, s = (v / total for v in self._sums[1:])
            self._fused = (project_to_rotation(R.reshape(3, 3)), c, s)
        return self._fused

    @property
    def rotation(self) -> np.ndarray:
        """(3, 3) the fused R_world_from_obj."""
        return self._fuse()[0].copy()

    @property
    def center(self) -> np.ndarray:
        """(3,) the fused box centre, world frame, metres."""
        return self._fuse()[1].copy()

    @property
    def scale(self) -> np.ndarray:
        """(3,) the fused side lengths, metres."""
        return self._fuse()[2].copy()

    def aligned(self, rotation_w: np.ndarray, scale: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A measurement relabelled by the box's own turn that brings its rotation closest to the
        fused one: (rotation, scale)."""
        R_ref = self.rotation
        best = None
        for Ry, swap in self._turns:
            R = rotation_w @ Ry
            d = float(np.sum((R - R_ref) ** 2))
            if best is None or d < best[0]:
                best = (d, R, scale[[2, 1, 0]] if swap else scale)
        return best[1], best[2]

    def update(self, rotation_w, center_w, scale, weight: float) -> bool:
        """Fuse one measurement (world frame, metres); False if the gate rejected it (after
        ``reset_after`` rejections in a row the box restarts from it, and True is returned)."""
        rotation_w = np.asarray(rotation_w, dtype=np.float64)
        center_w = np.asarray(center_w, dtype=np.float64)
        scale = np.asarray(scale, dtype=np.float64)
        cfg = self.config
        if np.linalg.norm(center_w - self.center) > cfg.gate * float(np.linalg.norm(self.scale)):
            self.outliers += 1
            if self.outliers >= cfg.reset_after:
                self._restart(rotation_w, center_w, scale, weight)
                return True
            return False
        self.outliers = 0
        R, s = self.aligned(rotation_w, scale)
        w = max(float(weight), 1e-6)
        new = (w, R.reshape(9), center_w.reshape(3), s.reshape(3))
        keep = 1.0 - 1.0 / cfg.window if cfg.window else 1.0
        if cfg.estimator == "median":
            if keep != 1.0:
                self._rows[0] = [keep * v for v in self._rows[0]]
            for rows, v in zip(self._rows, new, strict=True):
                rows.append(v)
        else:
            w_sum, R_sum, c_sum, s_sum = self._sums
            self._sums = [keep * w_sum + w, keep * R_sum + w * new[1], keep * c_sum + w * new[2], keep * s_sum + w * new[3]]
        self._fused = None
        self.count += 1
        return True

    def in_camera(self, R_world_from_cv: np.ndarray, t_world_from_cv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The fused box seen from a camera: (R_cam_from_obj (3, 3), centre (3,), scale (3,)),
        OpenCV camera frame, metres."""
        R_cw = R_world_from_cv.T
        return R_cw @ self.rotation, R_cw @ (self.center - t_world_from_cv), self.scale.copy()


def to_world(rotation_cv: np.ndarray, translation_cv: np.ndarray, R_world_from_cv: np.ndarray,
             t_world_from_cv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A pose in the OpenCV camera frame → (R_world_from_obj, centre in the world)."""
    return R_world_from_cv @ rotation_cv, R_world_from_cv @ translation_cv + t_world_from_cv
