"""Exact 3D IoU of two oriented boxes, as the Objectron evaluation defines it.

Both implementations follow ``docs/evaluation.md``: each box is replaced by the box fitted
to its keypoints (:func:`~catpose.geometry.box.fit_box_parameters`); for the ordered pairs (A, B)
and (B, A) the template box is expressed in the source box's frame (the inverse of the source's
fitted 4x4 ``[R | t]``), each of its 6 faces is clipped against the source's 6 slab planes with
Sutherland–Hodgman (plane thickness ``EPS = 1e-6``; intersection ``p = α·prev + (1-α)·cur`` with
``α = (cur_a − plane_a) / (cur_a − prev_a)``) and mapped back. The intersection volume is the
volume of the convex polytope bounded by the clipped faces; the box volumes in the union are
``|det(v2 − v1, v3 − v1, v5 − v1)|`` of the *given* keypoints. Boxes that only touch (a flat
intersection) have IoU 0.

- :func:`iou3d_reference` is the straightforward per-pair version (Python loops; Qhull for the
  hull volume of all collected points, plus the template corners inside the source box). It is
  the oracle of the tests and the benchmark baseline.
- :func:`iou3d_batch` vectorises everything over pairs with numpy. Clipping runs for all faces of
  all pairs at once on fixed-size polygon arrays (padding slots repeat the polygon's first
  vertex, so cyclic sums stay exact), with the same ε classification and intersection formula.
  The intersection of two convex boxes is a convex polytope whose boundary is made of B's faces
  clipped to A and A's faces clipped to B, so no hull is needed: by the divergence theorem with
  ``F = (x − hi_x) e_x`` in A's frame (div F = 1, F·n = 0 on five of A's faces),
  ``I = Σ_{B's clipped faces} ∫ F·n + (hi_x − lo_x) · area(A's −x face clipped to B)``, exact
  for polygons (fan triangles) — 7 clipped faces per pair. A's −x face lying in a face plane
  of B with the same outward side is counted once (B's copy). Pairs where a vertex falls *near*
  a clipping plane but not on it (``1e-9 < |d| ≤ EPS``: there the ε rule makes the official
  point set differ from the exact polytope by up to ε·area) are recomputed with
  :func:`iou3d_reference`, so the batch matches the reference to rounding in practice (checked
  for B's clipped faces and every corner of A; ε-effects elsewhere are O(ε²)).

Frames: all keypoints of a pair must be in one common frame (any frame; Objectron evaluates in
its camera frame). IoU is invariant to a common rigid motion.
"""

from __future__ import annotations

import logging

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from catpose.geometry.box import EDGES, FACES, NUM_KEYPOINTS, UNIT_KEYPOINTS, fit_box_parameters
from catpose.geometry.se3 import rigid_transform

logger = logging.getLogger(__name__)

#: Objectron's plane thickness: |signed distance| ≤ EPS counts as "on the plane".
EPS = 1e-6
#: Below this |distance| a vertex is treated as exactly on a plane by the batched path; between
#: this and EPS the pair is recomputed with the reference (official ε semantics).
_EXACT_ON = 1e-9
#: Intersections smaller than this fraction of V_A + V_B are flat (touching boxes) → 0.
_FLAT_REL = 1e-12
#: A fitted rotation with |det| below this is singular (a degenerate box) → IoU 0.
_SINGULAR_DET = 1e-12
_DEFAULT_CHUNK = 512

_FACE_INDEX = np.array(list(FACES.values()))  # (6, 4) corner indices, Objectron face order
_EDGE_INDEX = np.asarray(EDGES).reshape(3, 4, 2)
_FRONT, _ON, _BEHIND = 1, 0, -1


def check_keypoints(x, name: str) -> np.ndarray:
    """``x`` as (9, 3) float64 box keypoints, or a ValueError naming ``name`` and the shape."""
    arr = np.asarray(x, dtype=np.float64)
    if arr.shape != (NUM_KEYPOINTS, 3):
        raise ValueError(f"{name}: expected box keypoints of shape (9, 3), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: keypoints contain non-finite values")
    return arr


