"""AP on hand-computed cases: official (image order) vs ranked (confidence order)."""

from __future__ import annotations

import numpy as np
import pytest

from catpose.evaluation.ap import official_ap, ranked_ap, voc_ap
from catpose.evaluation.results import FrameEvaluation, PredictionErrors, aggregate


def test_voc_ap_hand_computed():
    # recall 0.5 @ precision 1, then recall 1 @ precision 0.5 → 0.5·1 + 0.5·0.5
    assert voc_ap(np.array([0.5, 1.0]), np.array([1.0, 0.5])) == pytest.approx(0.75)
    # precision is made monotone from the right: the dip to 0.5 is lifted to 2/3
    r = np.array([0.25, 0.25, 0.5, 0.75])
    p = np.array([1.0, 0.5, 2 / 3, 0.75])
    assert voc_ap(r, p) == pytest.approx(0.25 * 1 + 0.25 * 0.75 + 0.25 * 0.75)
    assert voc_ap(np.zeros(0), np.zeros(0)) == 0.0


def test_official_depends_on_image_order():
    # two images with one instance each: A has a hit, B a miss
    hit, miss = np.array([[1.0]]), np.array([[0.0]])
    a_then_b = official_ap(np.vstack([hit, miss]), np.vstack([miss, hit]), 2)
    b_then_a = official_ap(np.vstack([miss, hit]), np.vstack([hit, miss]), 2)
    assert a_then_b[0] == pytest.approx(0.5)  # recall .5 @ precision 1
    assert b_then_a[0] == pytest.approx(0.25)  # recall .5 reached only @ precision .5


def test_official_accumulates_per_image_not_per_prediction():
    # one image, 2 instances, predictions hit + miss: a single point (recall .5, precision .5)
    assert official_ap(np.array([[1.0]]), np.array([[1.0]]), 2)[0] == pytest.approx(0.25)
    # ranked: the hit (higher score) comes first → recall .5 @ precision 1
    assert ranked_ap(np.array([[True], [False]]), np.array([0.9, 0.1]), 2)[0] == pytest.approx(0.5)


def test_official_recall_exceeds_one_but_ranked_is_one_to_one():
    # one instance, two predictions that both hit it. Official (kept as the official code
    # behaves): recall 2, AP 2 (not capped). Ranked: the second hit is a duplicate, a false
    # positive: recall 1 reached at precision 1 → AP 1.
    assert official_ap(np.array([[2.0]]), np.array([[0.0]]), 1)[0] == pytest.approx(2.0)
    hits, scores = np.array([[True], [True]]), np.array([0.9, 0.8])
    assert ranked_ap(hits, scores, 1, instances=np.array([0, 0]))[0] == pytest.approx(1.0)
    # without instance ids every prediction is its own instance: more TPs than instances
    with pytest.raises(ValueError, match="2 true positives but 1 instances"):
        ranked_ap(hits, scores, 1)


def test_ranked_differs_from_official_on_crafted_case():
    # image A: a miss with score 0.1; image B: a hit with score 0.9
    frames = [
        FrameEvaluation("s", 0, "shoe", 1, (PredictionErrors(0.1, 0, iou3d=0.2, diagonal=1.0),)),
        FrameEvaluation("s", 1, "shoe", 1, (PredictionErrors(0.9, 0, iou3d=0.8, diagonal=1.0),)),
    ]
    res = aggregate(frames)["shoe"]
    assert res.ap("iou3d", "official") == pytest.approx(0.25)
    assert res.ap("iou3d", "ranked") == pytest.approx(0.5)


def test_ties_count_as_hits():
    # IoU exactly 0.5 hits at 0.5; azimuth exactly 15° hits at 15°; elevation 10.0 at 10°
    p = PredictionErrors(
        0.9,
        0,
        iou3d=0.5,
        error_2d=0.05,
        azimuth=15.0,
        elevation=10.0,
        add=0.1,
        adds=0.1,
        diagonal=1.0,
    )
    res = aggregate([FrameEvaluation("s", 0, "cup", 1, (p,))])["cup"]
    for metric in ("iou3d", "error_2d", "azimuth", "elevation", "add", "adds"):
        for variant in ("official", "ranked"):
            assert res.ap(metric, variant) == pytest.approx(1.0), (metric, variant)
    # just past the threshold: a miss
    q = PredictionErrors(0.9, 0, iou3d=0.4999, azimuth=15.0001, diagonal=1.0)
    res = aggregate([FrameEvaluation("s", 0, "cup", 1, (q,))])["cup"]
    assert res.ap("iou3d") == 0.0 and res.ap("azimuth") == 0.0


