"""Predict → record → score: the one loop that runs an estimator over annotated frames and scores it.

Training's validation hook, ``catpose val`` and ``catpose demo`` all call
:func:`predict_and_score`, so a model is scored the same way everywhere. The estimator is any
object with the :class:`PosePredictor` method (``catpose.inference.Predictor`` is one), so this
module needs only structures and the evaluation package.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Protocol

from catpose.evaluation.evaluator import ObjectronEvaluator
from catpose.evaluation.formats import (
    FrameRecord,
    frame_record_from_poses,
    frame_record_from_sample,
)
from catpose.evaluation.results import EvalResult
from catpose.geometry.camera import Camera
from catpose.structures import ObjectPose, Plane, Sample


class PosePredictor(Protocol):
    """What :func:`predict_and_score` needs of an estimator (``Predictor.predict``)."""

    def predict(self, image_rgb, camera: Camera, object_height: float | None = None,
                plane: Plane | None = None) -> list[ObjectPose]: ...


@dataclass(frozen=True, eq=False)
class ScoredRun:
    """The outcome of :func:`predict_and_score`.

    Attributes:
        gt: ground-truth record of every frame, in frame order.
        predictions: prediction record of every frame, in frame order.
        poses: the estimator's poses of every frame (OpenCV camera frame), in frame order.
        result: the evaluator's result.
    """

    gt: list[FrameRecord]
    predictions: list[FrameRecord]
    poses: list[list[ObjectPose]]
    result: EvalResult

    @property
    def num_detections(self) -> int:
        return sum(len(p) for p in self.poses)


def predict_and_score(
    predictor: PosePredictor,
    samples: Sequence[Sample],
    evaluator: ObjectronEvaluator | None = None,
    *,
    use_plane: bool = True,
    gt: Sequence[FrameRecord] | None = None,
    progress: Callable[[Iterable[Sample]], Iterable[Sample]] | None = None,
) -> ScoredRun:
    """Predict every frame, turn frames and poses into records, and score them.

    Args:
        predictor: the estimator (:class:`PosePredictor`).
        samples: annotated frames.
        evaluator: the evaluator (default: :class:`ObjectronEvaluator` with its defaults); it is
            reset first.
        use_plane: give the predictor each frame's ground plane for metric scale (the Objectron
            protocol); False leaves the scale to the evaluator's rescaling.
        gt: the ground-truth records of ``samples`` if already made (one per sample, in order).
        progress: wraps the frame iteration (e.g. a tqdm bar).

    Returns:
        The records, the poses and the result (frames processed in order).
    """
    def one(image, camera, plane):
        return [predictor.predict(image, camera, plane=plane)]

    ev = evaluator if evaluator is not None else ObjectronEvaluator()
    return predict_and_score_variants(one, samples, [ev], use_plane=use_plane, gt=gt, progress=progress)[0]


def predict_and_score_variants(
    predict: Callable[[object, Camera, Plane | None], Sequence[list[ObjectPose]]],
    samples: Sequence[Sample],
    evaluators: Sequence[ObjectronEvaluator],
    *,
    use_plane: bool = True,
    gt: Sequence[FrameRecord] | None = None,
    progress: Callable[[Iterable[Sample]], Iterable[Sample]] | None = None,
) -> list[ScoredRun]:
    """:func:`predict_and_score` of several estimators in one pass over the frames.

    ``predict(image, camera, plane)`` returns the poses of each estimator, one list per entry of
    ``evaluators`` (e.g. ``catpose.inference.predict_shared``: decoding variants of one network
    pass); variant ``k`` is scored by ``evaluators[k]`` (each reset first). Returns one
    :class:`ScoredRun` per variant, in order.
    """
    num_variants = len(evaluators)
    if num_variants == 0:
        raise ValueError("predict_and_score: no evaluators (one per variant expected)")
    gt = list(gt) if gt is not None else [frame_record_from_sample(s) for s in samples]
    if len(gt) != len(samples):
        raise ValueError(f"predict_and_score: {len(gt)} ground-truth records for {len(samples)} frames")
    frames = progress(samples) if progress is not None else samples
    preds: list[list[FrameRecord]] = [[] for _ in range(num_variants)]
    poses: list[list[list[ObjectPose]]] = [[] for _ in range(num_variants)]
    for sample in frames:
        found = predict(sample.image, sample.camera, sample.plane if use_plane else None)
        if len(found) != num_variants:
            raise ValueError(f"predict_and_score: predict returned {len(found)} pose lists for {num_variants} variants")
        for k, f in enumerate(found):
            poses[k].append(f)
            preds[k].append(frame_record_from_poses(sample, f))
    runs = []
    for k, ev in enumerate(evaluators):
        ev.reset()
        for g, p in zip(gt, preds[k], strict=True):
            ev.process(g, p)
        runs.append(ScoredRun(gt, preds[k], poses[k], ev.evaluate()))
    return runs
