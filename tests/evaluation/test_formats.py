"""JSON Lines records: round trip, converters, and error messages naming file, line and field."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from catpose.evaluation.formats import (
    FrameRecord,
    frame_record_from_poses,
    frame_record_from_sample,
    read_jsonl,
    write_jsonl,
)
from catpose.geometry.camera import Camera, gl_to_cv
from catpose.structures import ObjectAnnotation, ObjectPose, Plane, Sample

#: A 0.1 x 0.2 x 0.1 box 1 m in front of the camera: centre, then corners in Objectron order.
_BOX_3D = [[0.0, 0.0, -1.0]] + [
    [0.05 * (1 if k & 4 else -1), 0.1 * (1 if k & 2 else -1), -1.0 + 0.05 * (1 if k & 1 else -1)]
    for k in range(8)
]


def _gt_line(**over) -> dict:
    obj = {
        "category": "cup",
        "keypoints_2d": [[1.0 * i, 2.0 * i] for i in range(9)],
        "keypoints_3d": _BOX_3D,
        "scale": [0.1, 0.2, 0.1],
        "visibility": 0.8,
    }
    line = {
        "sequence_id": "cup/batch-1/2",
        "frame_id": 3,
        "intrinsics": {"fx": 500.0, "fy": 500.0, "cx": 240.0, "cy": 320.0},
        "image_size": [480, 640],
        "plane": {"center": [0, 0, -1], "normal": [0, 2, 0]},
        "objects": [obj],
    }
    for key, value in over.items():
        if key.startswith("obj_"):
            if value is None:
                obj.pop(key[4:])
            else:
                obj[key[4:]] = value
        elif value is None:
            line.pop(key)
        else:
            line[key] = value
    return line


def _write(tmp_path, *lines, name="gt.jsonl"):
    p = tmp_path / name
    p.write_text("\n".join(x if isinstance(x, str) else json.dumps(x) for x in lines) + "\n")
    return p


def test_round_trip(tmp_path):
    p = _write(tmp_path, _gt_line(), _gt_line(frame_id=4))
    recs = read_jsonl(p)
    assert [r.key for r in recs] == [("cup/batch-1/2", 3), ("cup/batch-1/2", 4)]
    r = recs[0]
    assert r.camera == Camera(500, 500, 240, 320, 480, 640)
    np.testing.assert_allclose(r.plane.normal_gl, [0, 1, 0])
    assert r.objects[0].keypoints_2d.shape == (9, 2) and r.objects[0].visibility == 0.8
    q = tmp_path / "again.jsonl"
    assert write_jsonl(q, recs) == 2
    again = read_jsonl(q)
    np.testing.assert_allclose(again[1].objects[0].keypoints_3d, r.objects[0].keypoints_3d)
    assert again[0].to_json() == r.to_json()


def test_prediction_requires_score_but_not_camera(tmp_path):
    line = _gt_line(
        intrinsics=None,
        image_size=None,
        plane=None,
        obj_visibility=None,
        obj_scale=None,
        obj_score=0.7,
    )
    (rec,) = read_jsonl(_write(tmp_path, line, name="pred.jsonl"), kind="pred")
    assert rec.camera is None and rec.objects[0].score == 0.7 and rec.objects[0].scale is None
    line = _gt_line(intrinsics=None, image_size=None)
    p = _write(tmp_path, line, name="pred2.jsonl")
    with pytest.raises(ValueError, match=r"pred2\.jsonl:1: field 'objects\[0\]\.score': missing"):
        read_jsonl(p, kind="pred")


@pytest.mark.parametrize(
    "override, message",
    [
        (
            {"obj_keypoints_2d": [[0, 0]] * 8},
            r"field 'objects\[0\]\.keypoints_2d': expected 9x2 numbers, got shape \(8, 2\)",
        ),
        (
            {"obj_keypoints_3d": [["a", 0, 0]] * 9},
            r"field 'objects\[0\]\.keypoints_3d': expected 9x3 numbers, got",
        ),
        (
            {"obj_keypoints_2d": [[0, float("nan")]] * 9},
            r"field 'objects\[0\]\.keypoints_2d': expected 9x2 numbers, got non-finite",
        ),
        (
            {"obj_scale": None},
            r"field 'objects\[0\]\.scale': missing \(required in ground-truth files\)",
        ),
        (
            {"obj_scale": [0.1, -0.2, 0.1]},
            r"field 'objects\[0\]\.scale': expected 3 positive numbers",
        ),
        (
            {"obj_visibility": 1.5},
            r"field 'objects\[0\]\.visibility': expected a number in \[0.0, 1.0\]",
        ),
        ({"obj_category": None}, r"field 'objects\[0\]\.category': missing"),
        ({"intrinsics": None}, r"field 'intrinsics': missing"),
        ({"intrinsics": {"fx": 1, "fy": 1, "cx": 1}}, r"field 'intrinsics\.cy': missing"),
        ({"image_size": [480]}, r"field 'image_size': expected \[width, height\]"),
        ({"frame_id": "7"}, r"field 'frame_id': expected an integer"),
        ({"sequence_id": None}, r"field 'sequence_id': missing"),
        ({"objects": {}}, r"field 'objects': expected a list"),
        (
            {"plane": {"center": [0, 0, 0], "normal": [0, 0, 0]}},
            r"field 'plane\.normal': expected a non-zero vector",
        ),
    ],
)
def test_malformed_line_names_file_line_and_field(tmp_path, override, message):
    p = _write(tmp_path, _gt_line(), _gt_line(**({"frame_id": 9} | override)))
    with pytest.raises(ValueError, match=f"^{p}:2: {message}"):
        read_jsonl(p)


def test_bad_json_and_duplicates_and_missing_file(tmp_path):
    p = _write(tmp_path, _gt_line(), "", '{"sequence_id": "x", ')
    with pytest.raises(ValueError, match=rf"^{p}:3: invalid JSON"):
        read_jsonl(p)
    p = _write(tmp_path, _gt_line(), _gt_line(), name="dup.jsonl")
    with pytest.raises(
        ValueError, match=r"dup\.jsonl:2: frame \('cup/batch-1/2', 3\) already given on line 1"
    ):
        read_jsonl(p)
    p = _write(tmp_path, "[1, 2]", name="arr.jsonl")
    with pytest.raises(ValueError, match=r"arr\.jsonl:1: .*expected a JSON object"):
        read_jsonl(p)
    with pytest.raises(FileNotFoundError, match="nope.jsonl"):
        read_jsonl(tmp_path / "nope.jsonl")


def _sample() -> Sample:
    cam = Camera(500.0, 500.0, 240.0, 320.0, 480, 640)
    ann = ObjectAnnotation.from_pose(
        "cup",
        np.eye(3),
        np.array([0.0, 0.0, 1.0]),
        np.array([0.1, 0.12, 0.1]),
        cam,
        visibility=0.7,
        symmetric=True,
        mug=True,
    )
    plane = Plane(np.array([0.0, 0.06, -1.0]), np.array([0.0, 1.0, 0.0]))
    return Sample(np.zeros((640, 480, 3), np.uint8), cam, (ann,), plane, "cup/b/1", 5)


def test_frame_record_from_sample():
    s = _sample()
    r = frame_record_from_sample(s)
    assert r.key == ("cup/b/1", 5) and r.category == "cup" and r.camera == s.camera
    o = r.objects[0]
    np.testing.assert_allclose(o.keypoints_3d, s.objects[0].keypoints_3d_gl)
    assert o.keypoints_3d[0, 2] < 0  # Objectron frame: in front is z < 0
    assert o.symmetric is False  # a mug is not symmetric
    assert o.visibility == 0.7
    assert FrameRecord.from_json(json.loads(json.dumps(r.to_json()))).objects[0].category == "cup"


def test_frame_record_from_poses_converts_cv_to_gl():
    s = _sample()
    a = s.objects[0]
    kp_cv = a.keypoints_3d_cv / 0.12
    pose = ObjectPose(
        "cup",
        0.8,
        a.rotation_cv,
        a.translation_cv / 0.12,
        a.scale / 0.12,
        a.scale / 0.12,
        a.keypoints_2d,
        kp_cv,
        scale_source="none",
    )
    r = frame_record_from_poses(s, [pose])
    o = r.objects[0]
    np.testing.assert_allclose(gl_to_cv(o.keypoints_3d), kp_cv)
    assert o.score == 0.8 and o.scale_source == "none"
    assert r.key == (s.sequence_id, s.frame_id)
    line = json.dumps(r.to_json())
    again = FrameRecord.from_json(json.loads(line), kind="pred")
    np.testing.assert_allclose(again.objects[0].keypoints_3d, o.keypoints_3d, atol=1e-6)


@pytest.mark.parametrize(
    "keypoints_3d, message",
    [
        ([[0.0, 0.0, -1.0]] * 9, "volume 0"),  # all corners at one point
        ([[0.1 * i, 0.0, -1.0] for i in range(9)], "volume 0"),  # corners on a line
        ([p[:2] + [-1.0] for p in _BOX_3D], "volume 0"),  # flat: every corner at z = -1
    ],
)
def test_zero_volume_ground_truth_box_is_an_error_with_file_and_line(
    tmp_path, keypoints_3d, message
):
    p = _write(tmp_path, _gt_line(), _gt_line(frame_id=9, obj_keypoints_3d=keypoints_3d))
    with pytest.raises(
        ValueError,
        match=rf"^{p}:2: field 'objects\[0\]\.keypoints_3d': expected a box of positive "
        rf"volume, got {message}",
    ):
        read_jsonl(p)
    # a prediction may be degenerate (it just scores IoU 0)
    pred = _gt_line(frame_id=9, obj_keypoints_3d=keypoints_3d, obj_score=0.5)
    assert len(read_jsonl(_write(tmp_path, pred, name="pred.jsonl"), kind="pred")) == 1


def test_non_finite_ground_truth_box_is_an_error_with_file_and_line(tmp_path):
    box = [list(p) for p in _BOX_3D]
    box[4][1] = float("inf")
    p = _write(tmp_path, _gt_line(obj_keypoints_3d=box))  # json writes Infinity
    with pytest.raises(
        ValueError, match=rf"^{p}:1: field 'objects\[0\]\.keypoints_3d': .*non-finite"
    ):
        read_jsonl(p)


def test_empty_prediction_file_warns_naming_it(tmp_path, caplog):
    empty = tmp_path / "empty_pred.jsonl"
    empty.write_text("\n")
    with caplog.at_level("WARNING", logger="catpose.evaluation.formats"):
        assert read_jsonl(empty, kind="pred") == []
    assert f"{empty}: the prediction file is empty" in caplog.text
    caplog.clear()
    line = _gt_line(intrinsics=None, image_size=None, objects=[])
    nothing = _write(tmp_path, line, name="nothing.jsonl")
    with caplog.at_level("WARNING", logger="catpose.evaluation.formats"):
        assert len(read_jsonl(nothing, kind="pred")) == 1
    assert f"{nothing}: the prediction file has 1 frames but no predicted object" in caplog.text
    caplog.clear()
    with caplog.at_level("WARNING", logger="catpose.evaluation.formats"):
        read_jsonl(_write(tmp_path, _gt_line(obj_score=0.5), name="ok.jsonl"), kind="pred")
    assert caplog.text == ""


def test_unknown_extra_fields_are_accepted(tmp_path):
    # e.g. the prediction lines' `file` and the objects' `subclass` written by `catpose predict`
    line = _gt_line(file="images/a.png", obj_score=0.5, obj_subclass="mug", obj_extra={"x": 1})
    (rec,) = read_jsonl(_write(tmp_path, line, name="pred.jsonl"), kind="pred")
    assert rec.objects[0].score == 0.5


def test_frame_record_from_sample_writes_the_symmetry_it_knows():
    s = _sample()
    plain = replace(s.objects[0], mug=False, symmetric=True)
    asym = replace(s.objects[0], category="bottle", mug=False, symmetric=False)
    r = frame_record_from_sample(replace(s, objects=(s.objects[0], plain, asym)))
    # mug → false; symmetric cup → true; a bottle not symmetric → false (was: omitted, so the
    # category default made it symmetric)
    assert [o.symmetric for o in r.objects] == [False, True, False]
