"""Temporal metrics on hand-built sequences with known jitter, id switches and fragmentations."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from catpose.evaluation.formats import ObjectRecord, frame_record_from_sample
from catpose.evaluation.temporal import temporal_metrics_from_files
from catpose.geometry.camera import Camera
from catpose.structures import ObjectAnnotation, Sample

CAM = Camera(200.0, 200.0, 80.0, 60.0, 160, 120)
R0 = Rotation.from_euler("xyz", (20, 30, 0), degrees=True)


def _ann(rot: Rotation, t=(0.0, 0.0, 2.0), category="shoe"):
    # the ground truth says which objects are symmetric (a cup without a handle is)
    return ObjectAnnotation.from_pose(category, rot.as_matrix(), np.array(t), np.array([0.3, 0.3, 0.6]), CAM,
                                      symmetric=category in ("bottle", "cup"))


def _write(tmp_path, gt_rows, pred_rows):
    """gt_rows / pred_rows: per frame a list of (annotation, id, dx_px); None = no object."""
    gt_lines, pred_lines = [], []
    for f, (g, p) in enumerate(zip(gt_rows, pred_rows, strict=True)):
        s = Sample(np.zeros((120, 160, 3), np.uint8), CAM, tuple(a for a, _, _ in g), sequence_id="s", frame_id=f)
        d = frame_record_from_sample(s).to_json()
        for o, (_, oid, _) in zip(d["objects"], g, strict=True):
            o["object_id"] = oid
        gt_lines.append(d)
        objs = []
        for a, tid, dx in p:
            rec = ObjectRecord(a.category, a.keypoints_2d + np.array([dx, 0.0]), a.keypoints_3d_gl, score=0.9)
            objs.append({**rec.to_json(), "track_id": tid})
        pred_lines.append({"sequence_id": "s", "frame_id": f, "objects": objs})
    for name, lines in (("gt", gt_lines), ("pred", pred_lines)):
        (tmp_path / f"{name}.jsonl").write_text("".join(json.dumps(x) + "\n" for x in lines))
    return tmp_path / "gt.jsonl", tmp_path / "pred.jsonl"


def test_jitter_of_a_wobbling_estimate_of_a_still_object(tmp_path):
    still = _ann(R0)
    wobble = [_ann(Rotation.from_euler("x", 2 * (-1) ** f, degrees=True) * R0) for f in range(6)]
    gt = [[(still, 0, 0.0)] for _ in range(6)]
    pred = [[(wobble[f], 7, (-1) ** f * 1.0)] for f in range(6)]
    r = temporal_metrics_from_files(*_write(tmp_path, gt, pred))
    assert r.steps == 5 and r.frames == 6 and r.matched_object_frames == 6
    assert r.rot_change_gt_deg == pytest.approx(0.0, abs=1e-4)
    assert r.jitter_rot_deg == pytest.approx(4.0, abs=1e-3)  # ±2° about x: 4° per frame
    assert r.motion_error_rot_deg == pytest.approx(4.0, abs=1e-3)
    # corners: the rotation wobble plus ±1 px shifts; the shifts alone would give exactly 2 px
    assert r.jitter_2d_px > 2.0
    assert r.id_switches == 0 and r.fragmentations == 0 and r.tracks == 1


def test_a_perfect_tracker_of_a_moving_object_has_zero_jitter(tmp_path):
    moving = [_ann(Rotation.from_euler("y", 3 * f, degrees=True) * R0, t=(0.02 * f, 0.0, 2.0)) for f in range(5)]
    gt = [[(moving[f], 0, 0.0)] for f in range(5)]
    r = temporal_metrics_from_files(*_write(tmp_path, gt, gt))
    assert r.rot_change_gt_deg == pytest.approx(3.0, abs=1e-3)
    assert r.jitter_rot_deg == pytest.approx(0.0, abs=1e-6)
    assert r.jitter_2d_px == pytest.approx(0.0, abs=1e-3) and r.motion_error_2d_px < 1e-3
    assert r.corner_change_gt_px > 1.0


def test_symmetric_objects_ignore_spin_about_up(tmp_path):
    still = _ann(R0, category="cup")
    spun = [_ann(R0 * Rotation.from_euler("y", 40 * f, degrees=True), category="cup") for f in range(4)]
    gt = [[(still, 0, 0.0)] for _ in range(4)]
    pred = [[(spun[f], 1, 0.0)] for f in range(4)]
    r = temporal_metrics_from_files(*_write(tmp_path, gt, pred))
    assert r.jitter_rot_deg == pytest.approx(0.0, abs=1e-4)


def test_id_switches_and_fragmentations(tmp_path):
    a, b = _ann(R0, t=(-0.3, 0.0, 2.0)), _ann(R0, t=(0.3, 0.0, 2.0))
    gt = [[(a, 0, 0.0), (b, 1, 0.0)] for _ in range(6)]
    pred = [
        [(a, 1, 0.0), (b, 2, 0.0)],
        [(a, 1, 0.0), (b, 2, 0.0)],
        [(a, 3, 0.0), (b, 2, 0.0)],  # a: new id → switch
        [(b, 2, 0.0)],  # a missed
        [(a, 3, 0.0), (b, 2, 0.0)],  # a back → fragmentation, same id: no switch
        [(a, 3, 0.0), (b, 2, 40.0)],  # b 40 px off: beyond the gate, unmatched
    ]
    r = temporal_metrics_from_files(*_write(tmp_path, gt, pred))
    assert r.id_switches == 1 and r.fragmentations == 1
    assert r.gt_object_frames == 12 and r.matched_object_frames == 10
    assert r.id_switches_per_100 == pytest.approx(100 / 12)
    assert r.tracks == 3
    # jitter steps only on the same track in consecutive frames: a 0→1, 4→5; b 0→1 .. 3→4
    assert r.steps == 2 + 4


def test_missing_track_id_is_a_clear_error(tmp_path):
    gt = [[(_ann(R0), 0, 0.0)]]
    g, p = _write(tmp_path, gt, gt)
    lines = [json.loads(s) for s in p.read_text().splitlines()]
    del lines[0]["objects"][0]["track_id"]
    p.write_text(json.dumps(lines[0]) + "\n")
    with pytest.raises(ValueError, match=r"pred.jsonl:1: field 'objects\[0\].track_id': missing"):
        temporal_metrics_from_files(g, p)
