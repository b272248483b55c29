"""From 2D keypoints to a 6-DoF pose: PnP against the predicted cuboid, keypoint lifting, metric scale.

Frames: 2D points are pixels of the image whose intrinsics ``camera`` describes; 3D results are
in the OpenCV camera frame (``*_cv``). A monocular pose is only known up to scale: the solvers
work with a cuboid of **height 1** (relative dims ``[sx/sy, 1, sz/sy]``), so ``t`` comes out in
units of the object's height; :func:`metric_scale` then says how to make it metric and which cue
it used (a known object height, a ground plane, or none).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import cv2
import numpy as np

from catpose.geometry.box import NUM_KEYPOINTS, UNIT_KEYPOINTS, fit_box_parameters
from catpose.geometry.camera import Camera, cv_to_gl, gl_to_cv
from catpose.geometry.metrics import plane_scale
from catpose.structures import Plane, ScaleSource

log = logging.getLogger(__name__)

_CV_FLAGS = {"iterative": cv2.SOLVEPNP_ITERATIVE, "epnp": cv2.SOLVEPNP_EPNP, "sqpnp": cv2.SOLVEPNP_SQPNP}

#: Below this many correspondences the ``iterative`` solver uses EPnP alone.
MIN_POINTS_ITERATIVE = 6
#: Keypoint lifting solves 11 unknowns (12 up to scale): it needs at least 6 points.
MIN_POINTS_LIFTING = 6
#: Corners per random hypothesis of the ``sampling`` solver.
SAMPLING_SUBSET = 5
#: An upright fit whose projected keypoints span less than this fraction of the observed ones' has
#: collapsed (the box shrunk toward a point: seen for a false detection's scattered keypoints and for
#: a start in the wrong yaw basin): it is refused.
MIN_UPRIGHT_SPAN = 0.25


@dataclass(frozen=True, eq=False)
class PoseSolution:
    """A pose of a height-1 cuboid.

    Attributes:
        rotation_cv: (3, 3) R_cam_from_obj.
        translation_cv: (3,) box centre, in units of the object's height.
        dims: (3,) relative dims [sx/sy, 1, sz/sy] of the cuboid used.
        reprojection_error_px: mean reprojection error of the correspondences used.
        num_points: number of correspondences used.
        method: solver name (``"iterative"``, ``"epnp"``, ``"sqpnp"``, ``"lifting+..."``).
    """

    rotation_cv: np.ndarray
    translation_cv: np.ndarray
    dims: np.ndarray
    reprojection_error_px: float
    num_points: int
    method: str

    @property
    def keypoints_3d_cv(self) -> np.ndarray:
        """(9, 3) keypoints of the height-1 cuboid in the OpenCV camera frame."""
        return (UNIT_KEYPOINTS * self.dims) @ self.rotation_cv.T + self.translation_cv


def cuboid_keypoints(dims: np.ndarray) -> np.ndarray:
    """(9, 3) object-frame keypoints of a cuboid with side lengths ``dims`` (height = dims[1])."""
    return UNIT_KEYPOINTS * np.asarray(dims, dtype=np.float64)


def _check_inputs(points_2d: np.ndarray, corner_ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    pts = np.asarray(points_2d, dtype=np.float64)
    ids = np.asarray(corner_ids, dtype=np.int64)
    if pts.ndim != 2 or pts.shape[1] != 2 or ids.shape != (pts.shape[0],):
        raise ValueError(
            f"PnP: expected points_2d (M, 2) and corner_ids (M,), got {pts.shape} and {ids.shape}"
        )
    if ids.size and (ids.min() < 0 or ids.max() >= NUM_KEYPOINTS):
        raise ValueError(f"PnP: corner ids must be in 0..8, got {ids.tolist()}")
    finite = np.all(np.isfinite(pts), axis=1)
    return pts[finite], ids[finite]


def reprojection_errors(
    rotation_cv: np.ndarray, translation_cv: np.ndarray, object_points: np.ndarray,
    points_2d: np.ndarray, camera: Camera,
) -> np.ndarray:
    """(M,) pixel distances between ``points_2d`` and the projections of ``object_points`` (M, 3)."""
    cam_pts = object_points @ rotation_cv.T + translation_cv
    z = cam_pts[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        proj = camera.project(cam_pts)
    err = np.linalg.norm(proj - points_2d, axis=1)
    return np.where(z > 0, err, np.inf)


def solve_pnp(
    points_2d: np.ndarray,
    corner_ids: np.ndarray,
    dims: np.ndarray,
    camera: Camera,
    method: str = "iterative",
) -> PoseSolution | None:
    """Pose of the height-1 cuboid with relative ``dims`` from 2D keypoints (OpenCV ``solvePnP``).

    ``iterative``: EPnP for the initial pose, then Levenberg–Marquardt refinement
    (``SOLVEPNP_ITERATIVE`` with the EPnP guess); EPnP alone below 6 points. ``epnp`` and
    ``sqpnp`` call those solvers directly.

    Args:
        points_2d: (M, 2) keypoints, pixels of ``camera``'s image (non-finite rows are dropped).
        corner_ids: (M,) box keypoint index (0..8) of each point.
        dims: (3,) relative dims [sx/sy, 1, sz/sy].
        camera: intrinsics of the image.
        method: ``"iterative"``, ``"epnp"`` or ``"sqpnp"``.

    Returns:
        The pose, or None when there are fewer than 4 points, the solver fails, or the object
        would be behind the camera (t_z ≤ 0).
    """
    if method not in _CV_FLAGS:
        raise ValueError(f"PnP: unknown method {method!r}; expected one of {', '.join(_CV_FLAGS)}")
    pts, ids = _check_inputs(points_2d, corner_ids)
    dims = np.asarray(dims, dtype=np.float64).reshape(3)
    if pts.shape[0] < 4:
        log.debug("PnP: %d points, need at least 4", pts.shape[0])
        return None
    if not np.all(np.isfinite(dims)) or np.any(dims <= 0):
        log.debug("PnP: invalid dims %s", dims.tolist())
        return None
    obj = cuboid_keypoints(dims)[ids]
    K = camera.K
    used = method
    try:
        if method == "sqpnp":
            ok, rvec, tvec = cv2.solvePnP(obj, pts, K, None, flags=cv2.SOLVEPNP_SQPNP)
        else:
            ok, rvec, tvec = cv2.solvePnP(obj, pts, K, None, flags=cv2.SOLVEPNP_EPNP)
            if method == "iterative" and ok:
                if pts.shape[0] >= MIN_POINTS_ITERATIVE:
                    ok, rvec, tvec = cv2.solvePnP(
                        obj, pts, K, None, rvec, tvec, useExtrinsicGuess=True,
                        flags=cv2.SOLVEPNP_ITERATIVE,
                    )
                else:
                    used = "epnp"
    except cv2.error as exc:
        log.debug("PnP (%s) failed: %s", method, exc)
        return None
    if not ok:
        return None
    R, _ = cv2.Rodrigues(rvec)
    t = np.asarray(tvec, dtype=np.float64).reshape(3)
    if not (np.all(np.isfinite(R)) and np.all(np.isfinite(t))) or t[2] <= 0:
        log.debug("PnP (%s): rejected pose with t_z = %.4g", method, t[2])
        return None
    err = reprojection_errors(R, t, obj, pts, camera)
    return PoseSolution(R, t, dims.copy(), float(np.mean(err)), int(pts.shape[0]), used)


def solve_pose_sampling(
    points_2d: np.ndarray,
    corner_ids: np.ndarray,
    weights: np.ndarray,
    dims: np.ndarray,
    camera: Camera,
    *,
    num_samples: int = 32,
    inlier_px: float = 4.0,
    method: str = "iterative",
    seed: int = 0,
    sample_size: int = SAMPLING_SUBSET,
) -> PoseSolution | None:
    """The ``sampling`` strategy: RANSAC-style PnP over candidate keypoints.

    Hypothesis 0 takes the highest-weight candidate of every corner. Each further hypothesis
    draws ``sample_size`` distinct corners and one candidate per drawn corner (probability ∝
    weight) and solves it with SQPnP. A hypothesis scores the number of candidates whose
    reprojection error is below ``inlier_px`` (ties: lower summed clipped error); the search stops
    early once every candidate is an inlier. The best one is refined with ``method`` on its inliers (on all candidates if it has fewer than 4).

    Args:
        points_2d: (M, 2) candidate keypoints, pixels; corner_ids: (M,) in 0..8; weights: (M,) > 0.
        dims: (3,) relative dims; camera: intrinsics.
        num_samples: number of hypotheses (including the deterministic first one).
        inlier_px: inlier threshold, pixels.
        method: final refinement solver; seed: random seed.
        sample_size: corners per random hypothesis (≥ 4; 5 avoids EPnP's coplanar 4-corner faces).
    """
    pts, ids = _check_inputs(points_2d, corner_ids)
    finite = np.isfinite(np.asarray(points_2d, dtype=np.float64)).all(axis=1)
    w = np.clip(np.asarray(weights, dtype=np.float64)[finite], 1e-6, None)
    dims = np.asarray(dims, dtype=np.float64).reshape(3)
    obj = cuboid_keypoints(dims)[ids]
    groups = [np.flatnonzero(ids == c) for c in np.unique(ids)]
    n = len(groups)
    if n < 4:
        return None
    k = min(max(int(sample_size), 4), n)
    rng = np.random.default_rng(seed)
    # hypothesis 0: best candidate of every corner; then k random corners, candidates ∝ weight
    cum = [np.cumsum(w[g]) / w[g].sum() for g in groups]
    picks = np.empty((num_samples, n), dtype=np.int64)
    u = rng.random((num_samples, n))
    for j, g in enumerate(groups):
        picks[:, j] = g[np.minimum(np.searchsorted(cum[j], u[:, j]), len(g) - 1)]
        picks[0, j] = g[np.argmax(w[g])]
    subsets = np.argsort(rng.random((num_samples, n)), axis=1)[:, :k]
    K = camera.K
    f, c = np.array([camera.fx, camera.fy]), np.array([camera.cx, camera.cy])
    seen: set[tuple[int, ...]] = set()
    best_key, best_inliers = None, None
    for s_idx in range(num_samples):
        sel = picks[s_idx] if s_idx == 0 else np.sort(picks[s_idx, subsets[s_idx]])
        key_sel = tuple(sel.tolist())
        if key_sel in seen:
            continue
        seen.add(key_sel)
        try:
            ok, rvec, tvec = cv2.solvePnP(obj[sel], pts[sel], K, None, flags=cv2.SOLVEPNP_SQPNP)
        except cv2.error:
            continue
        if not ok or tvec[2, 0] <= 0:
            continue
        R, _ = cv2.Rodrigues(rvec)
        cam_pts = obj @ R.T + tvec.reshape(3)
        z = cam_pts[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            err = np.linalg.norm(cam_pts[:, :2] / z[:, None] * f + c - pts, axis=1)
        err = np.where(z > 0, err, np.inf)
        inl = err < inlier_px
        key = (int(inl.sum()), -float(np.minimum(err, inlier_px).sum()))
        if best_key is None or key > best_key:
            best_key, best_inliers = key, inl
            if key[0] == len(pts):  # every candidate agrees: nothing left to find
                break
    if best_inliers is None or best_inliers.sum() < 4:
        return solve_pnp(pts, ids, dims, camera, method=method)
    return solve_pnp(pts[best_inliers], ids[best_inliers], dims, camera, method=method)


def lift_keypoints(
    points_2d: np.ndarray, corner_ids: np.ndarray, camera: Camera, method: str = "iterative"
) -> PoseSolution | None:
    """Keypoint lifting without a dims prediction (MobilePose-style EPnP with the dims free).

    Any box is an affine image of the unit box, and affine maps keep barycentric coordinates:
    each keypoint is ``Σ_j α_ij c_j`` with fixed ``α`` (from the unit box and 4 control points:
    centre and the three unit axis points) and 4 unknown camera-frame control points ``c_j``.
    Each 2D point gives two linear equations in the 12 unknowns (normalised coordinates
    ``x = (u − cx)/fx``: ``Σ α (X_j − x Z_j) = 0`` and likewise for y); the solution is the
    null vector of this system (SVD), defined up to scale. The 9 lifted keypoints are fitted with
    :func:`~catpose.geometry.box.fit_box_parameters`, the dims normalised to height 1, and the
    pose refined by :func:`solve_pnp` against a cuboid with these dims.

    Args:
        points_2d: (M, 2) keypoints (pixels), M ≥ 6; corner_ids: (M,) in 0..8.
        camera: intrinsics; method: solver for the final refinement.

    Returns:
        A pose whose ``dims`` are the lifted relative dims, or None if lifting fails.
    """
    pts, ids = _check_inputs(points_2d, corner_ids)
    if pts.shape[0] < MIN_POINTS_LIFTING or np.unique(ids).size < MIN_POINTS_LIFTING:
        log.debug("lifting: %d points on %d corners, need 6", pts.shape[0], np.unique(ids).size)
        return None
    alphas = _barycentric(UNIT_KEYPOINTS)  # (9, 4)
    xy = (pts - [camera.cx, camera.cy]) / [camera.fx, camera.fy]
    a = alphas[ids]  # (M, 4)
    rows = np.zeros((2 * pts.shape[0], 12))
    # unknown vector: [X0, Y0, Z0, X1, Y1, Z1, ...]
    rows[0::2, 0::3] = a
    rows[0::2, 2::3] = -a * xy[:, :1]
    rows[1::2, 1::3] = a
    rows[1::2, 2::3] = -a * xy[:, 1:]
    _, sv, vt = np.linalg.svd(rows)
    control = vt[-1].reshape(4, 3)
    kps = alphas @ control  # (9, 3)
    if np.mean(kps[:, 2]) < 0:
        kps = -kps
    if not np.all(np.isfinite(kps)) or np.any(kps[:, 2] <= 0):
        log.debug("lifting: lifted box is not in front of the camera")
        return None
    _, _, scale = fit_box_parameters(kps)
    if scale[1] <= 1e-12 or np.any(scale <= 1e-12):
        return None
    dims = scale / scale[1]
    sol = solve_pnp(pts, ids, dims, camera, method=method)
    if sol is None:
        return None
    return PoseSolution(
        sol.rotation_cv, sol.translation_cv, sol.dims, sol.reprojection_error_px, sol.num_points,
        f"lifting+{sol.method}",
    )


def _barycentric(points: np.ndarray) -> np.ndarray:
    """(N, 4) coordinates of unit-box ``points`` (N, 3) w.r.t. control points 0, e_x, e_y, e_z."""
    p = np.asarray(points, dtype=np.float64)
    return np.concatenate([1.0 - p.sum(axis=1, keepdims=True), p], axis=1)


def plane_basis_cv(plane: Plane) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The ground plane in the OpenCV camera frame: (centre, up normal, e1, e2), each (3,).

    The normal is oriented toward the camera (the side the objects are seen from: the camera
    origin has a positive distance), and ``e1``, ``e2`` complete it to a right-handed orthonormal
    basis ``(e1, e2, normal)`` of directions in the plane.
    """
    c = gl_to_cv(plane.center_gl)
    n = gl_to_cv(plane.normal_gl)
    if float(-c @ n) < 0:
        n = -n
    helper = np.eye(3)[int(np.argmin(np.abs(n)))]
    e1 = np.cross(helper, n)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    return c, n, e1, e2


def _upright_pose(params: np.ndarray, dims: np.ndarray, basis) -> tuple[np.ndarray, np.ndarray]:
    """(R_cv, t_cv) of a box of metric dims ``exp(params[3]) * dims`` standing on the plane."""
    R, t = _upright_poses(np.asarray(params, dtype=np.float64)[None], dims, basis)
    return R[0], t[0]


def _upright_poses(params: np.ndarray, dims: np.ndarray, basis) -> tuple[np.ndarray, np.ndarray]:
    """Batched :func:`_upright_pose`: params (K, 4) = (yaw, a, b, log size) → R (K, 3, 3), t (K, 3).

    The box's x axis is ``cos(yaw) e1 + sin(yaw) e2``, its y axis the plane normal, and the centre
    of its bottom face the plane point ``c + a e1 + b e2``.
    """
    c, n, e1, e2 = basis
    theta, a, b, log_s = params.T
    cos, sin = np.cos(theta)[:, None], np.sin(theta)[:, None]
    x = cos * e1 + sin * e2
    z = sin * e1 - cos * e2  # x × n, as (e1, e2, n) is right-handed
    R = np.stack([x, np.broadcast_to(n, x.shape), z], axis=2)
    t = c + a[:, None] * e1 + b[:, None] * e2 + (0.5 * np.exp(log_s) * dims[1])[:, None] * n
    return R, t


def _levenberg_marquardt(residuals, start: np.ndarray, max_iter: int = 100) -> tuple[np.ndarray, float]:
    """Minimise ``|residuals(p)|²`` from ``start`` (forward-difference Jacobian, Marquardt damping).

    ``residuals`` maps parameter sets (K, P) to residual vectors (K, N) in one call, so the
    Jacobian costs one batched evaluation. Returns the parameters and their cost.
    """
    p = np.asarray(start, dtype=np.float64).copy()
    r = residuals(p[None])[0]
    cost, lam = float(r @ r), 1e-3
    step = 1e-7 * np.maximum(1.0, np.abs(p))
    for _ in range(max_iter):
        J = ((residuals(p[None] + np.diag(step)) - r) / step[:, None]).T  # (N, P)
        A, g = J.T @ J, J.T @ r
        for _ in range(12):
            try:
                d = np.linalg.solve(A + lam * np.diag(np.diag(A) + 1e-12), -g)
            except np.linalg.LinAlgError:
                return p, cost
            with np.errstate(over="ignore", invalid="ignore"):  # a wild step: rejected below
                r_new = residuals((p + d)[None])[0]
                cost_new = float(r_new @ r_new)
            if np.isfinite(cost_new) and cost_new < cost:
                break
            lam *= 4.0
        else:
            return p, cost  # no step lowers the cost: a minimum
        p, r, gain, cost = p + d, r_new, cost - cost_new, cost_new
        lam = max(lam / 3.0, 1e-12)
        if gain <= 1e-12 * cost_new or np.linalg.norm(d) <= 1e-12 * (1.0 + np.linalg.norm(p)):
            break
    return p, cost


def solve_upright(
    points_2d: np.ndarray,
    corner_ids: np.ndarray,
    dims: np.ndarray,
    camera: Camera,
    plane: Plane,
    init: PoseSolution,
    robust_scale_px: float | None = None,
    yaw_starts: int = 1,
) -> PoseSolution | None:
    """The box standing on the ground plane that best explains the 2D keypoints.

    Objectron's boxes (and the generator's) stand on the annotated plane: their y axis is its
    normal and their bottom face lies in it. With the plane known, a box has 4 unknowns — the
    yaw about the normal, the footprint's position in the plane (2) and the size (the relative
    ``dims`` fixed) — instead of PnP's 6 plus the ground-plane rescaling, which uses only the
    4 lowest corners. All keypoints then fix the box's position along the camera ray. Solved by
    Levenberg–Marquardt on the pixel reprojection error, started from the free pose ``init``
    (rescaled onto the plane, its x axis projected into it).

    Args:
        points_2d: (M, 2) keypoints, pixels of ``camera``'s image; corner_ids: (M,) in 0..8.
        dims: (3,) relative dims [sx/sy, 1, sz/sy].
        camera: intrinsics; plane: the ground plane (Objectron camera frame).
        init: the free PnP pose of the same keypoints (height-1 units).
        robust_scale_px: None = least squares; a scale c > 0 (pixels) = the Cauchy loss
            ``c² log(1 + (|r|/c)²)`` of each keypoint's reprojection error ``|r|``, so a keypoint
            far off (an occluded corner placed wrongly) pulls the box less than under squares.
        yaw_starts: 1 = start from the free pose's yaw only; k > 1 = also from that yaw plus
            every multiple of 2π/k, keeping the fit of lowest cost (the free pose's yaw may sit
            in the wrong basin, e.g. a quarter turn off for a box of near-square footprint).

    Returns:
        The upright pose in height-1 units (``method`` ``"upright"``), or None when the fit
        fails, puts the box behind the camera or collapses (its projection spans less than
        :data:`MIN_UPRIGHT_SPAN` of the keypoints' span). Its ``reprojection_error_px`` is the mean
        pixel error whatever the loss.
    """
    pts, ids = _check_inputs(points_2d, corner_ids)
    dims = np.asarray(dims, dtype=np.float64).reshape(3)
    if robust_scale_px is not None and not (np.isfinite(robust_scale_px) and robust_scale_px > 0):
        raise ValueError(f"solve_upright: robust_scale_px must be None or > 0, got {robust_scale_px}")
    if int(yaw_starts) != yaw_starts or yaw_starts < 1:
        raise ValueError(f"solve_upright: yaw_starts must be an integer >= 1, got {yaw_starts}")
    if pts.shape[0] < 3:
        return None
    basis = plane_basis_cv(plane)
    c, n, e1, e2 = basis
    with np.errstate(divide="ignore", invalid="ignore"):
        s0 = ground_plane_scale(cv_to_gl(init.keypoints_3d_cv), plane)
    if not np.isfinite(s0) or s0 <= 0:
        return None
    x0 = init.rotation_cv[:, 0] - (init.rotation_cv[:, 0] @ n) * n
    if np.linalg.norm(x0) < 1e-6:  # the free box lies on its side: start from its z axis
        x0 = np.cross(n, init.rotation_cv[:, 2])
    foot = s0 * init.translation_cv - c
    start = np.array([np.arctan2(x0 @ e2, x0 @ e1), foot @ e1, foot @ e2, np.log(s0)])
    obj = cuboid_keypoints(dims)[ids]
    f, pp = np.array([camera.fx, camera.fy]), np.array([camera.cx, camera.cy])

    def residuals(params: np.ndarray) -> np.ndarray:  # (K, 4) -> (K, 2M) pixels
        R, t = _upright_poses(params, dims, basis)
        cam = np.exp(params[:, 3])[:, None, None] * (obj @ R.transpose(0, 2, 1)) + t[:, None, :]
        z = np.maximum(cam[..., 2], 1e-9)
        r = cam[..., :2] / z[..., None] * f + pp - pts  # (K, M, 2)
        if robust_scale_px is not None:  # |r'|² = c² log(1 + |r|²/c²): the Cauchy loss, per keypoint
            n2 = np.sum(r * r, axis=-1, keepdims=True)
            c2 = robust_scale_px**2
            with np.errstate(divide="ignore", invalid="ignore"):
                gain = np.where(n2 > 1e-24, np.sqrt(c2 * np.log1p(n2 / c2) / n2), 1.0)
            r = r * gain
        return r.reshape(params.shape[0], -1)

    best, best_cost = _levenberg_marquardt(residuals, start)
    for k in range(1, int(yaw_starts)):
        p, cost = _levenberg_marquardt(residuals, start + np.array([2.0 * np.pi * k / yaw_starts, 0, 0, 0]))
        if np.isfinite(cost) and cost < best_cost:
            best, best_cost = p, cost
    R, t = _upright_pose(best, dims, basis)
    s = float(np.exp(best[3]))
    if not (np.all(np.isfinite(t)) and np.isfinite(s)) or s <= 0:
        return None
    t_rel = t / s
    err = reprojection_errors(R, t_rel, obj, pts, camera)
    if not np.all(np.isfinite(err)):  # a keypoint behind the camera
        return None
    fitted = camera.project((obj @ R.T) * s + t)
    if keypoint_size(fitted) < MIN_UPRIGHT_SPAN * keypoint_size(pts):
        log.debug("upright fit collapsed: %.3g px span for keypoints spanning %.3g px",
                  keypoint_size(fitted), keypoint_size(pts))
        return None
    return PoseSolution(R, t_rel, dims.copy(), float(np.mean(err)), int(pts.shape[0]), "upright")


def keypoint_size(points_2d: np.ndarray) -> float:
    """The larger side of the 2D bounding box of the finite rows of ``points_2d`` (M, 2); 0 if none."""
    pts = np.asarray(points_2d, dtype=np.float64).reshape(-1, 2)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    return float(np.max(pts.max(axis=0) - pts.min(axis=0))) if pts.shape[0] else 0.0


def upright_fit(
    free: PoseSolution,
    points_2d: np.ndarray,
    corner_ids: np.ndarray,
    camera: Camera,
    plane: Plane,
    tolerance_px: float,
    robust_scale_px: float | None = None,
    yaw_starts: int = 1,
) -> tuple[PoseSolution | None, bool]:
    """:func:`solve_upright` of the keypoints, and whether it explains them about as well as ``free``.

    The upright pose is acceptable when its mean reprojection error exceeds the free pose's by at
    most ``tolerance_px`` (callers: ``decode.upright_tolerance`` × :func:`keypoint_size` of the
    detection's corners): a tilted object — a book leaning on a shelf — does not fit standing on
    the plane. ``robust_scale_px`` and ``yaw_starts``: as :func:`solve_upright`.

    Returns:
        (the upright pose, or None when the fit fails; True when it is acceptable).
    """
    up = solve_upright(points_2d, corner_ids, free.dims, camera, plane, free, robust_scale_px, yaw_starts)
    if up is None:
        return None, False
    if up.reprojection_error_px - free.reprojection_error_px > tolerance_px:
        log.debug("upright fit rejected: %.2f px vs %.2f px free", up.reprojection_error_px,
                  free.reprojection_error_px)
        return up, False
    return up, True


def upright_or_free(free: PoseSolution, points_2d: np.ndarray, corner_ids: np.ndarray, camera: Camera,
                    plane: Plane, tolerance_px: float, **options) -> PoseSolution:
    """The upright pose of :func:`upright_fit` where it is acceptable, else ``free``: a tilted
    object keeps its free pose, and so does a box whose fit fails. ``options``:
    ``robust_scale_px``, ``yaw_starts`` (as :func:`solve_upright`)."""
    up, ok = upright_fit(free, points_2d, corner_ids, camera, plane, tolerance_px, **options)
    return up if ok else free


def ground_plane_scale(keypoints_3d_gl: np.ndarray, plane: Plane) -> float:
    """Factor that puts a box on the ground plane (evaluation.md), Objectron camera frame.

    ``d_i = v_i · n`` for the 8 corners; with the 4 smallest, ``s = mean((c · n) / d_i)``
    (the evaluator's :func:`catpose.geometry.metrics.plane_scale`, so prediction and evaluation
    rescale identically).

    Args:
        keypoints_3d_gl: (9, 3) box keypoints in the Objectron camera frame.
        plane: the ground plane (Objectron camera frame).
    """
    kp = np.asarray(keypoints_3d_gl, dtype=np.float64)
    if kp.shape != (NUM_KEYPOINTS, 3):
        raise ValueError(f"ground_plane_scale: expected keypoints (9, 3), got {kp.shape}")
    return plane_scale(kp, plane.center_gl, plane.normal_gl)


def metric_scale(
    keypoints_3d_cv: np.ndarray, object_height: float | None = None, plane: Plane | None = None
) -> tuple[float, ScaleSource]:
    """The factor that makes a height-1 box metric, and the cue it came from.

    A known object height wins over a ground plane; with neither the box stays relative.

    Args:
        keypoints_3d_cv: (9, 3) height-1 box keypoints, OpenCV camera frame.
        object_height: the object's height in metres, or None.
        plane: ground plane in the Objectron camera frame, or None.

    Returns:
        (factor, scale_source) with scale_source in ``"object_height"``, ``"ground_plane"``, ``"none"``.
    """
    if object_height is not None:
        h = float(object_height)
        if not np.isfinite(h) or h <= 0:
            raise ValueError(f"object_height: expected a positive number of metres, got {object_height!r}")
        return h, "object_height"
    if plane is not None:
        if not isinstance(plane, Plane):
            raise ValueError(f"plane: expected a catpose.structures.Plane, got {type(plane).__name__}")
        with np.errstate(divide="ignore", invalid="ignore"):
            s = ground_plane_scale(cv_to_gl(keypoints_3d_cv), plane)
        if not np.isfinite(s) or s <= 0:
            log.warning("ground-plane scale %.4g is not positive; keeping relative scale", s)
            return 1.0, "none"
        return s, "ground_plane"
    return 1.0, "none"
