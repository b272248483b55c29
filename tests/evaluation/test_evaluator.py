"""The evaluator end to end on small synthetic frames."""

from __future__ import annotations

import numpy as np
import pytest

from catpose.evaluation.evaluator import ObjectronEvaluator, evaluate_records, symmetric_error_2d
from catpose.evaluation.formats import ObjectRecord
from catpose.evaluation.report import read_per_frame, write_per_frame
from catpose.evaluation.results import aggregate
from catpose.geometry.box import Box
from catpose.geometry.camera import cv_to_gl, gl_to_cv
from catpose.geometry.se3 import rotation_y

HEADLINE = ("iou3d", "azimuth", "elevation", "error_2d", "add", "adds")


def _scene(helpers, n=4):
    """n frames, each a shoe and a cup standing on the floor y_cv = 0.11."""
    gts = []
    for i in range(n):
        shoe = helpers.make_object(
            "shoe", t_cv=(-0.12, 0.05, 1.1 + 0.1 * i), yaw=0.4 * i, dims=(0.1, 0.12, 0.27)
        )
        cup = helpers.make_object("cup", t_cv=(0.15, 0.06, 1.2), yaw=0.2, dims=(0.09, 0.1, 0.09))
        gts.append(helpers.frame([shoe, cup], fid=i, plane=helpers.floor_plane(0.11)))
    return gts


def test_perfect_predictions_give_ap_one_and_zero_error(helpers):
    gts = _scene(helpers)
    # up-to-scale predictions (height-free factor 0.37): the ground plane restores the scale
    preds = [
        helpers.frame([helpers.as_prediction(o, 0.9, 0.37) for o in g.objects], fid=g.frame_id)
        for g in gts
    ]
    res = evaluate_records(gts, preds, ObjectronEvaluator())
    assert [c.category for c in res.categories] == ["cup", "shoe"]
    for c in res.categories:
        assert c.num_instances == 4 and c.num_matched == 4
        for m in HEADLINE:
            for v in ("ranked", "official"):
                assert c.ap(m, v) == pytest.approx(1.0), (c.category, m, v)
        assert c.means["iou3d"] == pytest.approx(1.0, abs=1e-9)
        for m in ("error_2d", "azimuth", "elevation", "add", "adds"):
            assert c.means[m] == pytest.approx(0.0, abs=1e-6), (c.category, m)
    scales = [p.scale_factor for f in res.frames for p in f.predictions]
    np.testing.assert_allclose(scales, 1 / 0.37, rtol=1e-9)
    # without rescaling the up-to-scale boxes miss
    res = evaluate_records(gts, preds, ObjectronEvaluator(rescale="none"))
    assert res["shoe"].ap("iou3d") == 0.0
    # the ground-truth-height oracle also restores them
    res = evaluate_records(gts, preds, ObjectronEvaluator(rescale="gt_height"))
    assert res["shoe"].ap("iou3d") == pytest.approx(1.0)


def _rotated_prediction(helpers, category, dims, angle_deg):
    gt = helpers.make_object(category, yaw=0.3, dims=dims)
    kp_cv = gl_to_cv(gt.keypoints_3d)
    box = Box.from_keypoints(kp_cv).rotated_about_up(np.radians(angle_deg))
    kp = box.keypoints
    pred = ObjectRecord(category, helpers.camera.project(kp), cv_to_gl(kp), box.scale, score=0.9)
    return gt, pred


