"""The Objectron evaluator: ``reset() / process(gt_frame, pred_frame) / evaluate()``.

The same object serves offline evaluation (``catpose eval``) and training-time validation.
Per (frame, category) it applies the official rules (:mod:`catpose.evaluation.matching`),
rescales each matched prediction, computes its errors with :mod:`catpose.geometry`, and
:func:`~catpose.evaluation.results.aggregate` turns them into AP curves (official and ranked,
:mod:`catpose.evaluation.ap`).

Per matched prediction (ground truth ``G``, prediction ``P``, Objectron camera frame):

- **rescale** (before all 3D metrics): ``"plane"`` scales P about the camera so its 4 lowest
  corners lie on the annotated ground plane (:func:`catpose.geometry.plane_scale`);
  ``"none"`` keeps P (already metric); ``"gt_height"`` gives P the height of G (an oracle);
  ``"auto"`` (default) keeps P if its ``scale_source`` says it is metric (anything but
  ``"none"``), else uses ``"plane"`` where the frame has a plane, else ``"none"``.
- **3D IoU** (:func:`catpose.geometry.iou3d_batch`, one call per frame). For symmetric objects
  (as the ground-truth object's ``symmetric`` flag says; where it is absent, its category is
  in ``symmetric``) P is rotated about its own up axis at ``num_angles`` angles and the best IoU kept
  (:func:`catpose.geometry.symmetric_best_rotation`); the viewpoint and ADD errors are then
  those of that best rotation, and the azimuth error is taken modulo ``360/num_angles``.
- **2D error**: mean distance of the 8 corners in normalised image coordinates
  (:func:`catpose.geometry.projection_error_2d`). For symmetric objects it is the minimum
  over ``num_angles`` rotations of the ground truth about its up axis
  (:func:`symmetric_error_2d`, CenterPose's ``evaluate_2d``), not the error of the best-IoU
  rotation (that rotation can be ~90° off for a near-square cross-section, permuting corners).
- **azimuth / elevation** errors (:func:`catpose.geometry.viewpoint_error`), degrees.
- **ADD / ADD-S** over the 9 keypoints, metres; thresholded relative to G's diagonal.

Besides, per ground-truth frame, a :class:`~catpose.evaluation.results.FrameCensus` records the
categories present and the scores of predictions of the other categories (false positives on
negative frames, which the Objectron protocol ignores).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Literal

import numpy as np

from catpose import geometry as geo
from catpose.evaluation.formats import FrameRecord, ObjectRecord, box_problem
from catpose.evaluation.matching import VISIBILITY_THRESHOLD, counted_instances, match_predictions
from catpose.evaluation.results import (
    EvalResult,
    FrameCensus,
    FrameEvaluation,
    MetricSpec,
    PredictionErrors,
    aggregate,
    default_metric_specs,
)
from catpose.geometry.box import fit_box_parameters
from catpose.geometry.camera import Camera
from catpose.structures import SYMMETRIC_CATEGORIES

log = logging.getLogger(__name__)

Rescale = Literal["auto", "plane", "none", "gt_height"]
RESCALE_MODES: tuple[str, ...] = ("auto", "plane", "none", "gt_height")


@dataclass(frozen=True)
class EvalSettings:
    """Evaluator settings (all JSON-able through :meth:`to_json`)."""

    symmetric: frozenset[str] = SYMMETRIC_CATEGORIES
    num_angles: int = 100
    rescale: Rescale = "auto"
    visibility_threshold: float = VISIBILITY_THRESHOLD
    fp_threshold: float | None = None

    def __post_init__(self) -> None:
        if self.rescale not in RESCALE_MODES:
            raise ValueError(
                f"rescale: expected one of {list(RESCALE_MODES)}, got {self.rescale!r}"
            )
        if int(self.num_angles) < 1:
            raise ValueError(f"num_angles: expected >= 1, got {self.num_angles}")
        object.__setattr__(self, "symmetric", frozenset(self.symmetric))
        if self.fp_threshold is not None and not math.isfinite(self.fp_threshold):
            raise ValueError(f"fp_threshold: expected a finite number, got {self.fp_threshold}")

    def to_json(self) -> dict:
        return {
            "symmetric": sorted(self.symmetric),
            "num_angles": int(self.num_angles),
            "rescale": self.rescale,
            "visibility_threshold": self.visibility_threshold,
            "fp_threshold": self.fp_threshold,
        }


def _score(p: ObjectRecord) -> float:
    """A prediction's confidence (1 for a record without one, e.g. ground truth as prediction)."""
    return float(p.score) if p.score is not None else 1.0


