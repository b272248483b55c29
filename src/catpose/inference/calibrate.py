"""Fit the per-class corner-spread factors of ``DecodeConfig.corner_spread`` on annotated frames.

A trained estimator's decoded corner keypoints lie closer to the detection's centre than the true
corners (docs/results.md, "Where the AP goes": 0.90–0.91 of the true spread, median, on both
validation sets; per category 0.78–1.0). PnP then sees a box that looks smaller, and the
ground-plane scale puts it too far away. The correction is one factor per model class, applied to
every corner keypoint's offset from the detection's centre (:func:`catpose.inference.keypoints.spread_points`).

The factor of a class is the median, over its matched detections, of

    ratio = mean_j |g_j − g_0| / mean_j |p_j − c|

where ``g_0`` and ``g_j`` are the true projected centre and corners, ``c`` the detection's centre
and ``p_j`` its decoded corner keypoints (the best single estimate per corner), all image px. A
detection is matched to the nearest annotated object of its category whose projected centre lies
within ``match_radius`` of the object's 2D extent, counted only if all eight true corners are in
the image (a truncated object's corners are not visible evidence). The median is robust to the
few detections matched to the wrong object. Classes with fewer than ``min_count`` matches keep 1;
a factor is clipped to :data:`catpose.config.SPREAD_RANGE`.

Fit on frames that neither the validation nor the test split holds, so that those judge the
factors: training frames, or better a pool of new instances from the training distribution
that the network never trained on (on its own training frames a network's corners are pulled in
less, so factors fitted there are smaller; docs/results.md).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from catpose.config import SPREAD_RANGE
from catpose.inference.predictor import Predictor, output_to_image
from catpose.structures import class_category


@dataclass(frozen=True)
class SpreadFit:
    """The result of :func:`fit_corner_spread`.

    Attributes:
        factors: model class → fitted factor (only classes with at least ``min_count`` matches).
        counts: model class → number of matched detections.
        medians: model class → median decoded / true spread (the factor's inverse before clipping).
        frames: frames used.
    """

    factors: dict[str, float]
    counts: dict[str, int]
    medians: dict[str, float]
    frames: int

    def table(self) -> str:
        """Markdown table: class, matches, median decoded/true spread, factor."""
        lines = ["| class | matched detections | decoded / true spread (median) | factor |",
                 "|---|---:|---:|---:|"]
        for cls in sorted(self.counts):
            f = self.factors.get(cls)
            med = self.medians.get(cls, float("nan"))
            lines.append(f"| {cls} | {self.counts[cls]} | {med:.4f} | "
                         + (f"{f:.3f}" if f is not None else "1 (too few)") + " |")
        return "\n".join(lines)


def spread_ratio(points: np.ndarray, centre: np.ndarray, truth: np.ndarray, truth_centre: np.ndarray) -> float:
    """True over decoded spread: mean |truth − truth_centre| / mean |points − centre|.

    Args:
        points: (8, 2) decoded corners; centre: (2,) the detection's centre.
        truth: (8, 2) true projected corners; truth_centre: (2,) the true projected centre.

    Returns:
        The ratio, or NaN when the decoded corners collapse onto the centre.
    """
    dec = float(np.linalg.norm(np.asarray(points) - np.asarray(centre), axis=1).mean())
    true = float(np.linalg.norm(np.asarray(truth) - np.asarray(truth_centre), axis=1).mean())
    return true / dec if dec > 1e-9 else float("nan")


def match_truth(category: str, centre: np.ndarray, objects, image_size: tuple[int, int],
                match_radius: float = 0.3):
    """The annotated object a detection of ``category`` centred at ``centre`` (image px) measures.

    The nearest object of that category by projected centre, if it lies within ``match_radius``
    of the object's 2D corner extent and all its corners are inside the ``(w, h)`` image; else None.
    """
    w, h = image_size
    best, best_d = None, np.inf
    for o in objects:
        if o.category != category:
            continue
        d = float(np.linalg.norm(o.keypoints_2d[0] - centre))
        if d < best_d:
            best, best_d = o, d
    if best is None:
        return None
    q = best.keypoints_2d[1:]
    inside = bool(((q[:, 0] >= 0) & (q[:, 0] < w) & (q[:, 1] >= 0) & (q[:, 1] < h)).all())
    if not inside or best_d > match_radius * float(np.ptp(q, axis=0).max()):
        return None
    return best


def fit_corner_spread(
    predictor: Predictor,
    samples: Iterable,
    min_count: int = 20,
    match_radius: float = 0.3,
    progress: Callable[[Iterable], Iterable] | None = None,
) -> SpreadFit:
    """Per-class corner-spread factors of ``predictor`` on annotated ``samples`` (see the module).

    The predictor's own ``corner_spread`` is ignored (the fit measures the uncorrected corners);
    its other decode options (threshold, strategy, flip test, zoomed crops) are used as they are.

    Args:
        predictor: the estimator to calibrate.
        samples: :class:`~catpose.data.sample.Sample` objects with annotations.
        min_count: classes with fewer matched detections keep factor 1 (not listed).
        match_radius: see :func:`match_truth`.
        progress: optional wrapper of the sample iterable (e.g. tqdm).
    """
    plain = Predictor(None, predictor.info, decode_cfg=predictor.decode_cfg.replace(corner_spread={}),
                      backend=predictor.backend)
    stride = plain.info.output_stride
    ratios: dict[str, list[float]] = {}
    frames = 0
    for s in progress(samples) if progress is not None else samples:
        frames += 1
        prep = plain.preprocess(s.image, s.camera)
        dets, corrs = plain.decode_outputs(plain.network_outputs(prep.x), prep.affine)
        dets, corrs = plain.zoom_refine(s.image, dets, corrs, prep.affine)
        size = (s.image.shape[1], s.image.shape[0])
        for i, corr in enumerate(corrs):
            cls = plain.info.categories[int(dets.categories[i])]
            centre = output_to_image(dets.centers[i], prep.affine, stride)
            truth = match_truth(class_category(cls), centre, s.objects, size, match_radius)
            if truth is None:
                continue
            r = spread_ratio(corr.keypoints_2d, centre, truth.keypoints_2d[1:], truth.keypoints_2d[0])
            if np.isfinite(r):
                ratios.setdefault(cls, []).append(r)
    counts = {c: len(v) for c, v in ratios.items()}
    medians = {c: float(1.0 / np.median(v)) for c, v in ratios.items()}
    lo, hi = SPREAD_RANGE
    factors = {c: round(float(np.clip(np.median(v), lo, hi)), 4) for c, v in ratios.items() if len(v) >= min_count}
    return SpreadFit(factors=factors, counts=counts, medians=medians, frames=frames)