def test_symmetric_bottle_rotated_73_degrees_still_matches_but_shoe_does_not(helpers):
    dims = (0.08, 0.25, 0.08)
    ev = ObjectronEvaluator(symmetric=("bottle", "cup"), rescale="none")
    gt_b, pred_b = _rotated_prediction(helpers, "bottle", dims, 73.0)
    gt_s, pred_s = _rotated_prediction(helpers, "shoe", (0.1, 0.12, 0.27), 73.0)
    (fb,) = ev.process(helpers.frame([gt_b]), helpers.frame([pred_b]))
    (fs,) = ev.process(helpers.frame([gt_s], fid=1), helpers.frame([pred_s], fid=1))
    b, s = fb.predictions[0], fs.predictions[0]
    assert b.iou3d > 0.99  # best of 100 rotations: within 1.8° of undoing the 73°
    assert s.iou3d < 0.5
    assert b.azimuth < 360 / 100 and s.azimuth == pytest.approx(73.0, abs=1.0)
    assert b.error_2d < 0.002 and s.error_2d > 0.01
    res = ev.evaluate()
    assert res["bottle"].symmetric and not res["shoe"].symmetric
    assert res["bottle"].ap("iou3d") == pytest.approx(1.0) and res["shoe"].ap("iou3d") == 0.0
    assert res["bottle"].ap("iou3d", index=19) == pytest.approx(1.0)  # IoU ≥ 0.95
    assert res["bottle"].ap("azimuth") == 1.0 and res["shoe"].ap("azimuth") == 0.0


def test_gt_symmetric_flag_overrides_category(helpers):
    gt, pred = _rotated_prediction(helpers, "cup", (0.09, 0.1, 0.12), 73.0)
    mug = ObjectRecord(gt.category, gt.keypoints_2d, gt.keypoints_3d, gt.scale, symmetric=False)
    ev = ObjectronEvaluator(rescale="none")
    (f1,) = ev.process(helpers.frame([gt]), helpers.frame([pred]))
    (f2,) = ev.process(helpers.frame([mug], fid=1), helpers.frame([pred], fid=1))
    assert f1.predictions[0].azimuth < 3.6 and f2.predictions[0].azimuth > 60


def test_symmetric_error_2d_finds_the_rotation(helpers):
    gt, pred = _rotated_prediction(helpers, "bottle", (0.08, 0.25, 0.08), 90.0)
    p2 = pred.keypoints_2d / np.array([480, 640])
    g2 = gt.keypoints_2d / np.array([480, 640])
    plain = np.mean(np.linalg.norm(p2[1:] - g2[1:], axis=1))
    assert plain > 0.02
    assert symmetric_error_2d(p2, gt, helpers.camera, 4) == pytest.approx(0.0, abs=1e-9)
    assert symmetric_error_2d(p2, gt, helpers.camera, 100) < 0.003


def test_missing_duplicate_and_unmatched_predictions(helpers):
    gts = _scene(helpers, n=2)
    shoe0 = gts[0].objects[0]
    preds = [
        helpers.frame(
            [helpers.as_prediction(shoe0, 0.9), helpers.as_prediction(shoe0, 0.8)], fid=0
        ),
        helpers.frame([], fid=1),
    ]
    res = evaluate_records(gts, preds, ObjectronEvaluator(rescale="none"))
    shoe = res["shoe"]
    assert shoe.num_instances == 2 and shoe.num_matched == 2
    # ranked, one-to-one: frame 0's shoe is a TP (0.9), the second hit on it a duplicate, a
    # false positive (0.8); frame 1's shoe was missed → recall 1/2 at precision 1 → AP 0.5
    assert shoe.num_duplicates == 1
    assert shoe.ap("iou3d", "ranked") == pytest.approx(0.5)
    # official (as the official code): frame 1 had no match → skipped; recall 2 / 1 instance
    assert shoe.num_instances_official == 1
    assert shoe.ap("iou3d", "official") == pytest.approx(2.0)
    assert shoe.official_recall("iou3d") == pytest.approx(2.0)
    assert res.recall_over_one()["shoe"]["iou3d"] == pytest.approx(2.0)
    assert res["cup"].num_predictions == 0 and res["cup"].ap("iou3d") == 0.0


