"""Which ground-truth instances count, and which instance each prediction is matched to.

Rules of the official Objectron evaluation (``objectron/dataset/eval.py``):

- An instance **counts** (towards #instances) if its visibility is ``> 0.1``, its projected
  centre (keypoint 0, normalised coordinates) lies strictly inside the image (``0 < x < 1`` and
  ``0 < y < 1``) and its 3D centre is in front of the camera (z < 0, Objectron frame).
  An image is evaluated iff at least one instance counts ("no negative examples").
- Each prediction is matched to the instance (among **all** the image's instances of its
  category, counted or not) whose 8 projected corners are nearest in Frobenius norm
  (normalised coordinates). There is no one-to-one constraint: two predictions may match the
  same instance. If that nearest instance has visibility ``< 0.1`` the prediction is
  unmatched. (Note ``< 0.1`` here but ``> 0.1`` for counting: an instance of visibility exactly
  0.1 can be matched although it does not count — as in the official code.)
"""

from __future__ import annotations

import numpy as np

#: Official visibility threshold.
VISIBILITY_THRESHOLD = 0.1


def counted_instances(
    centers_2d_norm: np.ndarray,
    centers_3d_gl: np.ndarray,
    visibility: np.ndarray,
    visibility_threshold: float = VISIBILITY_THRESHOLD,
) -> np.ndarray:
    """Which instances count towards #instances.

    Args:
        centers_2d_norm: (G, 2) projected centres in normalised image coordinates.
        centers_3d_gl: (G, 3) 3D centres in the Objectron camera frame.
        visibility: (G,) visibility fractions.

    Returns:
        (G,) bool.
    """
    c = np.asarray(centers_2d_norm, dtype=np.float64).reshape(-1, 2)
    z = np.asarray(centers_3d_gl, dtype=np.float64).reshape(-1, 3)[:, 2]
    v = np.asarray(visibility, dtype=np.float64).reshape(-1)
    inside = np.all((c > 0.0) & (c < 1.0), axis=1)
    return (v > visibility_threshold) & inside & (z < 0.0)


def corner_distances(pred_2d_norm: np.ndarray, gt_2d_norm: np.ndarray) -> np.ndarray:
    """(P, G) Frobenius distances between the 8 projected corners of predictions and instances.

    Args:
        pred_2d_norm: (P, 9, 2) predicted keypoints, normalised coordinates.
        gt_2d_norm: (G, 9, 2) ground-truth keypoints, normalised coordinates.
    """
    p = np.asarray(pred_2d_norm, dtype=np.float64)[:, None, 1:, :]
    g = np.asarray(gt_2d_norm, dtype=np.float64)[None, :, 1:, :]
    return np.sqrt(np.sum((p - g) ** 2, axis=(2, 3)))


def match_predictions(
    pred_2d_norm: np.ndarray,
    gt_2d_norm: np.ndarray,
    visibility: np.ndarray,
    visibility_threshold: float = VISIBILITY_THRESHOLD,
) -> np.ndarray:
    """Index of the instance each prediction is matched to, or -1.

    Args:
        pred_2d_norm: (P, 9, 2) predicted keypoints, normalised image coordinates.
        gt_2d_norm: (G, 9, 2) ground-truth keypoints of the image's instances.
        visibility: (G,) visibility of those instances.

    Returns:
        (P,) int: nearest instance (ties: the first), -1 if it has visibility < threshold
        or there are no instances.

    Example:
        >>> gt = np.zeros((2, 9, 2)); gt[1] += 0.5
        >>> match_predictions(gt[[1, 0]] + 0.01, gt, np.array([1.0, 0.05])).tolist()
        [1, -1]
    """
    p = np.asarray(pred_2d_norm, dtype=np.float64).reshape(-1, 9, 2)
    g = np.asarray(gt_2d_norm, dtype=np.float64).reshape(-1, 9, 2)
    v = np.asarray(visibility, dtype=np.float64).reshape(-1)
    if len(g) == 0 or len(p) == 0:
        return np.full(len(p), -1, dtype=np.int64)
    nearest = np.argmin(corner_distances(p, g), axis=1)
    return np.where(v[nearest] < visibility_threshold, -1, nearest).astype(np.int64)
