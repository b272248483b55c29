from __future__ import annotations

import dataclasses

import pytest
import torch
from torch.utils.data import DataLoader

from catpose.data import (
    ObjectronDataset,
    ObjectronMapDataset,
    write_example_shard,
    write_raw_sequence,
    write_sequence_shard,
)
from catpose.data.fixtures import assert_samples_close

torch.set_num_threads(1)


def _key(s):
    return f"{s.sequence_id}#{s.frame_id}"


@pytest.fixture(scope="module")
def roots(tmp_path_factory, sequences, cup_sequence):
    root = tmp_path_factory.mktemp("ds")
    flat = [s for q in sequences for s in q]
    write_example_shard(root / "ex/cup_train-00000-of-00002", flat[:7])
    write_example_shard(root / "ex/cup_train-00001-of-00002", flat[7:])
    write_sequence_shard(root / "seq/cup_train-00000-of-00001", sequences)
    write_raw_sequence(root / "raw", "cup", 1, 1, cup_sequence)
    write_raw_sequence(root / "raw", "cup", 1, 2, cup_sequence[:2])
    return root


@pytest.mark.parametrize("form", ["ex", "seq", "raw"])
def test_two_workers_disjoint_and_complete(roots, form):
    expected = sorted(_key(s) for s in ObjectronDataset(roots / form))
    ds = ObjectronDataset(
        roots / form, transform=lambda s: (_key(s), torch.utils.data.get_worker_info().id)
    )
    got = list(DataLoader(ds, batch_size=None, num_workers=2))
    keys = [k for k, _ in got]
    assert sorted(keys) == expected  # complete, and no frame twice
    assert len(set(keys)) == len(keys)
    by_worker = {w: {k for k, w2 in got if w2 == w} for w in (0, 1)}
    assert by_worker[0] and by_worker[1] and not (by_worker[0] & by_worker[1])


def test_map_dataset_random_access(roots, sequences, cup_sequence):
    flat = [s for q in sequences for s in q]
    raw = cup_sequence + [
        dataclasses.replace(s, sequence_id="cup/batch-1/2") for s in cup_sequence[:2]
    ]
    for form, ref in (("ex", flat), ("seq", flat), ("raw", raw)):
        ds = ObjectronMapDataset(roots / form)
        assert len(ds) == len(ref)
        for i in reversed(range(len(ds))):  # backwards: seeks (and reopens videos)
            assert_samples_close(ref[i], ds[i], raw=form == "raw")
    ds = ObjectronMapDataset([roots / "ex", roots / "seq"], transform=_key)
    assert len(ds) == 2 * len(flat)
    assert ds[len(flat)] == _key(flat[0])
    with pytest.raises(IndexError):
        ds[len(ds)]


def test_map_dataset_in_workers(roots):
    ds = ObjectronMapDataset(roots / "raw", transform=_key)
    ds[0]  # opens a decoder in the parent before forking
    got = list(DataLoader(ds, batch_size=None, num_workers=2, shuffle=True))
    assert sorted(got) == sorted(ds[i] for i in range(len(ds)))


def test_map_dataset_skip_bad(tmp_path, frames):
    from catpose.data.tfrecord import scan_offsets

    path = tmp_path / "cup_train-00000-of-00001"
    write_example_shard(path, frames[:3])
    off = scan_offsets(path)[1]
    raw = bytearray(path.read_bytes())
    raw[off + 30] ^= 1
    path.write_bytes(bytes(raw))
    ds = ObjectronMapDataset(path, transform=_key, skip_bad=True)
    assert ds[1] == _key(frames[2])
    assert ds.stats.skipped == 1
    from catpose.data import DataFormatError

    with pytest.raises(DataFormatError, match="data CRC mismatch"):
        ObjectronMapDataset(path)[1]


def test_ddp_ranks_split_the_stream(roots, monkeypatch):
    import torch.distributed as dist

    expected = sorted(_key(s) for s in ObjectronDataset(roots / "ex"))
    seen = []
    for rank in (0, 1):
        monkeypatch.setattr(dist, "is_initialized", lambda: True)
        monkeypatch.setattr(dist, "get_rank", lambda r=rank: r)
        monkeypatch.setattr(dist, "get_world_size", lambda: 2)
        seen.append([_key(s) for s in ObjectronDataset(roots / "ex")])
    assert seen[0] and seen[1] and not set(seen[0]) & set(seen[1])
    assert sorted(seen[0] + seen[1]) == expected
    monkeypatch.undo()
    assert len(list(ObjectronDataset(roots / "ex", shard_ranks=False))) == len(expected)


def test_truncated_shard_keeps_good_records(tmp_path, frames):
    from catpose.data import DataFormatError

    path = tmp_path / "cup_train-00000-of-00001"
    write_example_shard(path, frames[:4])
    path.write_bytes(path.read_bytes()[:-7])
    with pytest.raises(DataFormatError, match="record 3 at byte"):
        list(ObjectronDataset(path))
    ds = ObjectronDataset(path, skip_bad=True, transform=_key)
    assert list(ds) == [_key(s) for s in frames[:3]]
    assert ds.stats.skipped == 1
    m = ObjectronMapDataset(path, skip_bad=True)
    assert len(m) == 3 and m.stats.skipped == 1
