"""Turn one detection into 2D–3D correspondences: the five keypoint strategies of the ablation.

All points are in output-map pixels (the same frame as :class:`~catpose.inference.decode.Detections`).
Corner ids are 1..8 (index into the 9 Objectron keypoints).

Strategies (``DecodeConfig.strategy``):

- ``"displacement"``: the 8 displacement keypoints (integer centre + ``hps``).
- ``"heatmap"``: per corner, the corner-heatmap peak matched to the detection (see
  :func:`match_heatmap_keypoints`); the displacement keypoint where no peak matches.
- ``"disp_heatmap"`` (default, the paper's best): both sets as up to 16 correspondences: the 8
  displacement keypoints plus every matched heatmap keypoint.
- ``"distance"`` (distance-based fusion): one keypoint per corner,
  ``p = (1 − a)·p_disp + a·p_hm`` with ``a = s_hm · exp(−d² / (2 (σ·S)²))``, where ``d`` is the
  distance between the two keypoints, ``s_hm`` the heatmap score, ``S = max(box w, h)`` and
  ``σ = distance_sigma``: a confident heatmap keypoint close to the displacement keypoint pulls it
  towards itself; a far or weak one is ignored.
- ``"sampling"``: all 16 candidates with a weight each (displacement 0.5, heatmap its score);
  the pose solver then samples corner hypotheses (one candidate per corner, drawn with probability
  proportional to its weight), solves PnP per hypothesis, keeps the one with the most inliers
  among all candidates and refines it on its inliers (RANSAC-style; see
  :func:`catpose.inference.pose.solve_pose_sampling`).

The heatmap strategies need the ``hm_hp`` head; asking for them without it raises.

With ``DecodeConfig.box_fit`` the displacement keypoints are first placed against the
detection's 2D box (:func:`fit_to_box`), before heatmap peaks are matched to them.

Every strategy's points can then be spread about the detection's centre by a per-class factor
(``DecodeConfig.corner_spread``, :func:`spread_points`): the decoded corners of a trained model are
pulled toward the centre (docs/results.md, "Where the AP goes"), which the ground-plane scale turns
into boxes placed too far.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from catpose.config import DecodeConfig
from catpose.heads import NUM_CORNERS
from catpose.inference.decode import CornerPeaks, Detections
from catpose.structures import class_category

CORNER_IDS = np.arange(1, NUM_CORNERS + 1)

#: Weight of a displacement candidate in the ``sampling`` strategy.
DISPLACEMENT_WEIGHT = 0.5
#: :func:`fit_to_box` treats a side of the keypoints' 2D box as at least this long (output px).
MIN_EXTENT_PX = 0.5


@dataclass(frozen=True, eq=False)
class Correspondences:
    """2D keypoints of one detection, each tied to a box keypoint.

    Attributes:
        points_2d: (M, 2) keypoints, output px.
        corner_ids: (M,) box keypoint index in 1..8 of each point.
        weights: (M,) confidence of each point (used by the ``sampling`` solver).
        keypoints_2d: (8, 2) one keypoint per corner (best single estimate), output px.
        strategy: the strategy that produced them.
    """

    points_2d: np.ndarray
    corner_ids: np.ndarray
    weights: np.ndarray
    keypoints_2d: np.ndarray
    strategy: str

    def __post_init__(self) -> None:
        m = self.points_2d.shape[0]
        if self.points_2d.shape != (m, 2) or self.corner_ids.shape != (m,) or self.weights.shape != (m,):
            raise ValueError(
                f"Correspondences: inconsistent shapes {self.points_2d.shape}, "
                f"{self.corner_ids.shape}, {self.weights.shape}"
            )

    def mapped(self, fn) -> Correspondences:
        """The same correspondences with every (…, 2) point array passed through ``fn``."""
        return Correspondences(
            fn(self.points_2d), self.corner_ids, self.weights, fn(self.keypoints_2d), self.strategy
        )


@dataclass(frozen=True, eq=False)
class HeatmapMatch:
    """Heatmap keypoints matched to one detection.

    Attributes:
        points: (8, 2) matched peak per corner (NaN where none matched), output px.
        scores: (8,) its heatmap score (0 where none matched).
        found: (8,) whether a peak matched.
    """

    points: np.ndarray
    scores: np.ndarray
    found: np.ndarray


def match_heatmap_keypoints(
    keypoints_disp: np.ndarray, box: np.ndarray, peaks: CornerPeaks, cfg: DecodeConfig
) -> HeatmapMatch:
    """For each corner, the nearest valid heatmap peak to the displacement keypoint.

    A peak is a candidate for corner j if its score is above ``hp_threshold``, it lies inside the
    detection's 2D box enlarged by ``box_margin`` of its size on each side, and it is within
    ``max_hp_distance · max(box w, h)`` of the displacement keypoint j.

    Args:
        keypoints_disp: (8, 2) displacement keypoints.
        box: (4,) [x0, y0, x1, y1] 2D box of the detection.
        peaks: the image's corner-heatmap peaks.
        cfg: thresholds.
    """
    x0, y0, x1, y1 = box
    bw, bh = x1 - x0, y1 - y0
    size = max(bw, bh, 1e-6)
    mx, my = cfg.box_margin * bw, cfg.box_margin * bh
    pts = peaks.points  # (8, P, 2)
    inside = (
        (pts[..., 0] >= x0 - mx) & (pts[..., 0] <= x1 + mx) & (pts[..., 1] >= y0 - my) & (pts[..., 1] <= y1 + my)
    )
    dist = np.linalg.norm(pts - keypoints_disp[:, None, :], axis=-1)  # (8, P)
    ok = peaks.valid & inside & (dist <= cfg.max_hp_distance * size)
    dist = np.where(ok, dist, np.inf)
    best = np.argmin(dist, axis=1)
    found = np.isfinite(dist[np.arange(NUM_CORNERS), best])
    points = np.where(found[:, None], pts[np.arange(NUM_CORNERS), best], np.nan)
    scores = np.where(found, peaks.scores[np.arange(NUM_CORNERS), best], 0.0)
    return HeatmapMatch(points=points, scores=scores, found=found)


def corner_spread_factor(cfg: DecodeConfig, cls: str) -> float:
    """The corner-spread factor of model class ``cls``: its own, else its category's, else 1."""
    table = cfg.corner_spread
    return float(table.get(cls, table.get(class_category(cls), 1.0)))