def _normalised(kp_px: np.ndarray, camera: Camera) -> np.ndarray:
    return np.asarray(kp_px, dtype=np.float64) / np.array([camera.width, camera.height])


def _height(kp: np.ndarray) -> float:
    return float(fit_box_parameters(kp)[2][1])


def symmetric_error_2d(pred_2d_norm: np.ndarray, gt: ObjectRecord, camera: Camera, n: int) -> float:
    """2D error of a symmetric object: the minimum over ``n`` rotations of the ground truth.

    As CenterPose's ``evaluate_2d``: the ground-truth box is rotated about its own up axis
    (corner 1 → corner 3, through keypoint 0) by ``2πk/n``, k = 0..n−1, and projected; the
    smallest mean corner distance to the predicted keypoints is kept. The ground-truth 2D
    keypoints are moved by the change in projection (``kp2d + proj(rotated) − proj(gt)``), so
    k = 0 compares with the annotated keypoints themselves. (The best-IoU rotation is not used
    here: for a near-square cross-section it may be ~90° off, which permutes the corners.)

    Args:
        pred_2d_norm: (9, 2) predicted keypoints, normalised image coordinates.
        gt: the ground-truth object (``keypoints_3d`` Objectron camera frame, ``keypoints_2d`` px).
        camera: the frame's intrinsics.
        n: number of rotations.
    """
    kp3 = gt.keypoints_3d
    R = geo.rotations_about_axis(kp3[3] - kp3[1], 2.0 * np.pi * np.arange(n) / n)
    rotated = (kp3 - kp3[0]) @ np.transpose(R, (0, 2, 1)) + kp3[0]  # (n, 9, 3)
    shift = camera.project_gl(rotated) - camera.project_gl(kp3)[None]
    cand = _normalised(gt.keypoints_2d[None] + shift, camera)
    errs = np.mean(np.linalg.norm(cand[:, 1:] - pred_2d_norm[None, 1:], axis=-1), axis=1)
    return float(errs.min())


def rescale_factor(pred: ObjectRecord, gtobj: ObjectRecord, gt: FrameRecord, mode: Rescale) -> float:
    """The factor (about the camera centre) that gives a matched prediction its metric scale.

    ``mode`` as :class:`ObjectronEvaluator`'s ``rescale`` (module doc); a factor that is not
    finite and positive is logged and replaced by 1.

    Raises:
        ValueError: ``mode="plane"`` on a frame without a ground plane.
    """
    if mode == "auto":
        metric = pred.scale_source not in (None, "none")
        mode = "plane" if gt.plane is not None and not metric else "none"
    if mode == "none":
        s = 1.0
    elif mode == "gt_height":
        s = _height(gtobj.keypoints_3d) / _height(pred.keypoints_3d)
    else:
        if gt.plane is None:
            raise ValueError(f"frame {gt.key}: rescale='plane' but the ground truth has no plane")
        s = float(geo.plane_scale(pred.keypoints_3d, gt.plane.center_gl, gt.plane.normal_gl))
    if not math.isfinite(s) or s <= 0:
        log.warning("frame %s: bad %s rescale factor %s; using 1", gt.key, mode, s)
        s = 1.0
    return s


