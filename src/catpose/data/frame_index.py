"""Random access to frames: an offset index over shards and raw sequences.

:class:`ObjectronFrameIndex` lists every frame as a :class:`FrameRef` — (file, byte offset of
its TFRecord record, frame within the record) — reading only record headers (Example shards),
the small context of each SequenceExample, or the annotation file (raw). :meth:`load` then reads
one frame by seeking; nothing else is kept in memory except small caches (the last parsed
SequenceExample, open video decoders).
"""

from __future__ import annotations

import logging
import os
from collections import OrderedDict
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from google.protobuf.message import DecodeError

from catpose.data.detect import DataFile, detect
from catpose.data.errors import DataFormatError, ReadStats
from catpose.data.example_proto import read_varint
from catpose.data.index import category_from_path
from catpose.data.objectron_raw import (
    VideoFrames,
    decode_frame_annotation,
    objects_by_id,
    raw_paths_for_annotation,
    read_sequence_proto,
    sequence_id_for,
)
from catpose.data.objectron_records import (
    SequenceFrames,
    decode_example,
    parse_frame,
    parse_sequence_example,
)
from catpose.data.proto import example_pb2
from catpose.data.tfrecord import read_record_at, scan_offsets
from catpose.structures import Sample

log = logging.getLogger(__name__)

__all__ = ["FrameRef", "ObjectronFrameIndex"]

#: Parsed SequenceExample records kept per dataset (each holds its encoded frames).
SEQUENCE_CACHE = 4

#: Open files/decoders a forked worker inherited; kept alive, never closed (see _after_fork).
_INHERITED: list = []


@dataclass(frozen=True)
class FrameRef:
    """Where one frame lives: ``files[file]``, record at byte ``offset`` (-1 for raw), frame ``frame``."""

    file: int
    offset: int
    record: int
    frame: int


def _sequence_count(f, path: str, offset: int, index: int) -> int:
    """Frames in the SequenceExample record at ``offset``, from its context when it has ``count``."""
    f.seek(offset + 12)
    head = f.read(64)
    try:
        if head[:1] == b"\x0a":
            n, pos = read_varint(head, 1)
            if pos + n > len(head):
                f.seek(offset + 12)
                head = f.read(pos + n)
            ctx = example_pb2.Features.FromString(head[pos : pos + n])
            if "count" in ctx.feature and ctx.feature["count"].int64_list.value:
                return int(ctx.feature["count"].int64_list.value[0])
    except (IndexError, DecodeError):
        pass
    data = read_record_at(f, path, offset, index)
    seq = example_pb2.SequenceExample.FromString(data)
    return len(seq.feature_lists.feature_list["image/encoded"].feature)


