"""TFRecord framing, read and written without TensorFlow, with CRC verification.

A TFRecord file is a sequence of records::

    uint64 length (LE) | uint32 masked_crc32c(length bytes) | data | uint32 masked_crc32c(data)

with ``masked_crc(c) = ((c >> 15) | (c << 17)) + 0xa282ead8 (mod 2^32)``.

Reading streams through a buffered file: a shard is never loaded whole. Every error names the
file, the record index and its byte offset. A bad *data* CRC leaves the framing intact, so a
reader that skips bad records continues with the next record. A bad *length* header or a
truncated record breaks the framing: a reader that skips bad records then **resynchronises**
(:func:`find_next_record`): it scans forward for the next byte offset where a complete record
begins — an 8-byte length whose masked CRC matches, followed by that many bytes whose masked
CRC matches — and continues there. The stretch jumped over is reported with its offsets and
size (``ReadStats.dropped_bytes``), never lost silently.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import crc32c as _crc32c

from catpose.data.errors import DataFormatError, ReadStats

_MASK_DELTA = 0xA282EAD8
_HEADER = struct.Struct("<QI")
_FOOTER = struct.Struct("<I")
_BUFFER_BYTES = 1 << 20
#: Records larger than this are treated as a corrupt length (a 480x640 frame is ~0.5 MB,
#: an Objectron SequenceExample a few hundred MB at most).
MAX_RECORD_BYTES = 1 << 32


def masked_crc32c(data: bytes) -> int:
    """TFRecord's masked CRC-32C of ``data``."""
    crc = _crc32c.crc32c(data)
    return (((crc >> 15) | (crc << 17)) + _MASK_DELTA) & 0xFFFFFFFF


class TFRecordError(DataFormatError):
    """A framing error. ``recoverable`` is True when the next record can still be read."""

    def __init__(self, message: str, *, recoverable: bool) -> None:
        super().__init__(message)
        self.recoverable = recoverable


@dataclass(frozen=True)
class Record:
    """One TFRecord: ``index`` (0-based) and byte ``offset`` of its header in ``path``."""

    path: str
    index: int
    offset: int
    data: bytes


def _where(path: str, index: int | None, offset: int) -> str:
    rec = f"record {index} at byte {offset}" if index is not None else f"record at byte {offset}"
    return f"{path}: {rec}"


def _check_header(header: bytes, path: str, index: int | None, offset: int) -> int:
    """Verify a record header (length + its masked CRC); returns the data length."""
    if len(header) < _HEADER.size:
        raise TFRecordError(
            f"{_where(path, index, offset)}: truncated header "
            f"(got {len(header)} of {_HEADER.size} bytes)",
            recoverable=False,
        )
    length, length_crc = _HEADER.unpack(header)
    expected = masked_crc32c(header[:8])
    if length_crc != expected:
        raise TFRecordError(
            f"{_where(path, index, offset)}: length CRC mismatch "
            f"(expected 0x{expected:08x}, got 0x{length_crc:08x})",
            recoverable=False,
        )
    return length


def _read_one(f: BinaryIO, path: str, index: int | None, offset: int) -> bytes | None:
    """Read the record whose header starts at the current position ``offset``; None at EOF."""
    header = f.read(_HEADER.size)
    if not header:
        return None
    length = _check_header(header, path, index, offset)
    if length > MAX_RECORD_BYTES:
        raise TFRecordError(
            f"{_where(path, index, offset)}: implausible record length {length}",
            recoverable=False,
        )
    data = f.read(length)
    if len(data) < length:
        raise TFRecordError(
            f"{_where(path, index, offset)}: truncated data "
            f"(length {length}, only {len(data)} bytes left)",
            recoverable=False,
        )
    footer = f.read(_FOOTER.size)
    if len(footer) < _FOOTER.size:
        raise TFRecordError(
            f"{_where(path, index, offset)}: truncated data CRC "
            f"(got {len(footer)} of {_FOOTER.size} bytes)",
            recoverable=False,
        )
    (data_crc,) = _FOOTER.unpack(footer)
    expected = masked_crc32c(data)
    if data_crc != expected:
        raise TFRecordError(
            f"{_where(path, index, offset)}: data CRC mismatch "
            f"(expected 0x{expected:08x}, got 0x{data_crc:08x})",
            recoverable=True,
        )
    return data


