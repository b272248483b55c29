"""The error budget (oracle substitution) on small synthetic frames."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from catpose.evaluation.budget import (
    DEFAULT_ORACLES,
    error_budget,
    format_budget,
    oracle_frames,
    parse_oracle,
    substitute,
)
from catpose.evaluation.evaluator import ObjectronEvaluator
from catpose.evaluation.formats import ObjectRecord
from catpose.geometry.box import Box
from catpose.geometry.iou import iou3d
from catpose.geometry.se3 import rotation_x, rotation_y

_unit = st.floats(0.05, 0.5)


def _box(yaw, tilt, t, s) -> np.ndarray:
    return Box(rotation_y(yaw) @ rotation_x(tilt), np.asarray(t, float), np.asarray(s, float)).keypoints


@settings(max_examples=40, deadline=None)
@given(
    st.floats(-3, 3), st.floats(-0.5, 0.5), st.floats(-3, 3), st.floats(-0.5, 0.5),
    st.tuples(_unit, _unit, _unit), st.tuples(_unit, _unit, _unit), st.floats(-0.3, 0.3),
    st.floats(1.0, 4.0),
)
def test_substitute_parts(yaw_p, tilt_p, yaw_g, tilt_g, s_p, s_g, x, depth):
    pred = _box(yaw_p, tilt_p, [x, 0.1, -depth * 1.3], s_p)
    gt = _box(yaw_g, tilt_g, [0.0, 0.0, -depth], s_g)
    # every part from the ground truth is the ground-truth box
    np.testing.assert_allclose(substitute(pred, gt, parse_oracle("all")), gt, atol=1e-9)
    # shape: the ground truth's proportions at the prediction's volume
    shaped = Box.from_keypoints(substitute(pred, gt, ["shape"]))
    assert np.prod(shaped.scale) == pytest.approx(np.prod(s_p), rel=1e-9)
    np.testing.assert_allclose(shaped.scale / shaped.scale[1], np.array(s_g) / s_g[1], rtol=1e-9)
    # size: the ground truth's volume, the prediction's proportions and centre
    sized = Box.from_keypoints(substitute(pred, gt, ["size"]))
    assert np.prod(sized.scale) == pytest.approx(np.prod(s_g), rel=1e-9)
    np.testing.assert_allclose(sized.scale / sized.scale[1], np.array(s_p) / s_p[1], rtol=1e-9)
    # depth: the same image (every keypoint on its ray), the centre at the ground truth's distance
    deep = substitute(pred, gt, ["depth"])
    ray = lambda k: k[:, :2] / k[:, 2:]  # noqa: E731
    np.testing.assert_allclose(ray(deep), ray(pred), atol=1e-9)
    assert np.linalg.norm(deep[0]) == pytest.approx(np.linalg.norm(gt[0]), rel=1e-9)


def test_parse_oracle_orders_parts_and_rejects_unknown_ones():
    assert parse_oracle("shape+rotation") == ("rotation", "shape")
    assert parse_oracle("all") == ("rotation", "shape", "size", "center")
    with pytest.raises(ValueError, match="unknown: \\['scale'\\]"):
        parse_oracle("rotation+scale")
    with pytest.raises(ValueError, match="expected parts"):
        parse_oracle("+")


def _scene(helpers, n=3):
    gts, preds = [], []
    for i in range(n):
        shoe = helpers.make_object("shoe", t_cv=(-0.1, 0.05, 1.1 + 0.1 * i), yaw=0.4 * i)
        gts.append(helpers.frame([shoe], fid=i, plane=helpers.floor_plane(0.11)))
        # wrong yaw (0.6 rad) and too long, up to scale (factor 0.4); plus an unmatched one far away
        bad = helpers.make_object("shoe", t_cv=(-0.1, 0.05, 1.1 + 0.1 * i), yaw=0.4 * i + 0.6,
                                  dims=(0.1, 0.12, 0.4))
        preds.append(helpers.frame([helpers.as_prediction(bad, 0.9, 0.4)], fid=i))
    return gts, preds


def test_error_budget_rows(helpers):
    gts, preds = _scene(helpers)
    rows = error_budget(gts, preds, DEFAULT_ORACLES)
    assert [name for name, _ in rows] == ["as predicted", *DEFAULT_ORACLES]
    iou = {name: r.mean("iou3d")["mean"] for name, r in rows}
    ap = {name: r.ap("iou3d")["mean"] for name, r in rows}
    assert iou["as predicted"] < 0.6 and ap["as predicted"] == 0.0
    assert iou["all"] == pytest.approx(1.0) and ap["all"] == pytest.approx(1.0)
    # the rotation and the length are what is wrong here: fixing the rotation and the proportions
    # leaves a concentric copy of the ground truth at the prediction's volume (IoU = the volume ratio)
    assert iou["rotation+shape"] == pytest.approx(0.27 / 0.4)
    assert iou["rotation"] > iou["as predicted"] and iou["shape"] > iou["as predicted"]
    table = format_budget(rows)
    assert table.splitlines()[0].startswith("| oracle") and "| all | " in table


def test_oracle_frames_leave_unmatched_and_other_category_predictions_alone(helpers):
    gts, preds = _scene(helpers, 1)
    far = helpers.make_object("cup", t_cv=(0.3, 0.05, 1.5), yaw=0.1)  # no cup in the ground truth
    frame = helpers.frame([*preds[0].objects, helpers.as_prediction(far, 0.5)], fid=0)
    out = oracle_frames(gts, [frame], parse_oracle("all"))[0]
    shoe, cup = out.objects
    assert isinstance(shoe, ObjectRecord) and shoe.scale_source == "ground_truth"
    assert iou3d(shoe.keypoints_3d, gts[0].objects[0].keypoints_3d) == pytest.approx(1.0)
    assert cup is frame.objects[1]
    # the evaluator's rescale comes first: the up-to-scale prediction (factor 0.4) is put on the
    # floor, so its centre is the ground truth's and an oracle without 'center' still scores IoU 1
    rs = oracle_frames(gts, [frame], parse_oracle("rotation+shape+size"), ObjectronEvaluator().settings.rescale)
    assert iou3d(rs[0].objects[0].keypoints_3d, gts[0].objects[0].keypoints_3d) == pytest.approx(1.0)
