from __future__ import annotations

import numpy as np

from catpose.data import export_gt_jsonl, write_example_shard
from catpose.evaluation.formats import read_jsonl


def test_export_gt_jsonl_roundtrip(tmp_path, frames):
    shard = tmp_path / "cup_test-00000-of-00001"
    write_example_shard(shard, frames)
    out = tmp_path / "gt.jsonl"
    assert export_gt_jsonl(shard, out) == len(frames)
    recs = read_jsonl(out)
    assert len(recs) == len(frames)
    for r, s in zip(recs, frames, strict=True):
        d = r.to_json()
        assert (d["sequence_id"], d["frame_id"]) == (s.sequence_id, s.frame_id)
        assert d["image_size"] == [48, 64]
        assert d["plane"] is not None
        for o, a in zip(d["objects"], s.objects, strict=True):
            assert o["category"] == a.category
            assert o.get("symmetric", False) == a.symmetric
            np.testing.assert_allclose(o["keypoints_3d"], a.keypoints_3d_gl, atol=1e-5)
