"""Objectron's per-instance geometry metrics: plane rescaling, viewpoint, symmetric IoU, 2D/3D errors.

All boxes are (9, 3) keypoints in Objectron order (centre, then corners 1..8) in one common frame;
the protocol uses the Objectron/OpenGL camera frame (``*_gl``: objects in front have z < 0), see
``docs/evaluation.md``. Angles are in degrees unless a name says ``_rad``.
"""

from __future__ import annotations

import logging

import numpy as np

from catpose.geometry.box import NUM_KEYPOINTS, UNIT_KEYPOINTS
from catpose.geometry.iou import check_batch, check_keypoints, iou3d_batch

logger = logging.getLogger(__name__)


def _check_vector(x, name: str, shape: tuple[int, ...]) -> np.ndarray:
    arr = np.asarray(x, dtype=np.float64)
    if arr.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {arr.shape}")
    return arr


# ----------------------------------------------------------------------------------------------
# Ground-plane rescaling
# ----------------------------------------------------------------------------------------------


def plane_scale_batch(
    boxes: np.ndarray, plane_centers: np.ndarray, plane_normals: np.ndarray
) -> np.ndarray:
    """Scale factors that put each box's 4 lowest corners on its ground plane (Objectron's hack).

    ``d_i = v_i · n`` for the 8 corners; with the 4 smallest, ``s = mean_i (c · n) / d_i``.
    Scaling the box about the camera origin by ``s`` (``s · keypoints``) seats it on the plane.

    Args:
        boxes: (N, 9, 3) keypoints in the camera frame (Objectron/GL for Objectron planes).
        plane_centers: (N, 3) a point on each plane, same frame.
        plane_normals: (N, 3) the plane normals, same frame.

    Returns:
        (N,) scale factors.

    Example:
        >>> box = UNIT_KEYPOINTS[None] + [0.0, 0.0, -3.0]  # bottom face at y = -0.5
        >>> plane_scale_batch(box, [[0.0, -1.0, 0.0]], [[0.0, 1.0, 0.0]]).tolist()
        [2.0]
    """
    kp = check_batch(boxes, "boxes")
    n = len(kp)
    c = _check_vector(plane_centers, "plane_centers", (n, 3))
    nrm = _check_vector(plane_normals, "plane_normals", (n, 3))
    dots = np.sort(np.einsum("nkj,nj->nk", kp[:, 1:], nrm), axis=1)[:, :4]
    centre_dot = np.einsum("nj,nj->n", c, nrm)
    return np.mean(centre_dot[:, None] / dots, axis=1)


def plane_scale(box: np.ndarray, plane_center: np.ndarray, plane_normal: np.ndarray) -> float:
    """Scale factor putting the box's 4 lowest corners on the plane (see :func:`plane_scale_batch`).

    Args:
        box: (9, 3) keypoints in the camera frame.
        plane_center: (3,) a point on the ground plane; plane_normal: (3,) its normal.

    Example:
        >>> plane_scale(UNIT_KEYPOINTS + [0.0, 0.0, -3.0], [0.0, -1.0, 0.0], [0.0, 1.0, 0.0])
        2.0
    """
    kp = check_keypoints(box, "box")
    c = _check_vector(plane_center, "plane_center", (3,))
    nrm = _check_vector(plane_normal, "plane_normal", (3,))
    return float(plane_scale_batch(kp[None], c[None], nrm[None])[0])


# ----------------------------------------------------------------------------------------------
# Viewpoint
# ----------------------------------------------------------------------------------------------


