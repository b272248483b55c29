"""Round trips of the two record forms (tf.train.Example / SequenceExample shards)."""

from __future__ import annotations

import numpy as np
import pytest

from catpose.data import (
    DataFormatError,
    ReadStats,
    iter_example_shard,
    iter_sequence_shard,
    iter_sequences,
    read_samples,
    write_example_shard,
    write_sequence_shard,
)
from catpose.data.fixtures import assert_samples_close, fixture_camera, make_fixture_sequence
from catpose.data.objectron_records import encode_example, frame_features
from catpose.data.proto import example_pb2
from catpose.geometry.camera import Camera, arkit_projection_matrix


def test_example_shard_roundtrip(tmp_path, frames):
    path = tmp_path / "records_shuffled" / "cup" / "cup_train-00000-of-00001"
    assert write_example_shard(path, frames) == len(frames)
    assert not path.with_name(path.name + ".tmp").exists()
    out = list(iter_example_shard(path))
    assert len(out) == len(frames)
    for a, b in zip(frames, out, strict=True):
        assert_samples_close(a, b)
    # multi-object frames, symmetric classes and mugs are all in the fixture
    cats = {o.category for s in out for o in s.objects}
    assert {"cup", "bottle"} <= cats
    assert any(o.symmetric for s in out for o in s.objects)
    assert any(o.mug and not o.symmetric for s in out for o in s.objects)
    assert all(len(s.objects) == 3 for s in out)


def test_sequence_shard_roundtrip(tmp_path, sequences):
    path = tmp_path / "sequences" / "cup" / "cup_test-00000-of-00001"
    assert write_sequence_shard(path, sequences) == sum(len(s) for s in sequences)
    videos = list(iter_sequences(path))
    assert [len(v) for v in videos] == [len(s) for s in sequences]
    for seq, video in zip(sequences, videos, strict=True):
        for a, b in zip(seq, video, strict=True):
            assert_samples_close(a, b)
    assert len(list(iter_sequence_shard(path))) == sum(len(s) for s in sequences)


def test_jpeg_roundtrip(tmp_path, frames):
    path = tmp_path / "x-00000-of-00001"
    write_example_shard(path, frames[:3], image_format="jpeg")
    for a, b in zip(frames[:3], read_samples(path), strict=True):
        assert_samples_close(a, b, exact_image=False)


@pytest.mark.parametrize("size", [(48, 64), (480, 640), (64, 48), (50, 50)])
def test_intrinsics_conversion_portrait_and_landscape(tmp_path, size):
    """Stored landscape K converts back to the portrait OpenCV K for any image shape."""
    seq = make_fixture_sequence(1, 2, seed=3, size=size)
    path = tmp_path / "s-00000-of-00001"
    write_example_shard(path, seq)
    (b,) = list(read_samples(path))
    assert_samples_close(seq[0], b)
    K = np.asarray(frame_features(seq[0])["camera/intrinsics"][1]).reshape(3, 3)
    cam = seq[0].camera
    f = 1440 / cam.width
    # landscape sensor: focal lengths swapped, principal point swapped with the short axis
    # mirrored and ARKit's half pixel (docs/conventions.md, "arkit")
    np.testing.assert_allclose(K[0, 0], cam.fy * f)
    np.testing.assert_allclose(K[1, 1], cam.fx * f)
    np.testing.assert_allclose(K[0, 2], cam.cy * f - 0.5)
    np.testing.assert_allclose(K[1, 2], 1440 - 0.5 - cam.cx * f)
    # the stored P is the one ARKit builds from the stored K: K and P agree
    P = np.asarray(frame_features(seq[0])["camera/projection"][1]).reshape(4, 4)
    np.testing.assert_allclose(P, arkit_projection_matrix(K, (cam.height * f, 1440)), atol=1e-12)
    if size == (480, 640):  # Objectron's record frames: the same as Camera.from_objectron
        ref = Camera.from_objectron(K, 480, 640)
        np.testing.assert_allclose(ref.K, b.camera.K, rtol=1e-6)


