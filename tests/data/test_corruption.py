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
    good = scan_offsets(_shard(tmp_path, frames[:4], "intact-00000-of-00001"))
    st = ReadStats()
    assert len(list(read_samples(path, skip_bad=True, stats=st))) == 3  # resynchronised
    assert st.skipped == 1
    assert st.dropped_bytes == good[3] - good[2]  # exactly the record with the broken header
    assert f"dropped bytes {off}-{off + st.dropped_bytes} ({st.dropped_bytes} bytes" in st.errors[0]
    assert f"resynchronised at the next valid record, byte {off + st.dropped_bytes}" in st.errors[0]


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


def _offsets(path):
    return scan_offsets(path)


def test_bad_length_header_resynchronises_everywhere(tmp_path, frames):
    """Every reader (stream, offset scan, both datasets) recovers the records after the break."""
    from catpose.data.dataset import ObjectronDataset, ObjectronMapDataset

    path = _shard(tmp_path, frames[:6])
    offs = _offsets(path)
    raw = bytearray(path.read_bytes())
    raw[offs[1] + 3] ^= 0x08  # the length itself: it now points into the middle of record 2
    path.write_bytes(bytes(raw))
    st = ReadStats()
    assert scan_offsets(path, skip_bad=True, stats=st) == [offs[0], *offs[2:]]
    assert (st.skipped, st.dropped_bytes) == (1, offs[2] - offs[1])
    assert st.errors[0].startswith(f"{path}: record 1 at byte {offs[1]}: length CRC mismatch")
    assert _count(path) == (5, 1)  # was (1, 1): 4 of 6 frames lost uncounted
    ds = ObjectronDataset(path, skip_bad=True)
    assert len(list(ds)) == 5 and ds.stats.dropped_bytes == offs[2] - offs[1]
    assert len(ObjectronMapDataset(path, skip_bad=True)) == 5


def test_zeroed_stretch_reports_the_bytes_dropped(tmp_path, frames):
    path = _shard(tmp_path, frames[:6])
    offs = _offsets(path)
    raw = bytearray(path.read_bytes())
    raw[offs[1] : offs[3] + 5] = bytes(offs[3] + 5 - offs[1])  # records 1-3 gone
    path.write_bytes(bytes(raw))
    st = ReadStats()
    assert len(list(read_samples(path, skip_bad=True, stats=st))) == 3  # records 0, 4, 5
    assert (st.skipped, st.dropped_bytes) == (1, offs[4] - offs[1])
    assert f"dropped bytes {offs[1]}-{offs[4]} ({offs[4] - offs[1]} bytes" in st.errors[0]


def test_truncated_tail_counts_the_bytes_to_the_end(tmp_path, frames):
    path = _shard(tmp_path, frames[:3])
    offs = _offsets(path)
    path.write_bytes(path.read_bytes()[:-10])
    st = ReadStats()
    assert len(list(read_samples(path, skip_bad=True, stats=st))) == 2
    assert st.dropped_bytes == path.stat().st_size - offs[2]
    assert "no valid record follows" in st.errors[0]


@pytest.mark.parametrize("name", ["part1", "frames-00001-of-00002", "b.tfrecord"])
def test_shard_with_corrupt_first_header_in_a_folder_is_not_left_out(tmp_path, frames, name):
    from catpose.data.detect import detect

    (tmp_path / "README").write_text("notes, not data\n")
    _shard(tmp_path, frames[:2], "cup_train-00000-of-00002")
    bad = _shard(tmp_path, frames[2:5], name)
    raw = bytearray(bad.read_bytes())
    raw[2] ^= 0x40
    bad.write_bytes(bytes(raw))
    assert sorted(e.path.name for e in detect(tmp_path)) == sorted(["cup_train-00000-of-00002", name])
    with pytest.raises(DataFormatError, match=rf"{name}: record 0 at byte 0: length CRC mismatch"):
        list(read_samples(tmp_path))
    st = ReadStats()
    assert len(list(read_samples(tmp_path, skip_bad=True, stats=st))) == 2 + 2  # resynchronised
    assert st.skipped == 1 and name in st.errors[0]


def test_unreadable_binary_file_in_a_folder_is_a_named_skip(tmp_path, frames):
    _shard(tmp_path, frames[:2], "cup_train-00000-of-00001")
    (tmp_path / "junk").write_bytes(bytes(range(256)) * 4)
    with pytest.raises(DataFormatError, match=r"junk: record 0 at byte 0"):
        list(read_samples(tmp_path))
    st = ReadStats()
    assert len(list(read_samples(tmp_path, skip_bad=True, stats=st))) == 2
    assert st.skipped == 1 and "junk" in st.errors[0] and st.dropped_bytes == 1024


def _jpeg_record(frames, mutate):
    from catpose.data.frame_codec import encode_image

    ex = example_pb2.Example.FromString(encode_example(frames[0]))
    data = bytearray(encode_image(frames[0].image, "jpeg"))
    mutate(data)
    ex.features.feature["image/encoded"].bytes_list.value[0] = bytes(data)
    return ex.SerializeToString()


def _zero_second_half(d):
    d[len(d) // 2 :] = bytes(len(d) - len(d) // 2)


def _zero_middle(d):
    """A zeroed stretch inside the entropy-coded data, the end marker intact.

    (FFmpeg detects this one; a short zeroed stretch that still parses is beyond any decoder's
    error reporting except libjpeg's stderr warnings: see ``check_jpeg``.)
    """
    h = len(d) // 2
    d[h : h + 2000] = bytes(2000)


@pytest.mark.parametrize(
    ("mutate", "message"),
    [(_zero_second_half, "does not end with the end-of-image marker"), (_zero_middle, "corrupt")],
)
def test_corrupt_jpeg_is_a_bad_frame(tmp_path, frames, mutate, message):
    from catpose.data.fixtures import make_fixture_samples

    big = make_fixture_samples(2, 1, size=(480, 640))
    path = tmp_path / "x_train-00000-of-00001"
    _write_records(path, [encode_example(big[1], "jpeg"), _jpeg_record(big, mutate)])
    with pytest.raises(DataFormatError, match=rf"record 1 at byte \d+: image/encoded: JPEG .*{message}"):
        list(read_samples(path))
    assert _count(path) == (1, 1)