def camera_ray_batch(boxes: np.ndarray) -> np.ndarray:
    """The camera origin expressed in each box's (scaled) frame — Objectron's ``compute_ray``.

    Objectron fits, by least squares over the 9 keypoints, the 4x4 ``M`` with
    ``M · [V_cam; 1] = [S · V_unit; 1]`` where ``S`` holds the side lengths measured on single
    edges (|v5 − v1|, |v3 − v1|, |v2 − v1|) — not the 4-edge means of the box fit — and returns
    ``M[:3, 3]`` (the translation of the inverse of the scaled-unit-box → box transform). For an
    exact box ``R · (s ⊙ unit) + t`` this is ``−Rᵀ t``.

    Args:
        boxes: (N, 9, 3) keypoints in the camera frame.

    Returns:
        (N, 3) rays (x, y, z) in the box frame (+y up, +z front); NaN for a degenerate box.

    Example:
        >>> camera_ray_batch(UNIT_KEYPOINTS[None] + [0.0, 0.0, -2.0]).round(12).tolist()
        [[0.0, 0.0, 2.0]]
    """
    kp = check_batch(boxes, "boxes")
    size = np.stack([np.linalg.norm(kp[:, 5] - kp[:, 1], axis=-1),
                     np.linalg.norm(kp[:, 3] - kp[:, 1], axis=-1),
                     np.linalg.norm(kp[:, 2] - kp[:, 1], axis=-1)], axis=-1)  # fmt: skip
    ones = np.ones((len(kp), NUM_KEYPOINTS, 1))
    obj_h = np.concatenate([UNIT_KEYPOINTS[None] * size[:, None, :], ones], axis=-1)  # (N, 9, 4)
    cam_h = np.concatenate([kp, ones], axis=-1)
    A = obj_h.transpose(0, 2, 1) @ cam_h  # (S·Vo)_h · Vc_hᵀ
    B = cam_h.transpose(0, 2, 1) @ cam_h  # Vc_h · Vc_hᵀ (symmetric)
    # Degenerate (flat or collapsed) boxes have a singular system: their ray is undefined (NaN),
    # so a viewpoint error computed from it is a miss at every threshold.
    ok = np.linalg.cond(B) < 1e12
    rays = np.full((len(kp), 3), np.nan)
    if np.any(ok):
        M = np.linalg.solve(B[ok], A[ok].transpose(0, 2, 1)).transpose(0, 2, 1)  # A · B⁻¹
        rays[ok] = M[:, :3, 3]
    return rays


def viewpoint_batch(boxes: np.ndarray) -> np.ndarray:
    """Azimuth and elevation (degrees) of the camera seen from each box.

    ``(x, y, z)`` = :func:`camera_ray_batch`; azimuth = atan2(z, x), elevation =
    atan2(y, hypot(x, z)), both in (−180, 180]. A camera straight in front of the box's +z face
    has azimuth 90, elevation 0; in front of the +x face azimuth 0; straight above elevation 90.

    Args:
        boxes: (N, 9, 3) keypoints in the camera frame.

    Returns:
        (N, 2) [azimuth_deg, elevation_deg].

    Example:
        >>> viewpoint_batch(UNIT_KEYPOINTS[None] + [0.0, 0.0, -2.0]).round(9).tolist()
        [[90.0, 0.0]]
    """
    kp = check_batch(boxes, "boxes")
    if np.any(kp[:, 0, 2] > 0):
        logger.debug("viewpoint: some box centres have z > 0 (Objectron boxes should have z < 0)")
    x, y, z = camera_ray_batch(kp).T
    return np.degrees(np.stack([np.arctan2(z, x), np.arctan2(y, np.hypot(x, z))], axis=-1))


def viewpoint(box: np.ndarray) -> tuple[float, float]:
    """(azimuth_deg, elevation_deg) of the camera seen from the box (see :func:`viewpoint_batch`).

    Args:
        box: (9, 3) keypoints in the camera frame.

    Example:
        >>> [round(v, 9) for v in viewpoint(UNIT_KEYPOINTS + [2.0, 0.0, 0.0])]
        [180.0, 0.0]
    """
    kp = check_keypoints(box, "box")
    az, el = viewpoint_batch(kp[None])[0]
    return float(az), float(el)