def spread_points(points: np.ndarray, centre: np.ndarray, factor: float) -> np.ndarray:
    """(…, 2) points moved to ``centre + factor · (points − centre)`` (any pixel frame)."""
    points = np.asarray(points, dtype=np.float64)
    if factor == 1.0:
        return points
    centre = np.asarray(centre, dtype=np.float64)
    return centre + factor * (points - centre)


def select_keypoints(dets: Detections, index: int, cfg: DecodeConfig, spread: float = 1.0) -> Correspondences:
    """The correspondences of detection ``index`` under ``cfg.strategy`` (output px).

    ``spread`` scales every point's offset from the detection's sub-pixel centre
    (:func:`spread_points`; heatmap peaks are matched before, on the unscaled keypoints).
    """
    corr = _select(dets, index, cfg)
    if spread == 1.0:
        return corr
    centre = dets.centers[index]
    return corr.mapped(lambda p: spread_points(p, centre, spread))


def fit_to_box(points: np.ndarray, centre: np.ndarray, size: np.ndarray, mode: str) -> np.ndarray:
    """(8, 2) keypoints placed against a 2D box (``DecodeConfig.box_fit``), any pixel frame.

    The points' own 2D box (midpoint ``m``, extent ``e``, each side at least
    :data:`MIN_EXTENT_PX`) is moved onto ``centre`` (2,) and scaled to ``size`` (2,) = (w, h):
    ``mode="axes"``: ``p' = centre + (p − m) · size / e`` per axis (the points' box becomes the
    given one); ``"scale"``: one factor ``(w + h) / (e_x + e_y)`` for both axes (the
    arrangement's aspect kept); ``"none"``: the points unchanged.
    """
    points = np.asarray(points, dtype=np.float64)
    if mode == "none":
        return points
    if mode not in ("scale", "axes"):
        raise ValueError(f"fit_to_box: mode must be 'none', 'scale' or 'axes', got {mode!r}")
    lo, hi = points.min(axis=0), points.max(axis=0)
    mid, extent = (lo + hi) / 2.0, np.maximum(hi - lo, MIN_EXTENT_PX)
    size = np.maximum(np.asarray(size, dtype=np.float64), 0.0)
    factor = size / extent if mode == "axes" else np.full(2, size.sum() / extent.sum())
    return np.asarray(centre, dtype=np.float64) + (points - mid) * factor


def _select(dets: Detections, index: int, cfg: DecodeConfig) -> Correspondences:
    disp = fit_to_box(dets.keypoints_disp[index], dets.centers[index], dets.sizes[index], cfg.box_fit)
    strategy = cfg.strategy
    if strategy == "displacement":
        return Correspondences(disp.copy(), CORNER_IDS.copy(), np.ones(NUM_CORNERS), disp.copy(), strategy)
    if dets.corner_peaks is None:
        raise ValueError(
            f"keypoint strategy {strategy!r} needs the corner heatmap head 'hm_hp', which this model "
            f"does not have; use strategy='displacement'"
        )
    match = match_heatmap_keypoints(disp, dets.boxes[index], dets.corner_peaks, cfg)
    found = match.found
    if strategy == "heatmap":
        kps = np.where(found[:, None], match.points, disp)
        weights = np.where(found, match.scores, DISPLACEMENT_WEIGHT)
        return Correspondences(kps, CORNER_IDS.copy(), weights, kps.copy(), strategy)
    if strategy == "distance":
        size = max(float(dets.sizes[index].max()), 1e-6)
        sigma = max(cfg.distance_sigma * size, 1e-6)
        d = np.linalg.norm(np.where(found[:, None], match.points, disp) - disp, axis=1)
        a = np.where(found, match.scores * np.exp(-(d**2) / (2 * sigma**2)), 0.0)
        kps = (1.0 - a)[:, None] * disp + a[:, None] * np.where(found[:, None], match.points, disp)
        return Correspondences(kps, CORNER_IDS.copy(), np.ones(NUM_CORNERS), kps.copy(), strategy)
    if strategy in ("disp_heatmap", "sampling"):
        pts = np.concatenate([disp, match.points[found]], axis=0)
        ids = np.concatenate([CORNER_IDS, CORNER_IDS[found]])
        weights = np.concatenate([np.full(NUM_CORNERS, DISPLACEMENT_WEIGHT), match.scores[found]])
        best = np.where(found[:, None], (disp + np.nan_to_num(match.points)) / 2.0, disp)
        return Correspondences(pts, ids, weights, best, strategy)
    raise ValueError(f"unknown keypoint strategy {strategy!r}")
