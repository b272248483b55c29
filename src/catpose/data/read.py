"""One entry point for every form: :func:`read_samples` (frames) and :func:`read_sequences`."""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator

from catpose.data.detect import DataFile, detect
from catpose.data.errors import ReadStats
from catpose.data.index import Split, load_split
from catpose.data.objectron_raw import iter_raw_sequence, sequence_id_for
from catpose.data.objectron_records import iter_example_shard, iter_sequences
from catpose.structures import Sample

PathLike = str | os.PathLike
__all__ = ["iter_file", "read_samples", "read_sequences"]


def iter_file(
    entry: DataFile, *, skip_bad: bool = False, stats: ReadStats | None = None
) -> Iterator[Sample]:
    """Frames of one detected data file, streaming."""
    if entry.form == "example":
        return iter_example_shard(entry.path, skip_bad=skip_bad, stats=stats)
    if entry.form == "sequence":
        return (
            s for seq in iter_sequences(entry.path, skip_bad=skip_bad, stats=stats) for s in seq
        )
    if entry.form == "raw":
        return iter_raw_sequence(entry.path, skip_bad=skip_bad, stats=stats)
    raise ValueError(f"unknown form {entry.form!r}")  # pragma: no cover


def _split_ids(path: PathLike | Iterable[PathLike], split: Split | None) -> set[str] | None:
    if split is None:
        return None
    roots = [path] if isinstance(path, (str, os.PathLike)) else list(path)
    ids: set[str] = set()
    for r in roots:
        ids |= load_split(r, split) or set()
    if not ids:
        raise FileNotFoundError(
            f"{path}: split {split!r} requested but no index/*_annotations_{split} found"
        )
    return ids


def read_samples(
    path: PathLike | Iterable[PathLike],
    *,
    skip_bad: bool = False,
    stats: ReadStats | None = None,
    split: Split | None = None,
) -> Iterator[Sample]:
    """Stream every annotated frame under ``path`` (file, folder or list), any form.

    Args:
        path: a TFRecord shard, a raw annotation file, a folder of either, or a list.
        skip_bad: skip corrupt records/frames (counted in ``stats``) instead of raising.
        stats: receives counts of frames read and items skipped.
        split: ``"train"``/``"test"``: keep only sequences listed in the index files found
            at or above ``path`` (frames of record shards are filtered by their sequence id).

    Raises:
        DataFormatError: on the first bad record unless ``skip_bad`` (names file, record, problem).
    """
    stats = stats if stats is not None else ReadStats()
    ids = _split_ids(path, split)
    for entry in detect(path):
        if ids is not None and entry.form == "raw" and sequence_id_for(entry.path) not in ids:
            continue
        for s in iter_file(entry, skip_bad=skip_bad, stats=stats):
            if ids is None or s.sequence_id in ids:
                yield s


def read_sequences(
    path: PathLike | Iterable[PathLike], *, skip_bad: bool = False, stats: ReadStats | None = None
) -> Iterator[list[Sample]]:
    """Stream whole videos: consecutive frames with one ``sequence_id`` form one list.

    SequenceExample records and raw sequences are videos already; Example shards are grouped by
    runs of equal ``sequence_id`` (``records_shuffled`` is shuffled, so expect short runs).
    """
    stats = stats if stats is not None else ReadStats()
    for entry in detect(path):
        if entry.form == "sequence":
            yield from iter_sequences(entry.path, skip_bad=skip_bad, stats=stats)
            continue
        run: list[Sample] = []
        for s in iter_file(entry, skip_bad=skip_bad, stats=stats):
            if run and s.sequence_id != run[-1].sequence_id:
                yield run
                run = []
            run.append(s)
        if run:
            yield run