def test_unmatched_frames_skipped_by_official_but_count_for_ranked():
    good = PredictionErrors(0.9, 0, iou3d=0.9, diagonal=1.0)
    frames = [
        FrameEvaluation("s", 0, "cup", 1, (good,)),
        FrameEvaluation("s", 1, "cup", 1, ()),  # object missed
        FrameEvaluation("s", 2, "cup", 1, (PredictionErrors(0.8),)),  # only an unmatched prediction
    ]
    res = aggregate(frames)["cup"]
    assert res.num_instances == 3 and res.num_instances_official == 1
    assert res.ap("iou3d", "official") == pytest.approx(1.0)
    assert res.ap("iou3d", "ranked") == pytest.approx(1 / 3)


def test_unmatched_predictions_miss_everywhere():
    res = aggregate([FrameEvaluation("s", 0, "cup", 1, (PredictionErrors(0.9),))])["cup"]
    assert np.all(res.curves["iou3d"].ranked == 0)
    assert np.all(res.curves["iou3d"].official == 0)
    assert np.isnan(res.means["iou3d"])


def test_ap_input_checks():
    with pytest.raises(ValueError, match="expected"):
        ranked_ap(np.zeros((3, 2), bool), np.zeros(2), 1)
    with pytest.raises(ValueError, match="shape"):
        official_ap(np.zeros((2, 3)), np.zeros((3, 3)), 1)
    assert np.isnan(ranked_ap(np.zeros((0, 2), bool), np.zeros(0), 0)).all()


def _loop_voc(recall, precision):
    """Plain-loop VOC AP written from the description in objectron/dataset/metrics.py."""
    r = [0.0, *recall, 1.0]
    p = [0.0, *precision, 0.0]
    for i in range(len(p) - 2, -1, -1):
        p[i] = max(p[i], p[i + 1])
    return sum((r[i] - r[i - 1]) * p[i] for i in range(1, len(r)) if r[i] != r[i - 1])


def test_vectorised_ap_equals_plain_loops_on_random_data():
    rng = np.random.default_rng(1)
    for _ in range(20):
        m, t = rng.integers(1, 12), 5
        hits = rng.integers(0, 3, (m, t)).astype(float)
        misses = rng.integers(0, 3, (m, t)).astype(float)
        n = int(rng.integers(1, 15))
        got = official_ap(hits, misses, n)
        for j in range(t):
            tp, fp = np.cumsum(hits[:, j]), np.cumsum(misses[:, j])
            prec = [a / (a + b) if a + b else 0.0 for a, b in zip(tp, fp, strict=True)]
            assert got[j] == pytest.approx(_loop_voc(list(tp / n), prec))
        p = int(rng.integers(1, 30))
        h = rng.random((p, t)) < 0.5
        s = rng.random(p)
        inst = rng.integers(-1, 8, p)  # 8 instances; -1 = unmatched
        h[inst < 0] = False
        counted = rng.random(8) < 0.8
        got = ranked_ap(h, s, 8, inst, np.where(inst >= 0, counted[inst], True))
        order = sorted(range(p), key=lambda i: -s[i])
        for j in range(t):
            taken, tp, fp = set(), [], []
            for i in order:  # COCO's greedy loop: the first hit takes the instance
                first = h[i, j] and inst[i] not in taken
                if first:
                    taken.add(inst[i])
                tp.append(first and counted[inst[i]])
                fp.append(not first)
            tp, fp = np.cumsum(tp), np.cumsum(fp)
            prec = [a / (a + b) if a + b else 0.0 for a, b in zip(tp, fp, strict=True)]
            assert got[j] == pytest.approx(_loop_voc(list(tp / 8), prec))


def test_ranked_ap_ignores_image_order():
    rng = np.random.default_rng(2)
    h = rng.random((25, 3)) < 0.6
    s = rng.random(25)
    perm = rng.permutation(25)
    np.testing.assert_allclose(ranked_ap(h, s, 20), ranked_ap(h[perm], s[perm], 20))