def check_batch(x, name: str) -> np.ndarray:
    """``x`` as (N, 9, 3) float64 box keypoints, or a ValueError naming ``name`` and the shape."""
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim != 3 or arr.shape[1:] != (NUM_KEYPOINTS, 3):
        raise ValueError(f"{name}: expected box keypoints of shape (N, 9, 3), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: keypoints contain non-finite values")
    return arr


def keypoint_volume(keypoints: np.ndarray) -> np.ndarray:
    """Objectron's box volume ``|det(v2 − v1, v3 − v1, v5 − v1)|`` of keypoints (..., 9, 3).

    Example:
        >>> float(keypoint_volume(UNIT_KEYPOINTS * [1.0, 2.0, 3.0]))
        6.0
    """
    kp = np.asarray(keypoints, dtype=np.float64)
    if kp.shape[-2:] != (NUM_KEYPOINTS, 3):
        raise ValueError(f"keypoints: expected shape (..., 9, 3), got {kp.shape}")
    m = np.stack([kp[..., 2, :] - kp[..., 1, :], kp[..., 3, :] - kp[..., 1, :],
                  kp[..., 5, :] - kp[..., 1, :]], axis=-2)  # fmt: skip
    return np.abs(np.linalg.det(m))


# ----------------------------------------------------------------------------------------------
# Reference: one pair at a time, Python loops + Qhull.
# ----------------------------------------------------------------------------------------------


def _classify(value: float, plane: float, normal: float) -> int:
    d = normal * (value - plane)
    if d > EPS:
        return _FRONT
    if d < -EPS:
        return _BEHIND
    return _ON


def _clip_polygon(poly: list[np.ndarray], plane: float, normal: float, axis: int) -> list:
    """Sutherland–Hodgman clip of a 3D polygon against ``normal · (x[axis] − plane) ≥ −EPS``.

    Vertices within EPS of the plane are kept unmoved; a polygon lying entirely on the plane is
    returned unchanged; a polygon of ≤ 1 vertex clips to nothing (Objectron's rules).
    """
    if len(poly) <= 1:
        return []
    out: list[np.ndarray] = []
    all_on = True
    for i, cur in enumerate(poly):
        prev = poly[i - 1]
        c_prev = _classify(prev[axis], plane, normal)
        c_cur = _classify(cur[axis], plane, normal)
        if c_cur != _ON:
            all_on = False
        if c_cur == _ON:
            if c_prev != _ON:
                out.append(cur)
            continue
        if c_prev == -c_cur:  # strictly crossing edge
            alpha = (cur[axis] - plane) / (cur[axis] - prev[axis])
            out.append(alpha * prev + (1.0 - alpha) * cur)
        elif c_prev == _ON and not (out and np.array_equal(out[-1], prev)):
            out.append(prev)
        if c_cur == _FRONT:
            out.append(cur)
    return poly if all_on else out