def _valid_record_at(f: BinaryIO, pos: int, length: int, size: int) -> bool:
    """True if ``length`` bytes of data at ``pos + 12`` carry a matching data CRC."""
    if pos + record_size(length) > size or length > MAX_RECORD_BYTES:
        return False
    f.seek(pos + _HEADER.size)
    data = f.read(length)
    footer = f.read(_FOOTER.size)
    return len(footer) == _FOOTER.size and _FOOTER.unpack(footer)[0] == masked_crc32c(data)


_ZERO_LENGTH_HEADER = struct.pack("<Q", 0) + struct.pack("<I", masked_crc32c(bytes(8)))
_SCAN_CHUNK = 1 << 20


def find_next_record(f: BinaryIO, start: int, size: int | None = None) -> int | None:
    """The first offset ``>= start`` of open file ``f`` where a complete valid record begins.

    A position qualifies when its 8-byte length has a matching masked CRC *and* the data of that
    length that follows has a matching masked CRC (so a false match needs two 32-bit CRC
    collisions). Only lengths below 4 GiB are considered (the upper 4 length bytes are zero),
    which lets the scan jump between candidates with ``bytes.find``. Returns None when no valid
    record follows. Leaves the file position undefined.
    """
    if size is None:
        size = os.fstat(f.fileno()).st_size
    pos = start
    while pos + record_size(0) <= size:
        f.seek(pos)
        chunk = f.read(_SCAN_CHUNK + _HEADER.size)
        limit = len(chunk) - _HEADER.size  # candidates whose header lies inside the chunk
        i = chunk.find(b"\x00\x00\x00\x00", 4)
        while 0 <= i and i - 4 <= limit:
            p = i - 4
            header = chunk[p : p + _HEADER.size]
            if len(header) == _HEADER.size:
                length, crc = _HEADER.unpack(header)
                ok = (
                    header == _ZERO_LENGTH_HEADER
                    if length == 0
                    else crc == masked_crc32c(header[:8])
                )
                if ok and _valid_record_at(f, pos + p, length, size):
                    return pos + p
            i = chunk.find(b"\x00\x00\x00\x00", i + 1)
        if len(chunk) < _SCAN_CHUNK + _HEADER.size:
            return None
        pos += _SCAN_CHUNK
    return None


def _resync(
    f: BinaryIO, err: TFRecordError, offset: int, size: int, stats: ReadStats
) -> int | None:
    """After an unrecoverable error at ``offset``: count the dropped stretch, return where to go on."""
    nxt = find_next_record(f, offset + 1, size)
    end = size if nxt is None else nxt
    n = end - offset
    if nxt is None:
        what = (
            f"no valid record follows: dropped bytes {offset}-{end} ({n} bytes, to the end of "
            "the file)"
        )
    else:
        what = (
            f"dropped bytes {offset}-{end} ({n} bytes, at least 1 record); resynchronised at "
            f"the next valid record, byte {nxt}"
        )
    stats.skip(TFRecordError(f"{err}; {what}", recoverable=nxt is not None), dropped_bytes=n)
    return nxt


def record_size(data_length: int) -> int:
    """Bytes on disk of a record holding ``data_length`` bytes."""
    return _HEADER.size + data_length + _FOOTER.size