def test_objectron_record_values_read_directly():
    """A hand-built Example with Objectron's values (1920x1440 sensor K, 480x640 frame)."""
    cam = fixture_camera((480, 640))
    seq = make_fixture_sequence(1, 1, seed=2, camera=cam)
    ex = example_pb2.Example.FromString(encode_example(seq[0]))
    feats = ex.features.feature
    assert feats["image/width"].int64_list.value[0] == 480
    assert feats["point_num"].int64_list.value[:] == [9]
    assert len(feats["point_2d"].float_list.value) == 27
    assert len(feats["camera/projection"].float_list.value) == 16
    # projection with Objectron's own matrices (conventions.md): column/row from swapped ndc
    P = np.asarray(feats["camera/projection"].float_list.value).reshape(4, 4)
    X = np.asarray(feats["point_3d"].float_list.value).reshape(9, 3)
    clip = np.concatenate([X, np.ones((9, 1))], 1) @ P.T
    ndc = clip[:, :3] / clip[:, 3:]
    col, row = (1 + ndc[:, 1]) / 2 * 480, (1 + ndc[:, 0]) / 2 * 640
    p2 = np.asarray(feats["point_2d"].float_list.value).reshape(9, 3)
    np.testing.assert_allclose(col, p2[:, 0] * 480, atol=1e-2)
    np.testing.assert_allclose(row, p2[:, 1] * 640, atol=1e-2)


def test_missing_optional_pose_features_are_fitted(tmp_path):
    """Without object/orientation|translation|scale the pose is fitted to point_3d."""
    seq = make_fixture_sequence(1, 2, seed=4)
    ex = example_pb2.Example.FromString(encode_example(seq[0]))
    for name in (
        "object/orientation",
        "object/translation",
        "object/scale",
        "object/mug",
        "object/id",
    ):
        del ex.features.feature[name]
    from catpose.data.objectron_records import decode_example

    b = decode_example(ex.SerializeToString(), "test")
    for oa, ob in zip(seq[0].objects, b.objects, strict=True):
        np.testing.assert_allclose(ob.rotation_cv, oa.rotation_cv, atol=1e-5)
        np.testing.assert_allclose(ob.translation_cv, oa.translation_cv, atol=1e-5)
        np.testing.assert_allclose(ob.scale, oa.scale, atol=1e-5)


def test_column_major_orientation_is_detected():
    seq = make_fixture_sequence(1, 1, seed=5)
    ex = example_pb2.Example.FromString(encode_example(seq[0]))
    R = np.asarray(ex.features.feature["object/orientation"].float_list.value).reshape(3, 3)
    del ex.features.feature["object/orientation"].float_list.value[:]
    ex.features.feature["object/orientation"].float_list.value.extend(R.T.reshape(-1).tolist())
    from catpose.data.objectron_records import decode_example

    b = decode_example(ex.SerializeToString(), "test")
    np.testing.assert_allclose(b.objects[0].rotation_cv, seq[0].objects[0].rotation_cv, atol=1e-5)


def test_empty_frame_and_empty_shard(tmp_path):
    import dataclasses

    s = dataclasses.replace(make_fixture_sequence(1, 1, seed=6)[0], objects=(), plane=None)
    path = tmp_path / "e-00000-of-00001"
    write_example_shard(path, [s])
    (b,) = list(read_samples(path))
    assert b.objects == () and b.plane is None
    empty = tmp_path / "z-00000-of-00001"
    assert write_example_shard(empty, []) == 0
    assert list(read_samples(empty)) == []


def test_wrong_kind_of_feature_is_named(tmp_path):
    seq = make_fixture_sequence(1, 1, seed=7)
    ex = example_pb2.Example.FromString(encode_example(seq[0]))
    ex.features.feature["instance_num"].float_list.value.append(1.0)
    from catpose.data.objectron_records import decode_example

    with pytest.raises(
        DataFormatError, match=r"here: feature 'instance_num': expected int64_list, got float_list"
    ):
        decode_example(ex.SerializeToString(), "here")


def test_stats_count_frames(tmp_path, frames):
    path = tmp_path / "a-00000-of-00001"
    write_example_shard(path, frames)
    st = ReadStats()
    assert sum(1 for _ in read_samples(path, stats=st)) == st.frames == len(frames)


