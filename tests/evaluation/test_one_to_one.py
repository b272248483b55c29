"""Ranked AP matches one-to-one (duplicates are false positives, AP <= 1); official keeps its quirks."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from catpose.evaluation import (
    ObjectronEvaluator,
    evaluate_records,
    read_jsonl,
    summary_text,
)
from catpose.evaluation.examples import EXAMPLE_GT, EXAMPLE_PRED
from catpose.evaluation.formats import FrameRecord
from catpose.evaluation.results import METRICS, FrameEvaluation, PredictionErrors, aggregate


def _hit(score, gt=0, iou=0.9):
    return PredictionErrors(score, gt, iou3d=iou, diagonal=1.0)


def test_duplicate_is_a_false_positive_hand_computed():
    # 2 instances in one frame; A hits instance 0 (0.9), A' hits it again (0.8), B hits 1 (0.7)
    fe = FrameEvaluation("s", 0, "shoe", 2, (_hit(0.9, 0), _hit(0.8, 0), _hit(0.7, 1)), (0, 1))
    res = aggregate([fe])["shoe"]
    # ranked: TP, FP, TP → (recall .5, precision 1), (1, 2/3) → 0.5 + 0.5·2/3
    assert res.ap("iou3d", "ranked") == pytest.approx(0.5 + 0.5 * 2 / 3)
    assert res.num_duplicates == 1
    # official (quirk kept): one image, 3 hits / 2 instances → recall 1.5 at precision 1, AP 1.5
    assert res.ap("iou3d", "official") == pytest.approx(1.5)
    assert res.official_recall("iou3d") == pytest.approx(1.5)


def test_matching_is_per_threshold_a_miss_does_not_take_the_instance():
    # instance 0: A (0.9) has IoU 0.3, B (0.8) IoU 0.8. At 0.5: A misses, B takes it → FP, TP.
    # At 0.25: A takes it, B is the duplicate → TP, FP.
    fe = FrameEvaluation("s", 0, "shoe", 1, (_hit(0.9, iou=0.3), _hit(0.8, iou=0.8)), (0,))
    curve = aggregate([fe])["shoe"].curves["iou3d"].ranked
    assert curve[10] == pytest.approx(0.5)  # IoU >= 0.5: recall 1 at precision 1/2
    assert curve[5] == pytest.approx(1.0)  # IoU >= 0.25: recall 1 at precision 1
    assert curve[20] == 0.0  # IoU >= 1: nothing


def test_hit_on_an_instance_that_does_not_count_is_ignored_once():
    # counted: instance 0; instance 1 (e.g. centre outside the image) is matched but not counted
    preds = (_hit(0.9, 1), _hit(0.8, 0), _hit(0.7, 1))
    fe = FrameEvaluation("s", 0, "shoe", 1, preds, counted=(0,))
    res = aggregate([fe])["shoe"]
    # 0.9: ignored; 0.8: TP; 0.7: duplicate of the ignored instance → FP → AP 1 (recall 1 at p 1)
    assert res.ap("iou3d", "ranked") == pytest.approx(1.0)
    # before one-to-one: 3 hits over 1 instance → 3.0. Per-frame files of older versions do
    # not record which instances count: at most num_instances of the matched ones do (here
    # the first, instance 0) — still <= 1
    old = FrameEvaluation("s", 0, "shoe", 1, preds)
    assert aggregate([old])["shoe"].ap("iou3d", "ranked") == pytest.approx(1.0)


def test_bundled_example_with_copies_never_exceeds_one():
    """The issue's case: 5 copies of each prediction scored up to 5.0 (mean 4.09)."""
    gt, pred = read_jsonl(EXAMPLE_GT), read_jsonl(EXAMPLE_PRED, "pred")
    copies = [
        FrameRecord(p.sequence_id, p.frame_id, p.objects * 5, p.camera, p.plane, p.category)
        for p in pred
    ]
    once = evaluate_records(gt, pred, ObjectronEvaluator())
    five = evaluate_records(gt, copies, ObjectronEvaluator())
    for metric in ("iou3d", "azimuth", "elevation", "error_2d", "add", "adds"):
        for c in five.categories:
            ranked = c.curves[metric].ranked
            assert np.all((ranked >= 0) & (ranked <= 1)), (metric, c.category, ranked)
            assert np.all(ranked <= once[c.category].curves[metric].ranked + 1e-12)
    assert five.ap("iou3d")["mean"] < once.ap("iou3d")["mean"] <= 1.0
    # the official variant is kept as the official code behaves: 5 copies give 5x the hits
    # (every copy hits, none is a duplicate there), so its recall exceeds 1 — and is flagged
    assert five.ap("iou3d", "official")["cup"] == pytest.approx(5.0)
    over = five.recall_over_one()
    assert {c for c, row in over.items() if "iou3d" in row} == {c.category for c in five.categories}
    assert over["cup"]["iou3d"] == pytest.approx(5.0)
    assert "WARNING official recall > 1 (bottle iou3d@0.5 " in summary_text(five)
    # without copies: at 0.5 IoU the recall stays <= 1, but a chair false positive matched to
    # the nearest chair is an elevation hit: official recall 10/9 at 10°
    assert once.recall_over_one() == {"chair": {"elevation": pytest.approx(10 / 9)}}
    assert "WARNING official recall > 1 (chair elevation@10 1.1111)" in summary_text(once)


