"""PyTorch datasets over Objectron data in any form.

- :class:`ObjectronDataset` (``IterableDataset``): streams frames; records are dealt out
  round-robin across DataLoader workers (``torch.utils.data.get_worker_info``) and, when
  ``torch.distributed`` is initialised, across ranks — each frame is seen by exactly one
  (rank, worker). The unit dealt out is a TFRecord record (one frame of an Example shard, one
  video of a SequenceExample shard) or a raw sequence; workers find their records by reading
  record headers only.
- :class:`ObjectronMapDataset` (map-style): ``len`` and ``ds[i]`` over an
  :class:`~catpose.data.frame_index.ObjectronFrameIndex`, so a sampler can shuffle.

Both apply ``transform(sample)`` (a :class:`~catpose.structures.Sample`) and return its result
(the Sample itself without a transform).
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator
from typing import Any

import torch
from torch.utils.data import Dataset, IterableDataset, get_worker_info

from catpose.data.detect import detect
from catpose.data.errors import DataFormatError, ReadStats
from catpose.data.frame_index import ObjectronFrameIndex
from catpose.data.index import category_from_path
from catpose.data.objectron_raw import iter_raw_sequence
from catpose.data.objectron_records import decode_example, decode_sequence_example
from catpose.data.tfrecord import read_record_at, scan_offsets
from catpose.structures import Sample

log = logging.getLogger(__name__)

__all__ = ["ObjectronDataset", "ObjectronMapDataset", "shard_position"]

Transform = Callable[[Sample], Any]


def shard_position(shard_ranks: bool = True) -> tuple[int, int]:
    """(this reader's index, number of readers) over DDP ranks × DataLoader workers."""
    rank, world = 0, 1
    if shard_ranks and torch.distributed.is_available() and torch.distributed.is_initialized():
        rank, world = torch.distributed.get_rank(), torch.distributed.get_world_size()
    info = get_worker_info()
    wid, nw = (info.id, info.num_workers) if info is not None else (0, 1)
    return rank * nw + wid, world * nw


class ObjectronDataset(IterableDataset):
    """Stream every frame of ``path_or_paths`` (file(s) or folder(s), any form).

    Args:
        path_or_paths: what :func:`catpose.data.read_samples` accepts.
        transform: ``Sample -> Any`` applied to every frame.
        skip_bad: skip corrupt records/frames (counted in ``self.stats`` of each worker).
        shard_ranks: also split across ``torch.distributed`` ranks when initialised.
    """

    def __init__(
        self,
        path_or_paths,
        *,
        transform: Transform | None = None,
        skip_bad: bool = False,
        shard_ranks: bool = True,
    ) -> None:
        super().__init__()
        self.files = detect(path_or_paths)
        self.transform = transform
        self.skip_bad = skip_bad
        self.shard_ranks = shard_ranks
        self.stats = ReadStats()

    def _apply(self, s: Sample):
        return self.transform(s) if self.transform is not None else s

    def _bad(self, err: DataFormatError) -> None:
        if not self.skip_bad:
            raise err
        self.stats.skip(err)

    def __iter__(self) -> Iterator[Any]:
        me, n = shard_position(self.shard_ranks)
        unit = -1
        for entry in self.files:
            path = str(entry.path)
            if entry.form == "raw":
                unit += 1
                if unit % n == me:
                    for s in iter_raw_sequence(
                        entry.path, skip_bad=self.skip_bad, stats=self.stats
                    ):
                        yield self._apply(s)
                continue
            offsets = scan_offsets(path, skip_bad=self.skip_bad, stats=self.stats)
            cat = category_from_path(path)
            with open(path, "rb", buffering=1 << 20) as f:
                for i, off in enumerate(offsets):
                    unit += 1
                    if unit % n != me:
                        continue
                    where = f"{path}: record {i} at byte {off}"
                    try:
                        data = read_record_at(f, path, off, i)
                        if entry.form == "example":
                            frames = [decode_example(data, where, cat, self.stats)]
                        else:
                            frames = list(
                                decode_sequence_example(
                                    data, where, cat, skip_bad=self.skip_bad, stats=self.stats
                                )
                            )
                    except DataFormatError as err:
                        self._bad(err)
                        continue
                    for s in frames:
                        self.stats.frames += 1
                        yield self._apply(s)


class ObjectronMapDataset(Dataset):
    """Random access to every frame of ``paths`` (shuffle with any sampler).

    Args:
        paths: file(s) or folder(s), any form.
        transform: ``Sample -> Any``.
        skip_bad: a corrupt frame is replaced by the next readable one (counted in ``stats``)
            instead of raising; broken files are left out of the index.

    Raw sequences decode their video forward from the last frame read (seeking back reopens
    it), so random access to raw videos is slow; convert them to shards for training.
    """

    def __init__(
        self, paths, transform: Transform | None = None, *, skip_bad: bool = False
    ) -> None:
        self.index = ObjectronFrameIndex(paths, skip_bad=skip_bad)
        self.transform = transform
        self.skip_bad = skip_bad

    @property
    def stats(self) -> ReadStats:
        return self.index.stats

    def __len__(self) -> int:
        return len(self.index)

    def sample(self, i: int) -> Sample:
        """The untransformed Sample ``i``."""
        n = len(self.index)
        if not -n <= i < n:
            raise IndexError(f"frame {i} out of range (dataset has {n} frames)")
        i %= n
        for k in range(n):
            try:
                return self.index.load((i + k) % n)
            except DataFormatError as err:
                if not self.skip_bad:
                    raise
                self.index.stats.skip(err)
        raise DataFormatError(f"no readable frame in {n} frames")

    def __getitem__(self, i: int):
        s = self.sample(i)
        return self.transform(s) if self.transform is not None else s