def _records_with(tmp_path, frames, edit):
    """A shard of ``frames`` whose Examples were changed by ``edit(features)``."""
    from catpose.data.tfrecord import TFRecordWriter

    path = tmp_path / "cup_test-00000-of-00001"
    with TFRecordWriter(path) as w:
        for s in frames:
            ex = example_pb2.Example.FromString(encode_example(s))
            edit(ex.features.feature)
            w.write(ex.SerializeToString())
    return path


def _read_with_stats(path):
    from catpose.data import ReadStats

    st = ReadStats()
    return list(read_samples(path, stats=st)), st


def test_intrinsics_come_from_the_projection_matrix_and_are_checked(tmp_path, frames):
    path = _records_with(tmp_path, frames, lambda f: None)
    got, st = _read_with_stats(path)
    assert (st.intrinsics_checked, st.intrinsics_fallback, st.intrinsics_mismatch) == (
        len(frames), 0, 0
    )
    # P alone and K alone give the same camera (the fixtures write a P consistent with K)
    only_k = _records_with(tmp_path / "k", frames, lambda f: f.pop("camera/projection"))
    only_p = _records_with(tmp_path / "p", frames, lambda f: f.pop("camera/intrinsics"))
    for other in (only_k, only_p):
        again, st2 = _read_with_stats(other)
        assert st2.intrinsics_mismatch == st2.intrinsics_fallback == 0
        for a, b in zip(got, again, strict=True):
            np.testing.assert_allclose(a.camera.K, b.camera.K, rtol=1e-6)


def _centerpose_K(f):
    """Rewrite camera/intrinsics with CenterPose's convention (and drop P)."""
    del f["camera/projection"]
    K = np.asarray(f["camera/intrinsics"].float_list.value, dtype=np.float64).reshape(3, 3)
    w = f["image/width"].int64_list.value[0]
    s = 1440 / w
    cx, cy = (1439.5 - K[1, 2]) / s, (K[0, 2] + 0.5) / s  # the true portrait principal point
    K[1, 2], K[0, 2] = cx * s, cy * s
    f["camera/intrinsics"].float_list.value[:] = K.reshape(-1).tolist()


def test_a_wrong_projection_matrix_falls_back_to_a_convention_that_fits(tmp_path, frames):
    def shift_p(f):
        f["camera/projection"].float_list.value[6] += 0.05  # P12: cx off by 0.05·W/2 px

    got, st = _read_with_stats(_records_with(tmp_path, frames[:3], shift_p))
    assert (st.intrinsics_fallback, st.intrinsics_mismatch) == (3, 0)
    assert "only with camera/intrinsics (arkit)" in st.intrinsics_messages[0]
    for a, b in zip(frames[:3], got, strict=True):
        np.testing.assert_allclose(b.camera.K, a.camera.K, rtol=1e-6)
    got, st = _read_with_stats(_records_with(tmp_path / "cp", frames[:3], _centerpose_K))
    assert (st.intrinsics_fallback, st.intrinsics_mismatch) == (3, 0)
    assert "only with camera/intrinsics (centerpose)" in st.intrinsics_messages[0]
    for a, b in zip(frames[:3], got, strict=True):
        np.testing.assert_allclose(b.camera.K, a.camera.K, rtol=1e-6)


def test_intrinsics_that_fit_no_convention_are_reported(tmp_path, frames, capsys):
    from catpose.cli import main

    def scale_focal(f):
        f["camera/projection"].float_list.value[0] *= 1.1
        f["camera/intrinsics"].float_list.value[0] *= 1.1

    path = _records_with(tmp_path, frames[:2], scale_focal)
    _, st = _read_with_stats(path)
    assert st.intrinsics_mismatch == 2
    assert "no intrinsics convention reprojects point_3d onto point_2d" in st.intrinsics_messages[0]
    assert main(["data", "inspect", str(path)]) == 0
    out = capsys.readouterr().out
    assert "intrinsics check: 2 annotated frame(s) checked" in out
    assert "2 where no convention fits" in out
