from __future__ import annotations

import struct

import pytest

from catpose.data.errors import ReadStats
from catpose.data.tfrecord import (
    TFRecordError,
    TFRecordWriter,
    iter_records,
    masked_crc32c,
    read_record_at,
    scan_offsets,
)


def test_masked_crc_known_value():
    # crc32c("123456789") = 0xe3069283 (the standard check value); masked by TFRecord's rule.
    crc = 0xE3069283
    assert masked_crc32c(b"123456789") == (((crc >> 15) | (crc << 17)) + 0xA282EAD8) & 0xFFFFFFFF


def _write(path, payloads):
    with TFRecordWriter(path) as w:
        for p in payloads:
            w.write(p)


def test_roundtrip_offsets_and_random_access(tmp_path):
    path = tmp_path / "x.tfrecord"
    payloads = [b"", b"a", b"hello" * 100, bytes(range(256))]
    _write(path, payloads)
    recs = list(iter_records(path))
    assert [r.data for r in recs] == payloads
    assert [r.offset for r in recs] == scan_offsets(path)
    with open(path, "rb") as f:
        assert read_record_at(f, str(path), recs[2].offset, 2) == payloads[2]
    # Framing: uint64 length | masked crc(length) | data | masked crc(data)
    raw = path.read_bytes()
    assert struct.unpack("<Q", raw[:8])[0] == 0
    assert struct.unpack("<I", raw[8:12])[0] == masked_crc32c(raw[:8])


def test_interrupted_write_leaves_no_file(tmp_path):
    path = tmp_path / "x.tfrecord"
    with pytest.raises(RuntimeError):
        with TFRecordWriter(path) as w:
            w.write(b"abc")
            raise RuntimeError("boom")
    assert not path.exists()
    assert not (tmp_path / "x.tfrecord.tmp").exists()


def test_bad_data_crc_is_named_and_skippable(tmp_path):
    path = tmp_path / "x.tfrecord"
    _write(path, [b"one", b"two", b"three"])
    raw = bytearray(path.read_bytes())
    off1 = scan_offsets(path)[1]
    raw[off1 + 12] ^= 0xFF  # flip a data byte of record 1
    path.write_bytes(bytes(raw))
    with pytest.raises(
        TFRecordError,
        match=rf"x.tfrecord: record 1 at byte {off1}: data CRC mismatch \(expected 0x[0-9a-f]{{8}}, got 0x[0-9a-f]{{8}}\)",
    ):
        list(iter_records(path))
    stats = ReadStats()
    assert [r.data for r in iter_records(path, skip_bad=True, stats=stats)] == [b"one", b"three"]
    assert stats.skipped == 1


def test_bad_length_crc_and_truncation(tmp_path):
    path = tmp_path / "x.tfrecord"
    _write(path, [b"one", b"two"])
    raw = bytearray(path.read_bytes())
    off1 = scan_offsets(path)[1]
    bad = bytearray(raw)
    bad[off1 + 8] ^= 0x01
    path.write_bytes(bytes(bad))
    with pytest.raises(TFRecordError, match=rf"record 1 at byte {off1}: length CRC mismatch"):
        list(iter_records(path))
    stats = ReadStats()
    assert [r.data for r in iter_records(path, skip_bad=True, stats=stats)] == [b"one"]
    assert stats.skipped == 1
    path.write_bytes(bytes(raw[:-3]))
    with pytest.raises(TFRecordError, match=r"record 1 at byte \d+: truncated data CRC"):
        list(iter_records(path))
    path.write_bytes(bytes(raw[: off1 + 14]))
    with pytest.raises(TFRecordError, match=r"record 1 at byte \d+: truncated data \(length 3"):
        list(iter_records(path))
    with pytest.raises(TFRecordError, match="truncated"):
        scan_offsets(path)
