"""Bad input in the record forms: each error names the file, the record and what was wrong."""

from __future__ import annotations

import pytest

from catpose.data import (
    DataFormatError,
    ReadStats,
    read_samples,
    write_example_shard,
    write_sequence_shard,
)
from catpose.data.objectron_records import encode_example
from catpose.data.proto import example_pb2
from catpose.data.tfrecord import TFRecordWriter, scan_offsets


def _shard(tmp_path, frames, name="cup_train-00000-of-00001"):
    path = tmp_path / name
    write_example_shard(path, frames)
    return path


def _count(path, **kw):
    st = ReadStats()
    n = sum(1 for _ in read_samples(path, skip_bad=True, stats=st, **kw))
    return n, st.skipped


def test_truncated_shard(tmp_path, frames):
    path = _shard(tmp_path, frames[:4])
    data = path.read_bytes()
    path.write_bytes(data[:-10])
    with pytest.raises(
        DataFormatError, match=r"cup_train-00000-of-00001: record 3 at byte \d+: truncated data"
    ):
        list(read_samples(path))
    assert _count(path) == (3, 1)


def test_bad_length_crc(tmp_path, frames):
    path = _shard(tmp_path, frames[:4])
    off = scan_offsets(path)[2]
    raw = bytearray(path.read_bytes())
    raw[off + 9] ^= 0x10
    path.write_bytes(bytes(raw))
    with pytest.raises(
        DataFormatError,
        match=rf"record 2 at byte {off}: length CRC mismatch \(expected 0x[0-9a-f]+, got 0x[0-9a-f]+\)",
    ):
        list(read_samples(path))
    assert _count(path) == (2, 1)  # the rest of the file is unreachable


def test_bad_data_crc(tmp_path, frames):
    path = _shard(tmp_path, frames[:4])
    off = scan_offsets(path)[1]
    raw = bytearray(path.read_bytes())
    raw[off + 40] ^= 0x01
    path.write_bytes(bytes(raw))
    with pytest.raises(DataFormatError, match=rf"record 1 at byte {off}: data CRC mismatch"):
        list(read_samples(path))
    assert _count(path) == (3, 1)


def _write_records(path, payloads):
    with TFRecordWriter(path) as w:
        for p in payloads:
            w.write(p)


def test_wrong_proto_bytes(tmp_path, frames):
    path = tmp_path / "x_train-00000-of-00001"
    _write_records(
        path, [encode_example(frames[0]), b"\x0a\xff\xff\xff\xff\x0f", encode_example(frames[1])]
    )
    with pytest.raises(
        DataFormatError, match=r"record 1 at byte \d+: does not parse as tf.train.Example"
    ):
        list(read_samples(path))
    assert _count(path) == (2, 1)


def test_missing_feature(tmp_path, frames):
    ex = example_pb2.Example.FromString(encode_example(frames[0]))
    del ex.features.feature["point_3d"]
    path = tmp_path / "x_train-00000-of-00001"
    _write_records(path, [encode_example(frames[1]), ex.SerializeToString()])
    with pytest.raises(DataFormatError, match=r"record 1 at byte \d+: missing feature 'point_3d'"):
        list(read_samples(path))
    assert _count(path) == (1, 1)


def test_wrong_count_of_values(tmp_path, frames):
    ex = example_pb2.Example.FromString(encode_example(frames[0]))
    del ex.features.feature["point_2d"].float_list.value[-1]
    path = tmp_path / "x_train-00000-of-00001"
    _write_records(path, [ex.SerializeToString()])
    with pytest.raises(
        DataFormatError, match=r"record 0 at byte 0: feature 'point_2d': expected 81 floats, got 80"
    ):
        list(read_samples(path))


def test_undecodable_image(tmp_path, frames):
    ex = example_pb2.Example.FromString(encode_example(frames[0]))
    ex.features.feature["image/encoded"].bytes_list.value[0] = b"\x89PNG not really"
    path = tmp_path / "x_train-00000-of-00001"
    _write_records(path, [ex.SerializeToString(), encode_example(frames[1])])
    with pytest.raises(
        DataFormatError,
        match=r"record 0 at byte 0: image/encoded \(\d+ bytes, starts [0-9a-f]+\) does not decode",
    ):
        list(read_samples(path))
    assert _count(path) == (1, 1)


def test_sequence_bad_frame_skips_one_frame(tmp_path, sequences):
    from catpose.data.objectron_records import encode_sequence_example

    seq = example_pb2.SequenceExample.FromString(encode_sequence_example(sequences[0]))
    seq.feature_lists.feature_list["image/encoded"].feature[2].bytes_list.value[0] = b"junk"
    path = tmp_path / "s_test-00000-of-00001"
    _write_records(path, [seq.SerializeToString(), encode_sequence_example(sequences[1])])
    with pytest.raises(
        DataFormatError,
        match=r"record 0 at byte 0 \(sequence 'cup/batch-1/0'\), frame 2: image/encoded",
    ):
        list(read_samples(path))
    assert _count(path) == (len(sequences[0]) - 1 + len(sequences[1]), 1)


def test_sequence_count_mismatch(tmp_path, sequences):
    from catpose.data.objectron_records import encode_sequence_example

    seq = example_pb2.SequenceExample.FromString(encode_sequence_example(sequences[0]))
    seq.context.feature["count"].int64_list.value[0] = 99
    path = tmp_path / "s_test-00000-of-00001"
    _write_records(path, [seq.SerializeToString()])
    with pytest.raises(
        DataFormatError, match=r"context count is 99 but 'image/encoded' has 4 frames"
    ):
        list(read_samples(path))


def test_corrupt_shard_in_folder_is_reported_not_ignored(tmp_path, frames):
    good = _shard(tmp_path, frames[:2], "cup_train-00000-of-00002")
    bad = tmp_path / "cup_train-00001-of-00002"
    bad.write_bytes(b"\x00" * 20)
    with pytest.raises(
        DataFormatError, match="cup_train-00001-of-00002: record 0 at byte 0: length CRC mismatch"
    ):
        list(read_samples(tmp_path))
    assert _count(tmp_path) == (2, 1)
    assert good.exists()


def test_sequence_shard_truncated(tmp_path, sequences):
    path = tmp_path / "s_test-00000-of-00001"
    write_sequence_shard(path, sequences)
    path.write_bytes(path.read_bytes()[:-100])
    with pytest.raises(DataFormatError, match=r"record 2 at byte \d+: truncated data"):
        list(read_samples(path))
    assert _count(path) == (8, 1)


def test_invalid_values_become_data_format_errors(tmp_path, frames):
    ex = example_pb2.Example.FromString(encode_example(frames[0]))
    k = ex.features.feature["camera/intrinsics"].float_list.value
    k[0] = float("nan")
    path = tmp_path / "x_train-00000-of-00001"
    _write_records(path, [ex.SerializeToString()])
    with pytest.raises(
        DataFormatError, match=r"record 0 at byte 0: Camera\.fy: expected a finite number"
    ):
        list(read_samples(path))
