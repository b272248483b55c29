"""The bundled example is what make_example generates, small, and readable."""

from __future__ import annotations

import numpy as np

from catpose.evaluation.examples import EXAMPLE_GT, EXAMPLE_PRED
from catpose.evaluation.examples.make_example import make_example
from catpose.evaluation.formats import read_jsonl


def test_bundled_example_matches_generator():
    gt, pred = read_jsonl(EXAMPLE_GT, "gt"), read_jsonl(EXAMPLE_PRED, "pred")
    new_gt, new_pred = make_example()
    assert [r.key for r in gt] == [r.key for r in new_gt] == [r.key for r in pred]
    assert 20 <= len(gt) <= 50
    for a, b in zip(gt + pred, new_gt + new_pred, strict=True):
        assert len(a.objects) == len(b.objects)
        for oa, ob in zip(a.objects, b.objects, strict=True):
            np.testing.assert_allclose(oa.keypoints_3d, ob.keypoints_3d, atol=1e-6)
            np.testing.assert_allclose(oa.keypoints_2d, ob.keypoints_2d, atol=1e-3)
    assert EXAMPLE_GT.stat().st_size + EXAMPLE_PRED.stat().st_size < 200_000
    cats = {o.category for r in gt for o in r.objects}
    assert cats == {"bottle", "chair", "cup", "shoe"}
    assert any(o.visibility < 0.1 for r in gt for o in r.objects)
    assert all(o.scale_source == "none" for r in pred for o in r.objects)
    # some predictions are of a category the frame does not show (false positives on a
    # negative frame), and every GT object says whether it is symmetric
    shown = {r.key: {o.category for o in r.objects} for r in gt}
    assert sum(o.category not in shown[r.key] for r in pred for o in r.objects) >= 3
    assert all(o.symmetric is not None for r in gt for o in r.objects)
