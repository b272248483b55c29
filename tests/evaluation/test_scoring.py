"""predict_and_score: the one predict → record → score loop (validation, val, demo)."""

from __future__ import annotations

import pytest

from catpose.data.fixtures import make_fixture_samples
from catpose.evaluation import ObjectronEvaluator
from catpose.evaluation.formats import frame_record_from_sample
from catpose.evaluation.scoring import predict_and_score
from catpose.structures import ObjectPose


class _Oracle:
    """Returns each frame's ground truth as poses (records the planes it was given)."""

    def __init__(self, samples, drop: int = -1):
        self.by_image = {id(s.image): s for s in samples}
        self.planes = []
        self.drop = drop

    def predict(self, image_rgb, camera, object_height=None, plane=None):
        self.planes.append(plane)
        s = self.by_image[id(image_rgb)]
        return [
            ObjectPose(o.category, 0.9, o.rotation_cv, o.translation_cv, o.relative_dims, o.scale,
                       o.keypoints_2d, o.keypoints_3d_cv, scale_source="ground_truth")
            for i, o in enumerate(s.objects) if i != self.drop
        ]


def test_perfect_predictions_score_one_and_records_follow_the_frames():
    samples = make_fixture_samples(3, n_objects=2, seed=1)
    oracle = _Oracle(samples)
    run = predict_and_score(oracle, samples, ObjectronEvaluator())
    assert [g.key for g in run.gt] == [p.key for p in run.predictions]
    assert run.num_detections == sum(len(s.objects) for s in samples)
    ap = run.result.ap("iou3d")
    assert ap["mean"] == pytest.approx(1.0)
    assert all(p is s.plane for p, s in zip(oracle.planes, samples, strict=True))


def test_missing_detections_lower_the_score_and_options_apply():
    samples = make_fixture_samples(3, n_objects=2, seed=2)
    oracle = _Oracle(samples, drop=0)
    gt = [frame_record_from_sample(s) for s in samples]
    run = predict_and_score(oracle, samples, use_plane=False, gt=gt, progress=list)
    assert run.gt == gt and run.num_detections == 3
    assert run.result.ap("iou3d")["mean"] < 1.0
    assert oracle.planes == [None, None, None]
    with pytest.raises(ValueError, match="2 ground-truth records for 3 frames"):
        predict_and_score(oracle, samples, gt=gt[:2])