# -- properties ----------------------------------------------------------------------------

_pred = st.tuples(
    st.floats(0.0, 1.0),  # score
    st.integers(-1, 2),  # gt index (-1 unmatched)
    st.floats(0.0, 1.0),  # iou
    st.floats(0.0, 60.0),  # azimuth error
)


@st.composite
def _frames(draw):
    frames = []
    for k in range(draw(st.integers(1, 4))):
        n_inst = draw(st.integers(1, 3))
        counted = tuple(sorted(draw(st.sets(st.integers(0, 2), min_size=n_inst, max_size=n_inst))))
        preds = tuple(
            PredictionErrors(
                s,
                g,
                iou3d=i,
                azimuth=a,
                elevation=a / 3,
                error_2d=i / 10,
                add=i,
                adds=i,
                diagonal=1.0,
            )
            if g >= 0
            else PredictionErrors(s)
            for s, g, i, a in draw(st.lists(_pred, max_size=6))
        )
        # counted=None: a per-frame file of an older version (which instances count unknown)
        known = draw(st.booleans())
        frames.append(FrameEvaluation("s", k, "cup", n_inst, preds, counted if known else None))
    return frames


def _ranked_curves(frames):
    res = aggregate(frames)["cup"]
    return {m: res.curves[m].ranked for m in METRICS}


@settings(max_examples=150, deadline=None)
@given(_frames(), st.data())
def test_ranked_ap_in_unit_interval_and_copies_never_raise_it(frames, data):
    base = _ranked_curves(frames)
    for m, curve in base.items():
        assert np.all((curve >= 0) & (curve <= 1 + 1e-12)), (m, curve)
    # append copies (same errors, same score) of some predictions to their frame
    copied = []
    for f in frames:
        extra = (
            data.draw(st.lists(st.sampled_from(f.predictions), max_size=4)) if f.predictions else []
        )
        copied.append(
            FrameEvaluation(
                f.sequence_id,
                f.frame_id,
                f.category,
                f.num_instances,
                f.predictions + tuple(extra),
                f.counted,
            )
        )
    after = _ranked_curves(copied)
    for m in base:
        assert np.all(after[m] <= base[m] + 1e-12), (m, base[m], after[m])


@settings(
    max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    st.lists(
        st.tuples(
            st.integers(0, 1),
            st.floats(0.05, 1.0),
            st.floats(-0.03, 0.03),
            st.floats(-0.6, 0.6),
            st.integers(1, 3),
        ),
        max_size=5,
    )
)
def test_evaluator_ranked_ap_bounded_and_duplicates_never_raise_it(helpers, spec):
    """End to end: perturbed copies of two shoes as predictions, each repeated 1-3 times."""
    shoes = [
        helpers.make_object("shoe", t_cv=(-0.15, 0.05, 1.2), yaw=0.3),
        helpers.make_object("shoe", t_cv=(0.15, 0.05, 1.25), yaw=1.2),
    ]
    gt = [helpers.frame(shoes)]
    preds, dups = [], []
    for which, score, dx, dyaw, repeat in spec:
        src = shoes[which]
        o = helpers.make_object("shoe", t_cv=(src.keypoints_3d[0, 0] + dx, 0.05, 1.2), yaw=dyaw)
        p = helpers.as_prediction(o, score)
        preds.append(p)
        dups += [p] * repeat
    ev = ObjectronEvaluator(rescale="none")
    once = evaluate_records(gt, [helpers.frame(preds)], ev)["shoe"]
    many = evaluate_records(gt, [helpers.frame(preds + dups)], ev)["shoe"]
    for m in ("iou3d", "azimuth", "elevation"):
        a, b = once.curves[m].ranked, many.curves[m].ranked
        assert np.all((a >= 0) & (a <= 1)) and np.all((b >= 0) & (b <= 1))
        assert np.all(b <= a + 1e-12), (m, a, b)