def iter_records(
    path: str | os.PathLike,
    *,
    skip_bad: bool = False,
    stats: ReadStats | None = None,
) -> Iterator[Record]:
    """Stream the records of one TFRecord file, verifying both CRCs of each.

    Args:
        path: the TFRecord file.
        skip_bad: skip records with a bad data CRC, and resynchronise after a broken header or
            truncated record (:func:`find_next_record`), instead of raising; each skip is
            counted in ``stats`` (with the bytes jumped over).
        stats: where skips are counted (optional).

    Raises:
        TFRecordError: on the first corrupt record unless ``skip_bad``.
    """
    path_s = str(path)
    stats = stats if stats is not None else ReadStats()
    with open(path_s, "rb", buffering=_BUFFER_BYTES) as f:
        size = os.fstat(f.fileno()).st_size
        index, offset = 0, 0
        while True:
            try:
                data = _read_one(f, path_s, index, offset)
            except TFRecordError as err:
                if not skip_bad:
                    raise
                if not err.recoverable:
                    nxt = _resync(f, err, offset, size, stats)
                    if nxt is None:
                        return
                    offset, index = nxt, index + 1
                    f.seek(offset)
                    continue
                stats.skip(err)
                f.seek(offset)
                (length,) = struct.unpack("<Q", f.read(8))
                offset += record_size(length)
                f.seek(offset)
                index += 1
                continue
            if data is None:
                return
            yield Record(path_s, index, offset, data)
            offset += record_size(len(data))
            index += 1


def _scan_one(f: BinaryIO, path: str, index: int, offset: int, size: int) -> int:
    """Check the header of the record at ``offset``; returns the offset of the next record."""
    f.seek(offset)
    length = _check_header(f.read(_HEADER.size), path, index, offset)
    end = offset + record_size(length)
    if end > size:
        raise TFRecordError(
            f"{_where(path, index, offset)}: truncated data "
            f"(record needs {end - offset} bytes, only {size - offset} left)",
            recoverable=False,
        )
    return end


def scan_offsets(
    path: str | os.PathLike, *, skip_bad: bool = False, stats: ReadStats | None = None
) -> list[int]:
    """Byte offsets of every record of ``path``, reading only the headers (length CRC checked).

    Data CRCs are verified later, when a record is read with :func:`read_record_at`. With
    ``skip_bad`` a broken header or a truncated record is counted in ``stats`` and the scan
    resynchronises at the next valid record (:func:`find_next_record`) instead of raising.
    """
    path_s = str(path)
    offsets: list[int] = []
    stats = stats if stats is not None else ReadStats()
    size = os.path.getsize(path_s)
    with open(path_s, "rb", buffering=1 << 16) as f:
        offset = 0
        while offset < size:
            try:
                end = _scan_one(f, path_s, len(offsets), offset, size)
            except TFRecordError as err:
                if not skip_bad:
                    raise
                nxt = _resync(f, err, offset, size, stats)
                if nxt is None:
                    break
                offset = nxt
                continue
            offsets.append(offset)
            offset = end
    return offsets


def read_record_at(f: BinaryIO, path: str, offset: int, index: int | None = None) -> bytes:
    """Read and verify the record whose header starts at byte ``offset`` of open file ``f``."""
    f.seek(offset)
    data = _read_one(f, path, index, offset)
    if data is None:
        raise TFRecordError(
            f"{_where(path, index, offset)}: no record (end of file)", recoverable=False
        )
    return data


class TFRecordWriter:
    """Write records to ``path`` atomically: into ``path + ".tmp"``, renamed on :meth:`close`.

    An interrupted write (exception, crash) never leaves a half-written file at ``path``.

    Example:
        >>> with TFRecordWriter("/tmp/x.tfrecord") as w:  # doctest: +SKIP
        ...     w.write(b"payload")
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._tmp = Path(str(self.path) + ".tmp")
        self._f: BinaryIO | None = open(self._tmp, "wb", buffering=_BUFFER_BYTES)  # noqa: SIM115
        self.count = 0

    def write(self, data: bytes) -> None:
        if self._f is None:
            raise ValueError(f"{self.path}: writer is closed")
        length = struct.pack("<Q", len(data))
        self._f.write(length)
        self._f.write(struct.pack("<I", masked_crc32c(length)))
        self._f.write(data)
        self._f.write(struct.pack("<I", masked_crc32c(data)))
        self.count += 1

    def close(self) -> None:
        """Flush and move the finished file into place."""
        if self._f is None:
            return
        self._f.flush()
        os.fsync(self._f.fileno())
        self._f.close()
        self._f = None
        os.replace(self._tmp, self.path)

    def abort(self) -> None:
        """Discard what was written."""
        if self._f is not None:
            self._f.close()
            self._f = None
        self._tmp.unlink(missing_ok=True)

    def __enter__(self) -> TFRecordWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()