class ObjectronFrameIndex:
    """Every frame of a set of files, addressable by position.

    Args:
        path_or_paths: file(s) or folder(s) in any form (see :func:`catpose.data.detect.detect`).
        skip_bad: leave out files/records whose framing is broken (counted in ``stats``)
            instead of raising while indexing.
    """

    def __init__(self, path_or_paths, *, skip_bad: bool = False) -> None:
        self.files: list[DataFile] = detect(path_or_paths)
        self.refs: list[FrameRef] = []
        self.stats = ReadStats()
        self._skip_bad = skip_bad
        for k, entry in enumerate(self.files):
            try:
                self.refs.extend(self._index_file(k, entry))
            except DataFormatError as err:
                if not skip_bad:
                    raise
                self.stats.skip(err)
        self._handles: dict[int, object] = {}
        self._pid = os.getpid()
        self._seq_cache: OrderedDict[tuple[int, int], SequenceFrames] = OrderedDict()
        self._raw_cache: OrderedDict[int, tuple] = OrderedDict()

    # ------------------------------------------------------------------ building
    def _index_file(self, k: int, entry: DataFile) -> list[FrameRef]:
        path = str(entry.path)
        if entry.form == "raw":
            seq = read_sequence_proto(entry.path)
            return [FrameRef(k, -1, -1, i) for i in range(len(seq.frame_annotations))]
        offsets = scan_offsets(path, skip_bad=self._skip_bad, stats=self.stats)
        if entry.form == "example":
            return [FrameRef(k, off, i, 0) for i, off in enumerate(offsets)]
        refs = []
        with open(path, "rb") as f:
            for i, off in enumerate(offsets):
                refs.extend(FrameRef(k, off, i, j) for j in range(_sequence_count(f, path, off, i)))
        return refs

    def __len__(self) -> int:
        return len(self.refs)

    # ------------------------------------------------------------------ reading
    def _after_fork(self) -> None:
        """In a forked DataLoader worker: forget the parent's files and decoders.

        Decoders inherited from the parent are *not* closed here: their ffmpeg threads do not
        exist in the child and closing them would deadlock; they are kept referenced instead.
        """
        if os.getpid() == self._pid:
            return
        _INHERITED.append((self._handles, self._raw_cache))
        self._handles, self._pid = {}, os.getpid()
        self._seq_cache = OrderedDict()
        self._raw_cache = OrderedDict()

    def _handle(self, k: int):
        f = self._handles.get(k)
        if f is None:
            f = open(self.files[k].path, "rb")  # noqa: SIM115 - kept open for seeking
            self._handles[k] = f
        return f

    def load(self, i: int) -> Sample:
        """Frame ``i`` (0 ≤ i < len) read by seeking; raises DataFormatError naming file/record."""
        self._after_fork()
        ref = self.refs[i]
        entry = self.files[ref.file]
        path = str(entry.path)
        if entry.form == "example":
            data = read_record_at(self._handle(ref.file), path, ref.offset, ref.record)
            return decode_example(
                data,
                f"{path}: record {ref.record} at byte {ref.offset}",
                category_from_path(path),
                self.stats,
            )
        if entry.form == "sequence":
            key = (ref.file, ref.offset)
            frames = self._seq_cache.get(key)
            if frames is None:
                where = f"{path}: record {ref.record} at byte {ref.offset}"
                data = read_record_at(self._handle(ref.file), path, ref.offset, ref.record)
                frames = parse_sequence_example(data, where)
                self._seq_cache[key] = frames
                if len(self._seq_cache) > SEQUENCE_CACHE:
                    self._seq_cache.popitem(last=False)
            else:
                self._seq_cache.move_to_end(key)
            if ref.frame >= len(frames):
                raise DataFormatError(f"{frames.where}: frame {ref.frame} missing")
            return parse_frame(
                frames.view(ref.frame),
                path_category=category_from_path(path),
                sequence_id=frames.sequence_id or None,
                stats=self.stats,
            )
        return self._load_raw(ref, entry)

    def _load_raw(self, ref: FrameRef, entry: DataFile) -> Sample:
        cached = self._raw_cache.get(ref.file)
        if cached is None:
            paths = raw_paths_for_annotation(entry.path)
            seq = read_sequence_proto(paths.annotation)
            cached = (
                paths,
                seq,
                objects_by_id(seq, str(paths.annotation)),
                VideoFrames(paths.video),
            )
            self._raw_cache[ref.file] = cached
            if len(self._raw_cache) > 4:
                _, old = self._raw_cache.popitem(last=False)
                old[3].close()
        paths, seq, objects, video = cached
        fa = seq.frame_annotations[ref.frame]
        where = f"{paths.annotation}: frame annotation {ref.frame} (frame_id {fa.frame_id})"
        try:
            image = video.frame(int(fa.frame_id))
        except DataFormatError as err:
            raise DataFormatError(f"{where}: {err}") from None
        return decode_frame_annotation(
            fa,
            image,
            objects=objects,
            category=category_from_path(paths.annotation) or "unknown",
            sequence_id=sequence_id_for(paths.annotation),
            where=where,
            stats=self.stats,
        )

    def close(self) -> None:
        self._after_fork()
        for f in self._handles.values():
            f.close()
        self._handles = {}
        for c in self._raw_cache.values():
            c[3].close()
        self._raw_cache.clear()

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_handles"], state["_seq_cache"], state["_raw_cache"] = (
            {},
            OrderedDict(),
            OrderedDict(),
        )
        return state

    def paths(self) -> Iterable[Path]:
        return (e.path for e in self.files)
