"""Round trip of the raw form: annotations/…/j.pbdata + videos/…/j/video.MOV + geometry.pbdata."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from catpose.data import DataFormatError, read_samples, write_raw_sequence
from catpose.data.fixtures import assert_samples_close, make_fixture_sequence
from catpose.data.objectron_raw import iter_geometry, iter_raw_sequence, read_sequence_proto


def test_raw_roundtrip(tmp_path, cup_sequence):
    paths = write_raw_sequence(tmp_path, "cup", 1, 1, cup_sequence)
    assert paths.annotation == tmp_path / "annotations/cup/batch-1/1.pbdata"
    assert paths.video == tmp_path / "videos/cup/batch-1/1/video.MOV"
    assert paths.geometry.is_file()
    out = list(read_samples(tmp_path))
    assert len(out) == len(cup_sequence)
    for a, b in zip(cup_sequence, out, strict=True):
        assert_samples_close(a, b, raw=True)  # lossless h264 (libx264rgb): bit-exact frames
        assert [o.instance_id for o in b.objects] == [
            f"cup/batch-1/1/{o.object_id}" for o in b.objects
        ]
    assert all(o.mug and not o.symmetric for o in out[0].objects)  # odd seed: mugs


def test_raw_world_objects_and_geometry(tmp_path, cup_sequence):
    paths = write_raw_sequence(tmp_path, "cup", 1, 1, cup_sequence)
    seq = read_sequence_proto(paths.annotation)
    assert len(seq.objects) == 3 and len(seq.frame_annotations) == len(cup_sequence)
    # world box = rotation · (scale ⊙ unit keypoint) + translation, static across frames
    o = seq.objects[0]
    R = np.asarray(o.rotation).reshape(3, 3)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-6)
    geo = list(iter_geometry(paths.geometry))
    assert len(geo) == len(cup_sequence)
    T = np.asarray(geo[2].camera.transform).reshape(4, 4)
    np.testing.assert_allclose(T, cup_sequence[2].T_world_from_cam, atol=1e-5)
    V = np.asarray(geo[2].camera.view_matrix).reshape(4, 4)
    np.testing.assert_allclose(V @ T, np.eye(4), atol=1e-5)


def test_raw_without_camera_poses(tmp_path):
    """No T_world_from_cam: world = camera of frame 0, later poses keep object 0 static."""
    seq = [
        dataclasses.replace(s, T_world_from_cam=None)
        for s in make_fixture_sequence(
            4, 2, seed=2, categories=["bottle"], sequence_id="bottle/batch-1/0"
        )
    ]
    write_raw_sequence(tmp_path, "bottle", 1, 0, seq)
    out = list(read_samples(tmp_path))
    np.testing.assert_allclose(out[0].T_world_from_cam, np.eye(4), atol=1e-6)
    for a, b in zip(seq, out, strict=True):
        for oa, ob in zip(a.objects, b.objects, strict=True):
            np.testing.assert_allclose(ob.rotation_cv, oa.rotation_cv, atol=1e-5)
            np.testing.assert_allclose(ob.translation_cv, oa.translation_cv, atol=1e-5)
            assert ob.symmetric


def test_raw_mjpeg_codec(tmp_path):
    seq = make_fixture_sequence(3, 1, seed=4, categories=["shoe"], sequence_id="shoe/batch-1/0")
    write_raw_sequence(tmp_path, "shoe", 1, 0, seq, codec="mjpeg")
    for a, b in zip(seq, read_samples(tmp_path), strict=True):
        assert_samples_close(a, b, exact_image=False, raw=True)


def test_category_from_directory_wins(tmp_path):
    """Objectron's raw Object.category strings are sometimes wrong: the folder decides."""
    seq = make_fixture_sequence(2, 1, seed=0, categories=["book"], sequence_id="laptop/batch-1/0")
    paths = write_raw_sequence(tmp_path, "laptop", 1, 0, seq)
    assert read_sequence_proto(paths.annotation).objects[0].category == "book"
    assert {o.category for s in read_samples(tmp_path) for o in s.objects} == {"laptop"}


def test_video_shorter_than_annotations(tmp_path, cup_sequence):
    paths = write_raw_sequence(tmp_path, "cup", 1, 1, cup_sequence)
    short = write_raw_sequence(tmp_path / "short", "cup", 1, 1, cup_sequence[:3])
    paths.video.write_bytes(short.video.read_bytes())
    with pytest.raises(
        DataFormatError,
        match=r"1\.pbdata: frame annotation 3 \(frame_id 3\): .*video.MOV: video has only 3 frames, frame 3 is annotated",
    ):
        list(iter_raw_sequence(paths.annotation))
    from catpose.data import ReadStats

    st = ReadStats()
    assert len(list(read_samples(paths.annotation, skip_bad=True, stats=st))) == 3
    assert st.skipped == 2


def test_wrong_proto_and_missing_video(tmp_path, cup_sequence):
    paths = write_raw_sequence(tmp_path, "cup", 1, 1, cup_sequence)
    paths.annotation.write_bytes(b"\xff\xff\xff garbage")
    with pytest.raises(
        DataFormatError, match=r"1\.pbdata: does not parse as an Objectron Sequence"
    ):
        list(read_samples(paths.annotation))
    paths = write_raw_sequence(tmp_path, "cup", 1, 2, cup_sequence)
    paths.video.unlink()
    with pytest.raises(
        DataFormatError, match=r"2\.pbdata: frame annotation 0 .*video file not found"
    ):
        list(read_samples(paths.annotation))


def test_truncated_geometry(tmp_path, cup_sequence):
    paths = write_raw_sequence(tmp_path, "cup", 1, 1, cup_sequence)
    data = paths.geometry.read_bytes()
    paths.geometry.write_bytes(data[:-5])
    with pytest.raises(
        DataFormatError, match=r"geometry.pbdata: frame 4 at byte \d+: truncated ARFrame"
    ):
        list(iter_geometry(paths.geometry))
