from __future__ import annotations

import pytest

from catpose.data import (
    DataFormatError,
    detect_form,
    read_samples,
    write_example_shard,
    write_raw_sequence,
    write_sequence_shard,
)
from catpose.data.detect import detect
from catpose.data.index import category_from_path, read_index, split_from_path, write_index
from catpose.data.read import read_sequences


@pytest.fixture()
def dataset(tmp_path, sequences, cup_sequence):
    """One tree with all three forms, like Objectron's bucket layout."""
    write_example_shard(
        tmp_path / "v1/records_shuffled/cup/cup_train-00000-of-00001",
        [s for q in sequences for s in q],
    )
    write_sequence_shard(tmp_path / "v1/sequences/cup/cup_test-00000-of-00001", sequences)
    write_raw_sequence(tmp_path / "raw", "cup", 1, 1, cup_sequence)
    (tmp_path / "README.md").write_text("not data")
    # a binary mesh beside the records (catpose photoreal's render/ folder): not a shard
    (tmp_path / "render").mkdir()
    (tmp_path / "render/part_0.ply").write_bytes(b"ply\nformat binary_little_endian 1.0\n\x00\x01\xff")
    return tmp_path


def test_detect_every_form(dataset):
    assert detect_form(dataset / "v1/records_shuffled") == {"example"}
    assert detect_form(dataset / "v1/sequences/cup/cup_test-00000-of-00001") == {"sequence"}
    assert detect_form(dataset / "raw") == {"raw"}
    assert detect_form(dataset / "raw/annotations/cup/batch-1/1.pbdata") == {"raw"}
    entries = detect(dataset)
    assert sorted(e.form for e in entries) == ["example", "raw", "sequence"]


def test_read_any_form_same_samples(dataset, sequences, cup_sequence):
    n = sum(len(q) for q in sequences)
    assert len(list(read_samples(dataset / "v1/records_shuffled"))) == n
    assert len(list(read_samples(dataset / "v1/sequences"))) == n
    assert len(list(read_samples(dataset))) == 2 * n + len(cup_sequence)
    assert [len(v) for v in read_sequences(dataset / "v1/records_shuffled")] == [
        len(q) for q in sequences
    ]


def test_not_objectron(tmp_path):
    f = tmp_path / "junk.bin"
    f.write_bytes(b"hello world, not a record")
    with pytest.raises(DataFormatError, match="junk.bin: not an Objectron file"):
        list(read_samples(f))
    with pytest.raises(FileNotFoundError):
        list(read_samples(tmp_path / "missing"))
    empty = tmp_path / "empty_dir"
    empty.mkdir()
    with pytest.raises(DataFormatError, match="no Objectron data found"):
        list(read_samples(empty))
    geo = tmp_path / "geometry.pbdata"
    geo.write_bytes(b"")
    with pytest.raises(DataFormatError, match="geometry.pbdata stream is read with its annotation"):
        list(read_samples(geo))


def test_index_files_and_split(dataset, sequences, cup_sequence):
    write_index(dataset / "raw", "cup", "train", ["cup/batch-1/1"])
    write_index(dataset / "raw", "cup", "test", ["cup/batch-1/2"])
    assert read_index(dataset / "raw/index/cup_annotations_train") == ["cup/batch-1/1"]
    assert len(list(read_samples(dataset / "raw", split="train"))) == len(cup_sequence)
    assert list(read_samples(dataset / "raw", split="test")) == []
    bad = dataset / "raw/index/cup_annotations_val"
    bad.write_text("not an id\n")
    with pytest.raises(
        DataFormatError, match="cup_annotations_val: line 1: expected 'class/batch-i/j'"
    ):
        read_index(bad)


def test_category_and_split_from_path():
    assert category_from_path("v1/records_shuffled/cup/cup_train-00000-of-00004") == "cup"
    assert category_from_path("x/cereal_box_test-00001-of-00002") == "cereal_box"
    assert category_from_path("annotations/chair/batch-3/12.pbdata") == "chair"
    assert category_from_path("somewhere/else") is None
    assert split_from_path("cup_test-00000-of-00002") == "test"
