"""Instance counting (visibility, centre inside, in front) and nearest-GT matching."""

from __future__ import annotations

import numpy as np

from catpose.evaluation.evaluator import ObjectronEvaluator
from catpose.evaluation.matching import counted_instances, match_predictions


def test_counted_instances_rules():
    centres = np.array([[0.5, 0.5], [0.5, 0.5], [1.2, 0.5], [0.5, 0.0], [0.5, 0.5]])
    z = np.array([[0, 0, -1.0], [0, 0, -1.0], [0, 0, -1.0], [0, 0, -1.0], [0, 0, 1.0]])
    vis = np.array([0.5, 0.1, 0.9, 0.9, 0.9])  # 0.1 itself does not count (> 0.1)
    assert counted_instances(centres, z, vis).tolist() == [True, False, False, False, False]


def test_match_picks_nearest_gt():
    gt = np.zeros((3, 9, 2))
    gt[0] += 0.2
    gt[1] += 0.5
    gt[2] += 0.8
    pred = np.stack([gt[2] + 0.05, gt[0] - 0.01, gt[1] + 0.2])  # 0.7 is nearer 0.8 than 0.5
    assert match_predictions(pred, gt, np.ones(3)).tolist() == [2, 0, 2]


def test_match_ignores_centre_keypoint():
    gt = np.zeros((2, 9, 2))
    gt[1, 1:] += 0.5
    pred = gt[1].copy()
    pred[0] = [0.0, 0.0]  # centre equal to GT 0, corners equal to GT 1
    assert match_predictions(pred[None], gt, np.ones(2)).tolist() == [1]


def test_match_to_invisible_instance_is_unmatched():
    gt = np.zeros((2, 9, 2))
    gt[1] += 0.5
    vis = np.array([1.0, 0.05])
    assert match_predictions(gt[[1, 0]], gt, vis).tolist() == [-1, 0]
    assert match_predictions(gt[:1], gt[:0], vis[:0]).tolist() == [-1]


def test_evaluator_matches_nearest_and_reports_gt_index(helpers):
    a = helpers.make_object(t_cv=(-0.15, 0.05, 1.2))
    b = helpers.make_object(t_cv=(0.15, 0.05, 1.2))
    gt = helpers.frame([a, b])
    pred = helpers.frame([helpers.as_prediction(b), helpers.as_prediction(a)])
    ev = ObjectronEvaluator(rescale="none")
    (fe,) = ev.process(gt, pred)
    assert [p.gt_index for p in fe.predictions] == [1, 0]
    assert fe.num_instances == 2


def test_visibility_filter_and_centre_outside(helpers):
    ev = ObjectronEvaluator(rescale="none")
    invisible = helpers.make_object(visibility=0.05)
    outside = helpers.make_object(t_cv=(0.9, 0.05, 1.2))  # centre projects at u > 480
    assert outside.keypoints_2d[0, 0] > helpers.camera.width
    behind = helpers.make_object(t_cv=(0.0, 0.05, -1.2))
    for obj in (invisible, outside, behind):
        assert ev.process(helpers.frame([obj]), helpers.frame([helpers.as_prediction(obj)])) == []
    assert ev.num_ignored_predictions == 3
    # an image with one counted and one invisible instance: only the counted one counts, and a
    # prediction on the invisible one is unmatched
    ok = helpers.make_object(t_cv=(-0.15, 0.05, 1.2))
    hidden = helpers.make_object(t_cv=(0.15, 0.05, 1.2), visibility=0.05)
    (fe,) = ev.process(
        helpers.frame([ok, hidden], fid=1), helpers.frame([helpers.as_prediction(hidden)], fid=1)
    )
    assert fe.num_instances == 1
    assert fe.predictions[0].gt_index == -1
    # centre outside but visible enough: does not count, yet can still be matched
    (fe,) = ev.process(
        helpers.frame([ok, outside], fid=2), helpers.frame([helpers.as_prediction(outside)], fid=2)
    )
    assert fe.num_instances == 1 and fe.predictions[0].gt_index == 1
