"""catpose.data: Objectron in all three of its forms, read into one typed :class:`Sample`.

Forms (detected from a file or folder, see :mod:`catpose.data.detect`):

- ``example``: TFRecord shards of ``tf.train.Example`` (``v1/records_shuffled``);
- ``sequence``: TFRecord shards of ``tf.train.SequenceExample`` (``v1/sequences``);
- ``raw``: ``annotations/{class}/batch-i/j.pbdata`` + ``videos/{class}/batch-i/j/video.MOV``
  + ``geometry.pbdata``.

Public API::

    read_samples(path, *, skip_bad=False, stats=None) -> Iterator[Sample]
    write_example_shard(path, samples, image_format="png") -> int
    write_sequence_shard(path, sequences, image_format="png") -> int
    write_raw_sequence(root, category, batch, index, samples, objects_world=None) -> RawSequencePaths
    ObjectronDataset(path_or_paths, *, transform=None, skip_bad=False)   # torch IterableDataset
    ObjectronMapDataset(paths, transform=None)                          # random access
    export_gt_jsonl(path_in, out_jsonl) -> int
    DataFormatError, ReadStats

The torch datasets are imported lazily (``import catpose.data`` does not import torch).
"""

from __future__ import annotations

from catpose.data.errors import DataFormatError, ReadStats
from catpose.data.objectron_records import (
    iter_example_shard,
    iter_sequence_shard,
    iter_sequences,
    write_example_shard,
    write_sequence_shard,
)

__all__ = [
    "DataFormatError",
    "ObjectronDataset",
    "ObjectronFrameIndex",
    "ObjectronMapDataset",
    "ReadStats",
    "detect_form",
    "export_gt_jsonl",
    "iter_example_shard",
    "iter_sequence_shard",
    "iter_sequences",
    "read_samples",
    "read_sequences",
    "write_example_shard",
    "write_raw_sequence",
    "write_sequence_shard",
]

_LAZY = {
    "ObjectronDataset": "catpose.data.dataset",
    "ObjectronMapDataset": "catpose.data.dataset",
    "ObjectronFrameIndex": "catpose.data.frame_index",
    "export_gt_jsonl": "catpose.data.export",
    "read_samples": "catpose.data.read",
    "read_sequences": "catpose.data.read",
    "detect_form": "catpose.data.detect",
    "write_raw_sequence": "catpose.data.objectron_raw_writer",
}


def __getattr__(name: str):
    mod = _LAZY.get(name)
    if mod is None:
        raise AttributeError(f"module 'catpose.data' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(mod), name)
