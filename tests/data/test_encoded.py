"""EncodedFrames: the frames of read_samples, frame for frame, held as their encoded records."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from catpose.config import ExperimentConfig, ModelConfig, config_from_dict
from catpose.data import (
    DataFormatError,
    ReadStats,
    read_samples,
    write_example_shard,
    write_sequence_shard,
)
from catpose.data.encoded import EncodedFrames
from catpose.data.fixtures import assert_samples_close
from catpose.data.objectron_records import encode_example
from catpose.data.proto import example_pb2
from catpose.data.tfrecord import TFRecordWriter
from catpose.engine.training_data import TrainingDataset, load_frames


@pytest.fixture
def mixed_folder(tmp_path, sequences):
    """A folder of two Example shards (PNG and JPEG) and one SequenceExample shard."""
    write_example_shard(tmp_path / "a_train-00000-of-00002", sequences[0], image_format="png")
    write_example_shard(tmp_path / "a_train-00001-of-00002", sequences[1], image_format="jpeg")
    write_sequence_shard(tmp_path / "b_seq-00000-of-00001", [sequences[2]], image_format="png")
    return tmp_path


def test_same_frames_as_read_samples(mixed_folder):
    stats = ReadStats()
    held = EncodedFrames(mixed_folder, stats=stats)
    want = list(read_samples(mixed_folder))
    assert len(held) == len(want) == 12 and stats.frames == 12
    for a, b in zip(want, held, strict=True):
        assert_samples_close(a, b)
    assert_samples_close(want[-1], held[-1])
    for a, b in zip(want[2:5], held[2:5], strict=True):
        assert_samples_close(a, b)
    with pytest.raises(IndexError, match="frame 12 out of range"):
        held[12]


def test_holds_a_fraction_of_the_decoded_bytes(tmp_path):
    from catpose.data.fixtures import make_fixture_samples

    frames = make_fixture_samples(6, 2, seed=3, size=(192, 256))
    write_example_shard(tmp_path / "x_train-00000-of-00001", frames, image_format="jpeg")
    held = EncodedFrames(tmp_path)
    decoded = sum(s.image.nbytes for s in frames)
    assert 0 < held.nbytes < decoded / 3
    assert held[0].image.shape == frames[0].image.shape


def test_a_corrupt_record_is_reported_while_collecting(tmp_path, frames):
    path = tmp_path / "x_train-00000-of-00001"
    ex = example_pb2.Example.FromString(encode_example(frames[0]))
    del ex.features.feature["image/encoded"]
    with TFRecordWriter(path) as w:
        w.write(encode_example(frames[1]))
        w.write(ex.SerializeToString())
    with pytest.raises(DataFormatError, match=rf"{path.name}: record 1 at byte \d+"):
        EncodedFrames(path)


def test_training_batches_do_not_depend_on_how_frames_are_held(mixed_folder):
    cfg = ExperimentConfig(model=ModelConfig(categories=("bike", "book", "cup", "shoe", "chair", "laptop"),
                                             input_size=(64, 64), pretrained=False))
    cfg = dataclasses.replace(cfg, data=dataclasses.replace(cfg.data, train=(str(mixed_folder),)))
    items = {}
    for hold in ("decoded", "encoded", "disk"):
        ds = TrainingDataset(load_frames([str(mixed_folder)], hold=hold), cfg)
        torch.manual_seed(5)
        items[hold] = [ds[i] for i in (0, 7, 11)]
    assert isinstance(load_frames([str(mixed_folder)], hold="encoded"), EncodedFrames)
    for hold in ("encoded", "disk"):
        for a, b in zip(items["decoded"], items[hold], strict=True):
            assert a.keys() == b.keys()
            for k in a:
                np.testing.assert_array_equal(a[k].numpy(), b[k].numpy(), err_msg=f"{hold}: {k}")


def test_data_frames_is_checked():
    with pytest.raises(ValueError, match="frames: expected decoded, encoded or disk, got 'zipped'"):
        config_from_dict({"data": {"frames": "zipped"}})
    with pytest.raises(ValueError, match="data.frames: expected one of decoded, encoded, disk"):
        load_frames(["."], hold="zipped")