def _box_vertices(rotation: np.ndarray, translation: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """(9, 3) keypoints ``rotation · (scale ⊙ unit) + translation``."""
    return (UNIT_KEYPOINTS * scale) @ rotation.T + translation


def _collect_pass(src: np.ndarray, tmpl: np.ndarray, points: list[np.ndarray]) -> None:
    """Append the points of ``tmpl ∩ src`` found from ``tmpl``'s faces and corners (world frame)."""
    R_s, t_s, s_s = fit_box_parameters(src)
    R_t, t_t, s_t = fit_box_parameters(tmpl)
    if min(abs(np.linalg.det(R_s)), abs(np.linalg.det(R_t))) < _SINGULAR_DET:
        raise np.linalg.LinAlgError("singular fitted box rotation")
    inv = np.linalg.inv(rigid_transform(R_s, t_s))
    iR, it = inv[:3, :3], inv[:3, 3]
    src_local = _box_vertices(iR @ R_s, it + iR @ t_s, s_s)  # axis-aligned at the origin
    tmpl_local = _box_vertices(iR @ R_t, it + iR @ t_t, s_t)
    lo, hi = src_local[1], src_local[8]
    for face in _FACE_INDEX:
        poly = [tmpl_local[i] for i in face]
        for axis in range(3):
            poly = _clip_polygon(poly, lo[axis], 1.0, axis)
            poly = _clip_polygon(poly, hi[axis], -1.0, axis)
        points.extend(R_s @ p + t_s for p in poly)
    # Template keypoints inside the (refitted) axis-aligned source box, inclusive.
    R_l, t_l, s_l = fit_box_parameters(src_local)
    inv_l = np.linalg.inv(rigid_transform(R_l, t_l))
    for v in tmpl_local:
        local = inv_l[:3, :3] @ v + inv_l[:3, 3]
        if np.all(np.abs(local) <= s_l / 2.0):
            points.append(R_s @ v + t_s)


def iou3d_reference(box_a: np.ndarray, box_b: np.ndarray) -> float:
    """Exact 3D IoU of two boxes, per pair, with Python loops and Qhull (the test oracle).

    Args:
        box_a, box_b: (9, 3) keypoints (Objectron order) in one common frame.

    Returns:
        IoU in [0, 1]; 0 for disjoint or touching boxes and for degenerate (singular) boxes.

    Example:
        >>> a = UNIT_KEYPOINTS * 2.0
        >>> round(iou3d_reference(a, a + [1.0, 0.0, 0.0]), 12)
        0.333333333333
    """
    a = check_keypoints(box_a, "box_a")
    b = check_keypoints(box_b, "box_b")
    points: list[np.ndarray] = []
    try:
        _collect_pass(a, b, points)
        _collect_pass(b, a, points)
    except np.linalg.LinAlgError:
        logger.debug("iou3d_reference: singular fitted box transform, IoU = 0")
        return 0.0
    if len(points) < 4:
        return 0.0
    try:
        inter = ConvexHull(np.asarray(points)).volume
    except QhullError:  # flat intersection: the boxes only touch
        return 0.0
    va, vb = float(keypoint_volume(a)), float(keypoint_volume(b))
    inter = min(inter, va, vb)  # the EPS-thick planes can overshoot by ~EPS for near-equal boxes
    union = va + vb - inter
    return float(inter / union) if union > 0 else 0.0


# ----------------------------------------------------------------------------------------------
# Batched, vectorised path.
# ----------------------------------------------------------------------------------------------


def fit_box_parameters_batch(keypoints: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vectorised :func:`fit_box_parameters`: keypoints (N, 9, 3) → R (N,3,3), t (N,3), scale (N,3).

    The least-squares system ``[unit ⊙ scale | 1] X = keypoints`` has orthogonal columns, so its
    solution is closed-form: ``t`` = mean of the 9 keypoints and
    ``R[:, a] = Σ_i unit_ia · kp_i / (2 · scale_a)`` (identical to lstsq up to rounding).
    A zero scale component gives a zero column of R (lstsq's minimum-norm answer).

    Example:
        >>> R, t, s = fit_box_parameters_batch(UNIT_KEYPOINTS[None] * [1.0, 2.0, 3.0])
        >>> np.allclose(s, [[1, 2, 3]]) and np.allclose(R, np.eye(3))
        True
    """
    kp = check_batch(keypoints, "keypoints")
    lengths = np.linalg.norm(kp[:, _EDGE_INDEX[..., 0]] - kp[:, _EDGE_INDEX[..., 1]], axis=-1)
    scale = lengths.mean(axis=-1)  # (N, 3)
    translation = kp.mean(axis=1)
    moments = np.einsum("ia,nij->nja", UNIT_KEYPOINTS, kp)  # (N, 3 rows j, 3 columns a)
    safe = np.where(scale > 0, scale, 1.0)
    rotation = np.where(scale[:, None, :] > 0, moments / (2.0 * safe[:, None, :]), 0.0)
    return rotation, translation, scale


def _unit_face_orientation() -> float:
    """Sign of the fan volume of the unit box with FACES' vertex order (+1 outward, −1 inward)."""
    faces = UNIT_KEYPOINTS[_FACE_INDEX]  # (6, 4, 3)
    cross = np.cross(faces, np.roll(faces, -1, axis=1)).sum(axis=1)
    return float(np.sign(np.einsum("fj,fj->", faces[:, 0], cross)))


_FACE_SIGN = _unit_face_orientation()


def _lerp(prev: np.ndarray, cur: np.ndarray, plane: np.ndarray, axis: int) -> np.ndarray:
    """Objectron's edge/plane intersection ``α·prev + (1−α)·cur``, ``α = (cur_a − plane)/(cur_a − prev_a)``."""
    alpha = ((cur[:, axis] - plane) / (cur[:, axis] - prev[:, axis]))[:, None]
    return alpha * prev + (1.0 - alpha) * cur


def _clip_step(poly, count, plane, axis, normal):
    """One Sutherland–Hodgman step for M convex polygons at once.

    A convex polygon meets a half-space in one cyclic run of kept vertices (in front of or on
    the plane); the clipped polygon is [entry intersection] + run + [exit intersection], where an
    intersection exists iff the run's end vertex is strictly in front (Objectron's ε rules), so
    a step adds at most one vertex.

    Args:
        poly: (M, W, 3) vertices; slots at or past a polygon's ``count`` are ignored.
        count: (M,) number of real vertices (≥ 1).
        plane: (M,) plane coordinate on ``axis``; ``normal`` is +1 (keep ≥) or −1 (keep ≤).

    Returns:
        poly (M, W + 1, 3), count (M,), and a (M,) flag: some |d| in (_EXACT_ON, EPS] or more
        than one kept run (not convex) — the reference must redo that pair.
    """
    m, width = poly.shape[:2]
    rows = np.arange(m)
    slots = np.arange(width)[None, :]
    valid = slots < count[:, None]
    d = poly[:, :, axis] - plane[:, None]
    if normal < 0:
        d = -d
    front = (d > EPS) & valid
    behind = (d < -EPS) & valid
    ad = np.abs(d)
    ones = np.ones(width, dtype=np.uint8)
    flag = ((ad <= EPS) & (ad > _EXACT_ON) & valid).view(np.uint8) @ ones > 0
    kept = valid & ~behind
    run = (kept.view(np.uint8) @ ones).astype(np.intp)
    prev_behind = np.empty_like(behind)
    prev_behind[:, 1:] = behind[:, :-1]
    prev_behind[:, 0] = behind[rows, count - 1]
    starts = kept & prev_behind
    n_runs = starts.view(np.uint8) @ ones
    flag |= n_runs > 1
    cut = n_runs > 0
    start = np.where(cut, np.argmax(starts, axis=1), 0)
    end = start + run - 1
    end = np.where(end >= count, end - count, end)
    has_in = front[rows, start] & cut
    has_out = front[rows, end] & cut
    new_count = np.where(cut, run + has_in + has_out, np.where(run > 0, count, 0))
    # Output slot j takes run vertex j − has_in (cyclic from ``start``); slots past the new
    # count get any in-range index (they are padded later).
    src = start[:, None] + np.maximum(np.arange(width + 1)[None, :] - has_in[:, None], 0)
    src = np.where(src >= count[:, None], src - count[:, None], src)
    src = np.minimum(src, width - 1)
    out = poly.reshape(-1, 3)[(rows * width)[:, None] + src]
    r_in = np.nonzero(has_in)[0]
    if len(r_in):
        s_in = start[r_in]
        prev = poly[r_in, np.where(s_in == 0, count[r_in], s_in) - 1]
        out[r_in, 0] = _lerp(prev, poly[r_in, s_in], plane[r_in], axis)
    r_out = np.nonzero(has_out)[0]
    if len(r_out):
        e_out = end[r_out] + 1
        nxt = poly[r_out, np.where(e_out == count[r_out], 0, e_out)]
        at = has_in[r_out] + run[r_out]
        out[r_out, at] = _lerp(poly[r_out, end[r_out]], nxt, plane[r_out], axis)
    return out, new_count, flag


def _clip_polygons(poly, planes, needs):
    """Clip M convex quads (M, 4, 3) by their 6 slab planes (M, 6) in Objectron's order.

    ``needs`` (M, 6) says which planes can cut a quad at all (some vertex not strictly in front);
    the others leave it unchanged and are skipped.

    Returns (M, 10, 3) polygons padded with their first vertex, and a (M,) flag for rows that
    need the reference (see :func:`_clip_step`).
    """
    m = len(poly)
    out = np.zeros((m, 10, 3))
    out[:, :4] = poly
    count = np.full(m, 4)
    flag = np.zeros(m, dtype=bool)
    for step in range(6):
        rows = np.nonzero(needs[:, step] & (count > 0))[0]
        if len(rows) == 0:
            continue
        width = int(count[rows].max())
        axis, normal = _PLANE_AXES[step], _PLANE_NORMALS[step]
        p, c, f = _clip_step(out[rows, :width], count[rows], planes[rows, step], axis, normal)
        out[rows, : width + 1], count[rows] = p, c
        flag[rows] |= f
    pad = np.arange(10)[None, :, None] >= count[:, None, None]
    return np.where(pad, out[:, :1], out), flag


_PLANE_AXES = (0, 0, 1, 1, 2, 2)  # Objectron's clipping order: x min, x max, y min, ...
_PLANE_NORMALS = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])


def _flux_x(pts: np.ndarray, plane_x: np.ndarray) -> np.ndarray:
    """Flux of ``F = (x − plane_x) e_x`` through polygons (M, K, 3) (padded), by fan triangles.

    For triangle (p0, pk, pk+1) the flux of a linear field is its vector area's x component
    times F at the centroid; the sum is exact for any planar polygon.
    """
    q = pts - pts[:, :1]
    y, z = q[:, :-1, 1], q[:, :-1, 2]
    yn, zn = q[:, 1:, 1], q[:, 1:, 2]
    area_x = 0.5 * (y * zn - z * yn)  # (M, K − 1) fan triangles (p0, pk, pk+1)
    x = pts[..., 0]
    centroid_x = (x[:, :1] + x[:, :-1] + x[:, 1:]) / 3.0
    return np.einsum("mk,mk->m", area_x, centroid_x - plane_x[:, None])


def _area_x(pts: np.ndarray) -> np.ndarray:
    """|x component of the vector area| of polygons (M, K, 3) (padded): the area if x = const."""
    q = pts - pts[:, :1]
    y, z = q[:, :-1, 1], q[:, :-1, 2]
    yn, zn = q[:, 1:, 1], q[:, 1:, 2]
    return np.abs(0.5 * (y * zn - z * yn).sum(axis=1))


def _in_frame(R_src, t_src, s_src, R_tmpl, t_tmpl):
    """Objectron's change of frame: the source box's slab planes and the template's linear map
    and centre, both in the source's frame (the inverse of the source's fitted ``[R | t]``).

    Returns planes (n, 6) [x lo, x hi, y lo, y hi, z lo, z hi], M (n, 3, 3), centre (n, 3).
    """
    iR = np.linalg.inv(R_src)
    it = -np.einsum("pij,pj->pi", iR, t_src)
    M_s = iR @ R_src
    tt_s = it + np.einsum("pij,pj->pi", iR, t_src)
    lo = np.einsum("pij,pj->pi", M_s, -0.5 * s_src) + tt_s  # source corner 1 (−,−,−)
    hi = np.einsum("pij,pj->pi", M_s, 0.5 * s_src) + tt_s  # source corner 8 (+,+,+)
    planes = np.stack([lo[:, 0], hi[:, 0], lo[:, 1], hi[:, 1], lo[:, 2], hi[:, 2]], axis=1)
    return planes, iR @ R_tmpl, it + np.einsum("pij,pj->pi", iR, t_tmpl)


def _transform(corners: np.ndarray, M: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Unit-box points scaled (n, k, 3) → ``M · p + centre`` (n, k, 3)."""
    return corners @ M.transpose(0, 2, 1) + centre[:, None, :]


def _classify_quads(poly: np.ndarray, planes: np.ndarray):
    """Signed distances of quads (M, 4, 3) to their 6 planes, reduced over the 4 vertices.

    Returns d_min, d_max (M, 6) (positive = inside the slab).
    """
    d = _PLANE_NORMALS * (poly[:, :, _PLANE_AXES] - planes[:, None, :])  # (M, 4, 6)
    d_min = np.minimum(np.minimum(d[:, 0], d[:, 1]), np.minimum(d[:, 2], d[:, 3]))
    d_max = np.maximum(np.maximum(d[:, 0], d[:, 1]), np.maximum(d[:, 2], d[:, 3]))
    return d_min, d_max


_MINUS_X_FACE = np.array(FACES["-x"])


def _sum_by(index: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """(n,) float sums of ``values`` grouped by ``index``."""
    return np.bincount(index, weights=values, minlength=n).astype(np.float64, copy=False)


def _chunk_iou(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """IoU of pairs (n, 9, 3) × (n, 9, 3) and a mask of pairs the reference must redo.

    The intersection volume comes from the divergence theorem with ``F = (x − hi_x) e_x`` in
    A's frame (div F = 1): its flux through A's +y, −y, +z, −z faces (n_x = 0) and +x face
    (F = 0 there) vanishes, so ``I = Σ_{B's faces clipped to A} flux + (hi_x − lo_x) ·
    area(A's −x face clipped to B)`` — 7 clipped faces per pair, not 12.
    """
    n = len(a)
    vol = keypoint_volume(np.concatenate([a, b]))
    R, t, s = fit_box_parameters_batch(np.concatenate([a, b]))
    det = np.linalg.det(R)
    bad = np.abs(det) < _SINGULAR_DET
    R = np.where(bad[:, None, None], np.eye(3), R)
    det = np.where(bad, 1.0, det)
    (R_a, R_b), (t_a, t_b), (s_a, s_b) = (R[:n], R[n:]), (t[:n], t[n:]), (s[:n], s[n:])

    # Pass 1: B's 6 faces clipped to A, in A's frame. Pass 2: A's −x face clipped to B.
    planes_a, M_ba, c_ba = _in_frame(R_a, t_a, s_a, R_b, t_b)
    planes_b, M_ab, c_ab = _in_frame(R_b, t_b, s_b, R_a, t_a)
    faces_b = _transform(UNIT_KEYPOINTS[None, _FACE_INDEX.ravel()] * s_b[:, None], M_ba, c_ba)
    poly1 = faces_b.reshape(6 * n, 4, 3)
    planes1 = np.repeat(planes_a, 6, axis=0)
    corners_a = _transform(UNIT_KEYPOINTS[None, 1:] * s_a[:, None], M_ab, c_ab)  # (n, 8, 3)
    poly2 = corners_a[:, _MINUS_X_FACE - 1]  # (n, 4, 3)

    d_min1, d_max1 = _classify_quads(poly1, planes_a.repeat(6, axis=0))
    keep1 = ~(d_max1 < -EPS).any(axis=1)
    d_min2, d_max2 = _classify_quads(poly2, planes_b)
    # A's −x face lying on a B face plane with the same outward side duplicates B's clipped
    # face there (which pass 1 counts): drop it.
    on2 = np.maximum(d_max2, -d_min2)
    same_side = _PLANE_NORMALS * (c_ab[:, _PLANE_AXES] - planes_b) > 0
    coplanar = (on2 <= EPS) & same_side
    keep2 = ~((d_max2 < -EPS).any(axis=1) | coplanar.any(axis=1))
    # Near-plane (not on-plane) vertices: the ε rule makes Objectron's point set inexact there.
    d_corner = _PLANE_NORMALS * (corners_a[:, :, _PLANE_AXES] - planes_b[:, None, :])
    near = np.abs(d_corner)
    need_ref = ((near <= EPS) & (near > _EXACT_ON)).any(axis=(1, 2))
    need_ref |= (coplanar & (on2 > _EXACT_ON)).any(axis=1)

    needs1, needs2 = d_min1 <= EPS, d_min2 <= EPS
    cut1 = np.nonzero(keep1 & needs1.any(axis=1))[0]
    full1 = np.nonzero(keep1 & ~needs1.any(axis=1))[0]
    cut2 = np.nonzero(keep2 & needs2.any(axis=1))[0]
    full2 = np.nonzero(keep2 & ~needs2.any(axis=1))[0]
    clipped, flag = _clip_polygons(
        np.concatenate([poly1[cut1], poly2[cut2]]),
        np.concatenate([planes1[cut1], planes_b[cut2]]),
        np.concatenate([needs1[cut1], needs2[cut2]]),
    )
    pair1 = cut1 // 6
    need_ref |= _sum_by(pair1, flag[: len(cut1)], n) > 0
    need_ref[cut2[flag[len(cut1) :]]] = True

    # Volume in A's frame; B's faces are outward iff (unit face order) · det(M_ba) > 0.
    sign = _FACE_SIGN * np.sign(det[:n] * det[n:])
    hi_x, width_x = planes_a[:, 1], planes_a[:, 1] - planes_a[:, 0]
    flux = _sum_by(full1 // 6, _flux_x(poly1[full1], hi_x[full1 // 6]), n)
    flux += _sum_by(pair1, _flux_x(clipped[: len(cut1)], hi_x[pair1]), n)
    face2 = np.zeros((n, 10, 3))
    face2[full2, :4] = poly2[full2]
    face2[full2, 4:] = poly2[full2, :1]
    face2[cut2] = clipped[len(cut1) :]
    area2 = _area_x(_transform(face2 - c_ab[:, None], M_ba, np.zeros((n, 3))))
    inter = np.abs(det[:n]) * (sign * flux + width_x * area2)
    vol_a, vol_b = vol[:n], vol[n:]
    inter = np.where(inter <= _FLAT_REL * (vol_a + vol_b), 0.0, inter)
    inter = np.minimum(inter, np.minimum(vol_a, vol_b))  # EPS-thick planes overshoot near-equal boxes
    union = vol_a + vol_b - inter
    iou = np.where(union > 0, inter / np.where(union > 0, union, 1.0), 0.0)
    singular = bad[:n] | bad[n:]
    iou = np.where(singular, 0.0, iou)
    return iou, need_ref & ~singular


def iou3d_batch(
    boxes_a: np.ndarray, boxes_b: np.ndarray, chunk_size: int = _DEFAULT_CHUNK
) -> np.ndarray:
    """Exact 3D IoU of N box pairs, vectorised over the batch.

    Args:
        boxes_a, boxes_b: (N, 9, 3) keypoints (Objectron order); pair i is in one common frame.
        chunk_size: pairs processed per vectorised chunk (memory/speed trade-off only).

    Returns:
        (N,) IoU in [0, 1], equal to :func:`iou3d_reference` pair by pair up to rounding.

    Example:
        >>> a = UNIT_KEYPOINTS[None] * 2.0
        >>> np.round(iou3d_batch(a, a + [1.0, 0.0, 0.0]), 12).tolist()
        [0.333333333333]
    """
    a = check_batch(boxes_a, "boxes_a")
    b = check_batch(boxes_b, "boxes_b")
    if a.shape != b.shape:
        raise ValueError(f"boxes_a and boxes_b: expected equal shapes, got {a.shape} and {b.shape}")
    if chunk_size < 1:
        raise ValueError(f"chunk_size: expected a positive integer, got {chunk_size}")
    out = np.empty(len(a))
    for start in range(0, len(a), chunk_size):
        sl = slice(start, start + chunk_size)
        iou, redo = _chunk_iou(a[sl], b[sl])
        for i in np.nonzero(redo)[0]:
            iou[i] = iou3d_reference(a[sl][i], b[sl][i])
        out[sl] = iou
    return out


def iou3d(box_a: np.ndarray, box_b: np.ndarray) -> float:
    """Exact 3D IoU of two boxes (Objectron's definition; see the module docstring).

    Args:
        box_a, box_b: (9, 3) keypoints (Objectron order) in one common frame.

    Returns:
        IoU in [0, 1].

    Example:
        >>> a = UNIT_KEYPOINTS * 2.0
        >>> round(iou3d(a, a), 12)
        1.0
    """
    a = check_keypoints(box_a, "box_a")
    b = check_keypoints(box_b, "box_b")
    return float(iou3d_batch(a[None], b[None])[0])
