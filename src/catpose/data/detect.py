"""Which Objectron form a file or folder holds.

Forms: ``"example"`` (TFRecord of tf.train.Example), ``"sequence"`` (TFRecord of
tf.train.SequenceExample) and ``"raw"`` (``annotations/…/j.pbdata`` with its video).

Detection reads bytes, not names: a TFRecord is recognised by a valid length CRC in its first
header, and its payload type by the first protobuf fields of the first record (an Example's
field 1 is ``features``; a SequenceExample has ``feature_lists``, field 2). Files in ``videos/``
and ``index/`` folders, hidden files and ``*.tmp`` are not data entries.

A file that *looks like* a shard but whose first header is broken is never left out silently:
it is listed (its form taken from the first valid record found by resynchronisation, else
``"example"``) so that the reader reports it by name — an error, or with ``skip_bad`` a counted
skip. It looks like a shard if its name is ``…-NNNNN-of-NNNNN`` or ends in ``.tfrecord`` /
``.tfrecords`` / ``.record``, or if it has no known non-data suffix and binary content (a NUL
byte or invalid UTF-8 in its first 4 KiB). Text files such as ``README`` are not data.
"""

from __future__ import annotations

import os
import re
import struct
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from catpose.data.errors import DataFormatError
from catpose.data.example_proto import read_varint
from catpose.data.index import SHARD_NAME
from catpose.data.tfrecord import find_next_record, masked_crc32c

Form = Literal["example", "sequence", "raw"]

#: Suffixes that are never TFRecord shards (skipped when walking a folder).
_NOT_DATA = {
    ".json",
    ".jsonl",
    ".md",
    ".txt",
    ".yaml",
    ".yml",
    ".png",
    ".jpg",
    ".jpeg",
    ".py",
    ".csv",
    ".mov",
    ".mp4",
    ".tmp",
    ".log",
    ".npz",
    ".npy",
    ".pt",
    ".pth",
    ".onnx",
    ".html",
    ".gz",
    ".zip",
    ".tar",
    ".pyc",
    ".so",
    ".sh",
    ".ipynb",
    ".pbtxt",
    ".bmp",
    ".gif",
    ".webp",
    ".tif",
    ".tiff",
    # meshes and renders (catpose photoreal keeps its scenes beside the records it writes)
    ".ply",
    ".obj",
    ".mtl",
    ".blend",
    ".exr",
    ".hdr",
}

_SHARD_LIKE_NAME = re.compile(r"-\d+-of-\d+$")
_TFRECORD_SUFFIXES = (".tfrecord", ".tfrecords", ".record")


@dataclass(frozen=True)
class DataFile:
    """One data entry: a TFRecord shard or a raw annotation file, with its form."""

    path: Path
    form: Form


def tfrecord_payload_kind(path: str | os.PathLike, offset: int = 0) -> Form | None:
    """``"example"``/``"sequence"`` for a TFRecord file, None if it is not one.

    Looks at the record whose header starts at byte ``offset`` (default: the first). An empty
    file counts as an (empty) Example shard.
    """
    with open(path, "rb") as f:
        f.seek(offset)
        header = f.read(12)
        if not header:
            return "example"
        if len(header) < 12:
            return None
        length, crc = struct.unpack("<QI", header)
        if crc != masked_crc32c(header[:8]):
            return None
        head = f.read(min(length, 32))
        if not head:
            return "example"
        try:
            tag, pos = read_varint(head, 0)
            if tag == 0x12:
                return "sequence"
            if tag != 0x0A:
                return "example"  # not a valid Example either; the reader will say so
            n, pos = read_varint(head, pos)
            if pos + n >= length:
                return "example"
            f.seek(offset + 12 + pos + n)
            nxt = f.read(1)
        except IndexError:
            return "example"
        return "sequence" if nxt == b"\x12" else "example"


def detect_file(path: str | os.PathLike) -> DataFile:
    """The form of one file; raises DataFormatError if it is none of Objectron's."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{p}: no such file")
    if p.name == "geometry.pbdata":
        raise DataFormatError(
            f"{p}: a geometry.pbdata stream is read with its annotation file; point at "
            "annotations/{class}/batch-i/j.pbdata or the dataset folder"
        )
    if p.suffix == ".pbdata":
        return DataFile(p, "raw")
    kind = tfrecord_payload_kind(p)
    if kind is None and _looks_like_shard(p):
        kind = _broken_shard_kind(p)
    if kind is None:
        raise DataFormatError(
            f"{p}: not an Objectron file (neither a TFRecord shard with a valid header CRC nor an "
            "annotations/…/j.pbdata Sequence)"
        )
    return DataFile(p, kind)


def _is_binary(p: Path) -> bool:
    with open(p, "rb") as f:
        head = f.read(4096)
    if b"\x00" in head:
        return True
    try:
        head.decode("utf-8")
    except UnicodeDecodeError as err:
        return err.start < len(head) - 4  # not just a multi-byte character cut at the end
    return False


def _looks_like_shard(p: Path) -> bool:
    """Shard-like name, a TFRecord suffix, or binary content without a known non-data suffix."""
    if SHARD_NAME.match(p.name) or _SHARD_LIKE_NAME.search(p.name):
        return True
    if p.suffix.lower() in _TFRECORD_SUFFIXES:
        return True
    return p.suffix.lower() not in _NOT_DATA and _is_binary(p)


def _broken_shard_kind(p: Path) -> Form:
    """Form of a shard whose first header is broken: that of its first valid record, if any."""
    with open(p, "rb") as f:
        nxt = find_next_record(f, 1)
    kind = tfrecord_payload_kind(p, nxt) if nxt is not None else None
    return kind or "example"


def _walk(root: Path) -> Iterable[Path]:
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(
            d for d in dirnames if not d.startswith(".") and d not in ("videos", "index")
        )
        for name in sorted(filenames):
            if name.startswith(".") or Path(name).suffix.lower() in _NOT_DATA:
                continue
            yield Path(dirpath) / name


def detect(path: str | os.PathLike | Iterable[str | os.PathLike]) -> list[DataFile]:
    """All data entries in a file, a folder (recursively, sorted) or a list of those.

    Raises:
        FileNotFoundError: a path does not exist.
        DataFormatError: a named file is not Objectron data, or a folder holds none.
    """
    if not isinstance(path, (str, os.PathLike)):
        out: list[DataFile] = []
        for p in path:
            out.extend(detect(p))
        return out
    p = Path(path)
    if p.is_file():
        return [detect_file(p)]
    if not p.is_dir():
        raise FileNotFoundError(f"{p}: no such file or folder")
    entries = []
    for f in _walk(p):
        if f.suffix == ".pbdata":
            if f.name != "geometry.pbdata" and "annotations" in f.parts:
                entries.append(DataFile(f, "raw"))
            continue
        kind = tfrecord_payload_kind(f)
        if kind is not None:
            entries.append(DataFile(f, kind))
        elif _looks_like_shard(f):
            # broken first header: listed so that the reader names it (error or counted skip)
            entries.append(DataFile(f, _broken_shard_kind(f)))
    if not entries:
        raise DataFormatError(
            f"{p}: no Objectron data found (expected TFRecord shards or annotations/{{class}}/batch-i/j.pbdata)"
        )
    return entries


def detect_form(path: str | os.PathLike) -> set[str]:
    """The set of forms found at ``path`` (e.g. ``{"example"}``)."""
    return {e.form for e in detect(path)}
