"""Frames kept in memory as their serialised records, decoded on access.

:class:`EncodedFrames` is a ``Sequence[Sample]`` like the list ``list(read_samples(paths))``, frame
for frame equal to it, that holds each ``tf.train.Example`` record's bytes (the frame's encoded
image and its annotation) in one contiguous buffer instead of decoded images: the 86,400 frames
of 192x256 of the default training sets take ~1.1 GB this way against ~12 GB decoded. A frame is
decoded each time it is read (a JPEG of 192x256 and a small protobuf: about a millisecond).

Frames of other forms (SequenceExample shards, raw sequences) have no per-frame record; they are
kept decoded, in order with the rest.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from typing import overload

import numpy as np

from catpose.data.detect import detect
from catpose.data.errors import ReadStats
from catpose.data.index import category_from_path
from catpose.data.objectron_records import decode_example
from catpose.data.read import iter_file
from catpose.data.tfrecord import iter_records
from catpose.structures import Sample

__all__ = ["EncodedFrames"]

PathLike = str | os.PathLike


class EncodedFrames(Sequence[Sample]):
    """Every frame under ``paths`` (any form; order as :func:`catpose.data.read_samples`).

    Each Example record is decoded once while the frames are collected, so a corrupt one is
    reported then (DataFormatError naming file, record and byte offset), not mid-training.

    Args:
        paths: file(s) or folder(s), any form.
        stats: receives the count of frames read.
    """

    def __init__(self, paths: PathLike | Iterable[PathLike], *, stats: ReadStats | None = None) -> None:
        stats = stats if stats is not None else ReadStats()
        buffer = bytearray()
        self._files: list[tuple[str, str | None]] = []  # (path, category from path)
        # per frame: file, record index, record byte offset, start and length in the buffer
        # (length -1: a decoded frame, ``start`` its position in ``self._decoded``)
        rows: list[tuple[int, int, int, int, int]] = []
        self._decoded: list[Sample] = []
        for entry in detect(paths):
            k = len(self._files)
            self._files.append((str(entry.path), category_from_path(entry.path)))
            if entry.form != "example":
                for s in iter_file(entry, stats=stats):
                    rows.append((k, -1, -1, len(self._decoded), -1))
                    self._decoded.append(s)
                continue
            for rec in iter_records(entry.path, stats=stats):
                self._decode(k, rec.index, rec.offset, rec.data, stats)  # checked now, not mid-training
                rows.append((k, rec.index, rec.offset, len(buffer), len(rec.data)))
                buffer += rec.data
                stats.frames += 1
        self._rows = np.array(rows, dtype=np.int64).reshape(-1, 5)
        self._buffer = np.frombuffer(buffer, dtype=np.uint8)  # a view: no second copy while collecting
        self._buffer.flags.writeable = False

    @property
    def nbytes(self) -> int:
        """Bytes held by the encoded records (decoded frames not counted)."""
        return int(self._buffer.nbytes)

    def __len__(self) -> int:
        return len(self._rows)

    @overload
    def __getitem__(self, i: int) -> Sample: ...
    @overload
    def __getitem__(self, i: slice) -> list[Sample]: ...

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        n = len(self._rows)
        if not -n <= i < n:
            raise IndexError(f"frame {i} out of range ({n} frames)")
        k, index, offset, start, length = (int(v) for v in self._rows[i])
        if length < 0:
            return self._decoded[start]
        return self._decode(k, index, offset, self._buffer[start : start + length].tobytes())

    def _decode(self, k: int, index: int, offset: int, data: bytes, stats: ReadStats | None = None) -> Sample:
        path, category = self._files[k]
        return decode_example(data, f"{path}: record {index} at byte {offset}", category, stats)