def angle_errors(
    az_pred: np.ndarray, el_pred: np.ndarray, az_gt: np.ndarray, el_gt: np.ndarray,
    symmetric_n: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Azimuth and elevation errors (degrees) from angles (...) in degrees, Objectron's rules.

    Elevation error ``|Δel|``. Azimuth error ``|Δaz|``, replaced by ``360 − |Δaz|`` when over 180.
    With ``symmetric_n = N`` (an N-fold symmetry about the up axis) the azimuth error is reduced
    modulo ``360/N`` and taken to the nearest symmetric copy: ``min(e mod p, p − e mod p)``.

    Example:
        >>> [float(e) for e in angle_errors(179.0, 5.0, -179.0, 2.0)]
        [2.0, 3.0]
    """
    d_az = np.abs(np.asarray(az_pred, dtype=np.float64) - np.asarray(az_gt, dtype=np.float64))
    d_az = np.where(d_az > 180.0, 360.0 - d_az, d_az)
    if symmetric_n is not None:
        if int(symmetric_n) != symmetric_n or symmetric_n < 1:
            raise ValueError(f"symmetric_n: expected a positive integer, got {symmetric_n!r}")
        period = 360.0 / symmetric_n
        d_az = np.mod(d_az, period)
        d_az = np.minimum(d_az, period - d_az)
    d_el = np.abs(np.asarray(el_pred, dtype=np.float64) - np.asarray(el_gt, dtype=np.float64))
    return d_az, d_el


def viewpoint_error(
    pred: np.ndarray, gt: np.ndarray, symmetric_n: int | None = None
) -> tuple[float, float]:
    """(azimuth_error_deg, elevation_error_deg) between two boxes' viewpoints.

    Args:
        pred, gt: (9, 3) keypoints in the camera frame (the ground truth at metric scale; the
            viewpoint itself is scale-invariant).
        symmetric_n: N for an N-fold symmetric category (see :func:`angle_errors`), else None.

    Example:
        >>> box = UNIT_KEYPOINTS + [0.0, 0.0, -2.0]
        >>> [round(e, 9) for e in viewpoint_error(box, box)]
        [0.0, 0.0]
    """
    p = check_keypoints(pred, "pred")
    g = check_keypoints(gt, "gt")
    (az_p, el_p), (az_g, el_g) = viewpoint_batch(np.stack([p, g]))
    d_az, d_el = angle_errors(az_p, el_p, az_g, el_g, symmetric_n)
    return float(d_az), float(d_el)


# ----------------------------------------------------------------------------------------------
# Symmetric IoU
# ----------------------------------------------------------------------------------------------


def rotations_about_axis(axis: np.ndarray, angles_rad: np.ndarray) -> np.ndarray:
    """(K, 3, 3) rotations by ``angles_rad`` (K,) about the direction ``axis`` (3,) (Rodrigues).

    Example:
        >>> np.round(rotations_about_axis([0, 1, 0], [np.pi / 2])[0] @ [1, 0, 0], 12).tolist()
        [0.0, 0.0, -1.0]
    """
    k = _check_vector(axis, "axis", (3,))
    norm = np.linalg.norm(k)
    if norm == 0:
        raise ValueError("axis: expected a non-zero direction, got (0, 0, 0)")
    k = k / norm
    th = np.asarray(angles_rad, dtype=np.float64).reshape(-1)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    s, c = np.sin(th)[:, None, None], np.cos(th)[:, None, None]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


def symmetric_rotations(box: np.ndarray, num_angles: int = 100) -> np.ndarray:
    """The box rotated about its own up axis at ``linspace(0, 2π, num_angles)``.

    The axis is the direction corner 1 → corner 3 (the box's +y edge) through keypoint 0.

    Args:
        box: (9, 3) keypoints.

    Returns:
        (num_angles, 9, 3) rotated keypoints (the first equals the input). A box of zero height
        has no up axis and is returned unrotated (its IoU with anything is 0 anyway).

    Example:
        >>> symmetric_rotations(UNIT_KEYPOINTS, 5).shape
        (5, 9, 3)
    """
    kp = check_keypoints(box, "box")
    if int(num_angles) != num_angles or num_angles < 1:
        raise ValueError(f"num_angles: expected a positive integer, got {num_angles!r}")
    axis = kp[3] - kp[1]
    if not np.linalg.norm(axis) > 1e-12:  # a box with no height (degenerate prediction)
        return np.repeat(kp[None], int(num_angles), axis=0)  # has no up axis: nothing to rotate
    rot = rotations_about_axis(axis, np.linspace(0.0, 2.0 * np.pi, int(num_angles)))
    centre = kp[0]
    return (kp - centre)[None] @ rot.transpose(0, 2, 1) + centre


def symmetric_best_rotation(
    pred: np.ndarray, gt: np.ndarray, num_angles: int = 100
) -> tuple[float, np.ndarray]:
    """Best 3D IoU over rotations of ``pred`` about its up axis, and that rotated prediction.

    Args:
        pred, gt: (9, 3) keypoints in one frame (``pred`` already rescaled if it needs it).
        num_angles: rotations at ``linspace(0, 2π, num_angles)`` (Objectron/CenterPose: 100).

    Returns:
        (best_iou, rotated_pred (9, 3)); the first best angle wins ties.

    Example:
        >>> box = UNIT_KEYPOINTS * [1.0, 2.0, 1.0]
        >>> best, rotated = symmetric_best_rotation(box, box)
        >>> round(best, 9), rotated.shape
        (1.0, (9, 3))
    """
    g = check_keypoints(gt, "gt")
    candidates = symmetric_rotations(pred, num_angles)
    ious = iou3d_batch(candidates, np.broadcast_to(g, candidates.shape))
    best = int(np.argmax(ious))
    return float(ious[best]), candidates[best]


def symmetric_iou3d(pred: np.ndarray, gt: np.ndarray, num_angles: int = 100) -> float:
    """Max 3D IoU over rotations of ``pred`` about its up axis (see :func:`symmetric_best_rotation`).

    Example:
        >>> box = UNIT_KEYPOINTS * [1.0, 2.0, 1.0]
        >>> round(symmetric_iou3d(box, box), 9)
        1.0
    """
    return symmetric_best_rotation(pred, gt, num_angles)[0]


# ----------------------------------------------------------------------------------------------
# 2D and 3D keypoint errors
# ----------------------------------------------------------------------------------------------


def projection_error_2d_batch(pred_2d: np.ndarray, gt_2d: np.ndarray) -> np.ndarray:
    """Mean distance over the 8 projected corners (index 1..8; the centre excluded).

    Args:
        pred_2d, gt_2d: (N, 9, 2) projections in normalised image coordinates ([0, 1] per axis,
            x along columns), so the error is in image-size units.

    Returns:
        (N,) errors.

    Example:
        >>> gt = np.zeros((1, 9, 2))
        >>> projection_error_2d_batch(gt + [0.03, 0.04], gt).round(12).tolist()
        [0.05]
    """
    p = np.asarray(pred_2d, dtype=np.float64)
    g = np.asarray(gt_2d, dtype=np.float64)
    for name, arr in (("pred_2d", p), ("gt_2d", g)):
        if arr.ndim != 3 or arr.shape[1:] != (NUM_KEYPOINTS, 2):
            raise ValueError(f"{name}: expected shape (N, 9, 2), got {arr.shape}")
    if p.shape != g.shape:
        raise ValueError(f"pred_2d and gt_2d: expected equal shapes, got {p.shape} and {g.shape}")
    return np.linalg.norm(p[:, 1:] - g[:, 1:], axis=-1).mean(axis=1)


def projection_error_2d(pred_2d: np.ndarray, gt_2d: np.ndarray) -> float:
    """Mean distance over the 8 projected corners, inputs (9, 2) in normalised image coordinates.

    Example:
        >>> gt = np.zeros((9, 2))
        >>> round(projection_error_2d(gt + [0.03, 0.04], gt), 12)
        0.05
    """
    p = _check_vector(pred_2d, "pred_2d", (NUM_KEYPOINTS, 2))
    g = _check_vector(gt_2d, "gt_2d", (NUM_KEYPOINTS, 2))
    return float(projection_error_2d_batch(p[None], g[None])[0])


def box_points(box: np.ndarray, samples_per_axis: int | None = None) -> np.ndarray:
    """Points standing for a box: its 9 keypoints, or a dense lattice over its volume.

    With ``samples_per_axis = k`` (≥ 2) the points are the k³ trilinear interpolations of the 8
    corners at parameters ``linspace(0, 1, k)`` per axis, so point i of two boxes corresponds.

    Args:
        box: (9, 3) keypoints.

    Returns:
        (9, 3) or (k³, 3) points.

    Example:
        >>> box_points(UNIT_KEYPOINTS, 3).shape
        (27, 3)
    """
    kp = check_keypoints(box, "box")
    if samples_per_axis is None:
        return kp
    k = int(samples_per_axis)
    if k != samples_per_axis or k < 2:
        raise ValueError(
            f"samples_per_axis: expected an integer ≥ 2 or None, got {samples_per_axis!r}"
        )
    u = np.linspace(0.0, 1.0, k)
    a, b, c = (g.reshape(-1, 1) for g in np.meshgrid(u, u, u, indexing="ij"))
    corners = kp[1:].reshape(2, 2, 2, 3)  # [x-, x+][y-, y+][z-, z+]
    out = np.zeros((k**3, 3))
    for i, wi in enumerate((1 - a, a)):
        for j, wj in enumerate((1 - b, b)):
            for m, wm in enumerate((1 - c, c)):
                out += wi * wj * wm * corners[i, j, m]
    return out


def add(pred: np.ndarray, gt: np.ndarray, samples_per_axis: int | None = None) -> float:
    """ADD: mean distance between corresponding points of the two boxes (frame units, e.g. m).

    Args:
        pred, gt: (9, 3) keypoints in one frame.
        samples_per_axis: None for the 9 keypoints, else a k³ lattice (see :func:`box_points`).

    Example:
        >>> round(add(UNIT_KEYPOINTS + [0.0, 0.0, 0.1], UNIT_KEYPOINTS), 12)
        0.1
    """
    p = box_points(pred, samples_per_axis)
    g = box_points(gt, samples_per_axis)
    return float(np.linalg.norm(p - g, axis=-1).mean())


def adds(pred: np.ndarray, gt: np.ndarray, samples_per_axis: int | None = None) -> float:
    """ADD-S: mean over the ground-truth points of the distance to the nearest predicted point.

    Symmetry-aware variant of :func:`add` (no correspondence needed). With the 9 keypoints it is
    coarse (a 90° turn of a cube scores 0 only at its corners); a lattice
    (``samples_per_axis`` ≥ 2, :func:`box_points`) approximates the continuous ADD-S.

    Args:
        pred, gt: (9, 3) keypoints in one frame.

    Example:
        >>> box = UNIT_KEYPOINTS
        >>> round(adds(box[[0, 5, 6, 7, 8, 1, 2, 3, 4]], box), 12)  # corners permuted
        0.0
    """
    p = box_points(pred, samples_per_axis)
    g = box_points(gt, samples_per_axis)
    nearest = np.full(len(g), np.inf)
    for start in range(0, len(p), 4096):
        chunk = p[start : start + 4096]
        dist = np.linalg.norm(g[:, None, :] - chunk[None, :, :], axis=-1)
        nearest = np.minimum(nearest, dist.min(axis=1))
    return float(nearest.mean())