def test_order_matters_for_official_only(helpers):
    gts = _scene(helpers, n=2)
    good = helpers.as_prediction(gts[1].objects[0], 0.9)
    bad_obj = helpers.make_object("shoe", t_cv=(-0.12, 0.05, 1.1), yaw=2.0, dims=(0.1, 0.12, 0.27))
    bad = helpers.as_prediction(bad_obj, 0.3)
    preds = [helpers.frame([bad], fid=0), helpers.frame([good], fid=1)]
    fwd = evaluate_records(gts, preds, ObjectronEvaluator(rescale="none"))["shoe"]
    rev = evaluate_records(gts[::-1], preds, ObjectronEvaluator(rescale="none"))["shoe"]
    assert fwd.ap("iou3d", "official") == pytest.approx(0.25)
    assert rev.ap("iou3d", "official") == pytest.approx(0.5)
    assert fwd.ap("iou3d", "ranked") == rev.ap("iou3d", "ranked") == pytest.approx(0.5)


def test_per_frame_rescoring_reproduces_result(helpers, tmp_path):
    gts = _scene(helpers, n=3)
    rng = np.random.default_rng(0)
    preds = []
    for g in gts:
        objs = []
        for o in g.objects:
            noisy = o.keypoints_3d + rng.normal(0, 0.01, (9, 3))
            objs.append(
                ObjectRecord(
                    o.category,
                    o.keypoints_2d + rng.normal(0, 3, (9, 2)),
                    noisy,
                    o.scale,
                    score=float(rng.uniform()),
                )
            )
        preds.append(helpers.frame(objs, fid=g.frame_id))
    res = evaluate_records(gts, preds, ObjectronEvaluator(rescale="none"))
    path = tmp_path / "per_frame.jsonl"
    write_per_frame(res.frames, path)
    again = aggregate(read_per_frame(path))
    for c in res.categories:
        for m in HEADLINE:
            np.testing.assert_allclose(again[c.category].curves[m].ranked, c.curves[m].ranked)
            np.testing.assert_allclose(again[c.category].curves[m].official, c.curves[m].official)
        assert again[c.category].means == pytest.approx(c.means)


def test_bad_use_is_reported(helpers):
    g = _scene(helpers, n=1)[0]
    ev = ObjectronEvaluator(rescale="plane")
    no_plane = helpers.frame(g.objects, plane=None)
    with pytest.raises(ValueError, match="rescale='plane' but the ground truth has no plane"):
        ev.process(no_plane, helpers.frame([helpers.as_prediction(g.objects[0])]))
    with pytest.raises(ValueError, match="paired with ground truth"):
        ev.process(g, helpers.frame([], fid=5))
    with pytest.raises(ValueError, match="rescale: expected one of"):
        ObjectronEvaluator(rescale="metric")
    ev.reset()
    assert ev.evaluate().categories == ()


def test_rotation_helper_is_about_the_object_up_axis(helpers):
    # sanity for the fixture: rotating about the up axis keeps the box on the floor
    o = helpers.make_object()
    box = Box.from_keypoints(gl_to_cv(o.keypoints_3d))
    rot = box.rotated_about_up(np.radians(30))
    np.testing.assert_allclose(np.sort(rot.keypoints[1:, 1])[-4:], 0.11, atol=1e-9)
    assert np.allclose(rotation_y(0.0), np.eye(3))


def test_auto_rescale_trusts_metric_scale_source(helpers):
    g = _scene(helpers, n=1)[0]
    shoe = g.objects[0]
    # a metric prediction 5 % too far: "auto" keeps it, "plane" would pull it onto the floor
    far = ObjectRecord(
        "shoe",
        shoe.keypoints_2d,
        shoe.keypoints_3d * 1.05,
        shoe.scale * 1.05,
        score=0.9,
        scale_source="object_height",
    )
    rel = ObjectRecord(
        "shoe",
        shoe.keypoints_2d,
        shoe.keypoints_3d * 1.05,
        shoe.scale * 1.05,
        score=0.9,
        scale_source="none",
    )
    auto = ObjectronEvaluator().process(g, helpers.frame([far, rel]))
    scale_far, scale_rel = (p.scale_factor for p in auto[1].predictions)
    assert auto[1].category == "shoe"
    assert scale_far == 1.0 and scale_rel == pytest.approx(1 / 1.05)
    (_, fe) = ObjectronEvaluator(rescale="plane").process(g, helpers.frame([far]))
    assert fe.predictions[0].scale_factor == pytest.approx(1 / 1.05)