class ObjectronEvaluator:
    """Objectron metrics with detectron2's evaluator contract.

    Example:
        >>> ev = ObjectronEvaluator(symmetric=("bottle", "cup"))
        >>> ev.reset()
        >>> for gt, pred in pairs:            # FrameRecord, FrameRecord | None
        ...     ev.process(gt, pred)
        >>> result = ev.evaluate()            # EvalResult
        >>> result.ap("iou3d", "ranked")["mean"]

    Args:
        symmetric: categories whose ground-truth objects without a ``symmetric`` flag are
            treated as rotationally symmetric about their up axis (the flag, where given, wins).
        num_angles: rotations tried for symmetric objects (``linspace(0, 2π, num_angles)``).
        rescale: ``"auto"`` | ``"plane"`` | ``"none"`` | ``"gt_height"`` (see module doc).
        visibility_threshold: the official 0.1.
        specs: metric thresholds (default :func:`default_metric_specs`).
        fp_threshold: false positives are counted among predictions with
            ``score >= fp_threshold`` (None: all predictions).
    """

    def __init__(
        self,
        symmetric: Iterable[str] = SYMMETRIC_CATEGORIES,
        num_angles: int = 100,
        rescale: Rescale = "auto",
        visibility_threshold: float = VISIBILITY_THRESHOLD,
        specs: Mapping[str, MetricSpec] | None = None,
        fp_threshold: float | None = None,
    ) -> None:
        self.settings = EvalSettings(
            frozenset(symmetric), int(num_angles), rescale, visibility_threshold, fp_threshold
        )
        self.specs = dict(specs or default_metric_specs())
        self.reset()

    def reset(self) -> None:
        """Forget everything processed so far."""
        self._frames: list[FrameEvaluation] = []
        self._census: list[FrameCensus] = []
        self.num_ignored_predictions = 0

    def process(self, gt: FrameRecord, pred: FrameRecord | None) -> list[FrameEvaluation]:
        """Evaluate the predictions of one frame (None = no predictions) against its ground truth.

        Returns the frame's evaluations (one per category with ≥ 1 counted instance), which
        are also kept for :meth:`evaluate`. Predictions of a category with no counted instance
        in the frame are ignored by the AP, as in the official code
        (``num_ignored_predictions``); those of a category with no ground-truth object at all
        in the frame are false positives on a negative frame.

        Raises:
            ValueError: no intrinsics, mismatched frames, or a ground-truth box of zero volume.
        """
        if gt.camera is None:
            raise ValueError(f"frame {gt.key}: ground truth has no intrinsics/image_size")
        if pred is not None and pred.key != gt.key:
            raise ValueError(
                f"process: prediction frame {pred.key} paired with ground truth {gt.key}"
            )
        for i, o in enumerate(gt.objects):
            problem = box_problem(o.keypoints_3d)
            if problem:
                raise ValueError(
                    f"frame {gt.key}: ground-truth objects[{i}].keypoints_3d: {problem}"
                )
        preds = pred.objects if pred is not None else ()
        out = []
        categories = {o.category for o in gt.objects}
        negative: dict[str, list[float]] = {}
        for p in preds:
            if p.category not in categories:
                negative.setdefault(p.category, []).append(_score(p))
        self._census.append(FrameCensus(gt.sequence_id, gt.frame_id, tuple(categories), negative))
        for cat in sorted(categories):
            idx = [i for i, o in enumerate(gt.objects) if o.category == cat]
            fe = self._process_category(gt, idx, [p for p in preds if p.category == cat], cat)
            if fe is not None:
                out.append(fe)
        evaluated = {f.category for f in out}
        self.num_ignored_predictions += sum(p.category not in evaluated for p in preds)
        self._frames.extend(out)
        return out

    def evaluate(self) -> EvalResult:
        """AP curves and means of everything processed since :meth:`reset`."""
        if self.num_ignored_predictions:
            log.info(
                "%d predictions in frames/categories without a counted instance were ignored",
                self.num_ignored_predictions,
            )
        settings = self.settings.to_json() | {
            "num_ignored_predictions": self.num_ignored_predictions
        }
        return aggregate(
            self._frames,
            self.specs,
            self.settings.symmetric,
            settings,
            census=self._census,
            fp_threshold=self.settings.fp_threshold,
        )

    @property
    def frames(self) -> tuple[FrameEvaluation, ...]:
        return tuple(self._frames)

    # -- internals ---------------------------------------------------------------------

    def _process_category(
        self, gt: FrameRecord, idx: list[int], preds: list[ObjectRecord], cat: str
    ) -> FrameEvaluation | None:
        cam = gt.camera
        gts = [gt.objects[i] for i in idx]
        g2 = np.stack([_normalised(o.keypoints_2d, cam) for o in gts])
        g3 = np.stack([o.keypoints_3d for o in gts])
        vis = np.array([o.visibility for o in gts])
        counted = counted_instances(g2[:, 0], g3[:, 0], vis, self.settings.visibility_threshold)
        if not counted.any():
            return None
        errors: list[PredictionErrors | None] = [None] * len(preds)
        if preds:
            p2 = np.stack([_normalised(p.keypoints_2d, cam) for p in preds])
            match = match_predictions(p2, g2, vis, self.settings.visibility_threshold)
            for k in np.flatnonzero(match < 0):
                errors[k] = PredictionErrors(score=_score(preds[k]))
            self._score_matched(gt, idx, preds, p2, match, errors)
        return FrameEvaluation(
            gt.sequence_id,
            gt.frame_id,
            cat,
            int(counted.sum()),
            tuple(errors),
            counted=tuple(int(idx[i]) for i in np.flatnonzero(counted)),
            symmetric=tuple(i for i in idx if self._is_symmetric(gt.objects[i])),
        )

    def _is_symmetric(self, g: ObjectRecord) -> bool:
        """The ground truth's ``symmetric`` flag; where absent, the category decides."""
        return g.symmetric if g.symmetric is not None else g.category in self.settings.symmetric

    def _rescaled(
        self, pred: ObjectRecord, gtobj: ObjectRecord, gt: FrameRecord
    ) -> tuple[np.ndarray, float]:
        s = rescale_factor(pred, gtobj, gt, self.settings.rescale)
        return pred.keypoints_3d * s, s

    def _score_matched(self, gt, idx, preds, p2, match, errors) -> None:
        """Fill ``errors[k]`` for every matched prediction k (``match[k]`` indexes ``idx``)."""
        cam = gt.camera
        gts = [gt.objects[i] for i in idx]
        ks = [int(k) for k in np.flatnonzero(match >= 0)]
        if not ks:
            return
        scaled = {k: self._rescaled(preds[k], gts[match[k]], gt) for k in ks}

        def is_sym(k: int) -> bool:
            return self._is_symmetric(gts[match[k]])

        plain = [k for k in ks if not is_sym(k)]
        ious = {}
        if plain:
            a = np.stack([scaled[k][0] for k in plain])
            b = np.stack([gts[match[k]].keypoints_3d for k in plain])
            ious = dict(
                zip(plain, np.asarray(geo.iou3d_batch(a, b), dtype=float).tolist(), strict=True)
            )
        for k in ks:
            g = gts[match[k]]
            box3, s = scaled[k]
            kp2 = p2[k]
            sym_n = None
            g2 = _normalised(g.keypoints_2d, cam)
            if is_sym(k):
                iou, rotated = geo.symmetric_best_rotation(
                    box3, g.keypoints_3d, self.settings.num_angles
                )
                box3, sym_n = np.asarray(rotated, dtype=np.float64), self.settings.num_angles
                err2d = symmetric_error_2d(kp2, g, cam, self.settings.num_angles)
            else:
                iou = ious[k]
                err2d = float(geo.projection_error_2d(kp2, g2))
            az, el = geo.viewpoint_error(box3, g.keypoints_3d, symmetric_n=sym_n)
            errors[k] = PredictionErrors(
                score=_score(preds[k]),
                gt_index=int(idx[match[k]]),
                iou3d=float(iou),
                error_2d=err2d,
                azimuth=float(az),
                elevation=float(el),
                add=float(geo.add(box3, g.keypoints_3d)),
                adds=float(geo.adds(box3, g.keypoints_3d)),
                diagonal=float(np.linalg.norm(g.scale)) if g.scale is not None else math.nan,
                scale_factor=float(s),
            )


def evaluate_records(
    gt: Iterable[FrameRecord],
    pred: Iterable[FrameRecord],
    evaluator: ObjectronEvaluator | None = None,
) -> EvalResult:
    """Pair frames by (sequence_id, frame_id) and evaluate; GT order is the evaluation order.

    Ground-truth frames without a prediction frame have no predictions; prediction frames
    without ground truth are reported (logged) and ignored.
    """
    ev = evaluator or ObjectronEvaluator()
    ev.reset()
    by_key = {p.key: p for p in pred}
    gt = list(gt)
    gt_keys = {g.key for g in gt}
    extra = [k for k in by_key if k not in gt_keys]
    if extra:
        log.warning(
            "%d prediction frames have no ground truth (e.g. %s); ignored", len(extra), extra[0]
        )
    for g in gt:
        ev.process(g, by_key.get(g.key))
    return ev.evaluate()