def test_symmetric_follows_the_ground_truth_flag_then_the_categories(helpers):
    gt, pred = _rotated_prediction(helpers, "bottle", (0.08, 0.25, 0.08), 73.0)

    def with_flag(flag):
        return ObjectRecord(gt.category, gt.keypoints_2d, gt.keypoints_3d, gt.scale, symmetric=flag)

    def azimuth(flag, categories):
        (fe,) = ObjectronEvaluator(symmetric=categories, rescale="none").process(
            helpers.frame([with_flag(flag)]), helpers.frame([pred])
        )
        return fe.predictions[0].azimuth

    # no flag: the evaluator's categories decide
    assert azimuth(None, ()) == pytest.approx(73.0, abs=1.0)
    assert azimuth(None, ("bottle",)) < 3.6
    # a flag wins over the categories, either way
    assert azimuth(True, ()) < 3.6
    assert azimuth(False, ("bottle",)) == pytest.approx(73.0, abs=1.0)


def _cups(helpers, flags, category="cup"):
    """One frame per flag: a cup (or ``category``) with that GT ``symmetric`` flag, and a
    perfect prediction of it."""
    gts, preds = [], []
    for i, flag in enumerate(flags):
        o = helpers.make_object(category, t_cv=(0.0, 0.05, 1.0 + 0.1 * i), dims=(0.09, 0.1, 0.09))
        o = ObjectRecord(o.category, o.keypoints_2d, o.keypoints_3d, o.scale, symmetric=flag)
        gts.append(helpers.frame([o], fid=i))
        preds.append(helpers.frame([helpers.as_prediction(o)], fid=i))
    return gts, preds


def test_table_marks_symmetry_as_the_ground_truth_says(helpers, tmp_path, capsys):
    from catpose.cli import main
    from catpose.evaluation import format_table, write_jsonl

    def header(flags, category="cup", **kw):
        res = evaluate_records(*_cups(helpers, flags, category), ObjectronEvaluator(**kw))
        return format_table(res).splitlines()[0], res[category]

    # every cup a mug (symmetric: false): no star, although cup is a symmetric category
    head, cup = header([False, False])
    assert head == "| Metric (ranked AP) | cup | Mean |" and not cup.symmetric
    assert cup.num_symmetric_instances == 0
    # some: cup(*); all: cup*; no flag: the category list decides
    assert header([True, False])[0] == "| Metric (ranked AP) | cup(*) | Mean |"
    assert header([True, True])[0] == "| Metric (ranked AP) | cup* | Mean |"
    assert header([None, None])[0] == "| Metric (ranked AP) | cup* | Mean |"
    assert header([None], symmetric=())[0] == "| Metric (ranked AP) | cup | Mean |"
    # a category not in the list, flagged symmetric by its ground truth
    assert header([True], "laptop")[0] == "| Metric (ranked AP) | laptop* | Mean |"

    # re-scoring keeps what was evaluated, whatever --symmetric says
    gts, preds = _cups(helpers, [False, True])
    write_jsonl(tmp_path / "gt.jsonl", gts)
    write_jsonl(tmp_path / "pred.jsonl", preds)
    args = ["eval", "--gt", str(tmp_path / "gt.jsonl"), "--pred", str(tmp_path / "pred.jsonl")]
    assert main(args + ["--out", str(tmp_path / "run")]) == 0
    assert "| cup(*) | Mean |" in capsys.readouterr().out
    assert (
        main(["eval", "--rescore", str(tmp_path / "run" / "per_frame.jsonl"), "--symmetric", ""])
        == 0
    )
    assert "| cup(*) | Mean |" in capsys.readouterr().out
