"""The head table is the one source of every head's layout: config, model, targets, oracle, losses."""

from __future__ import annotations

import dataclasses

import torch

from catpose.config import LossWeights, config_from_dict
from catpose.data.fixtures import make_fixture_samples
from catpose.data.targets import build_targets
from catpose.data.transforms import Augmenter
from catpose.engine.losses import TERM_ORDER
from catpose.heads import ALL_HEADS, HEADS, OUTPUT_STRIDE, PER_CLASS, head_channels
from catpose.inference.oracle import maps_from_targets
from catpose.models import build_model

CFG = config_from_dict({
    "model": {"categories": ["cup", "shoe"], "backbone": "resnet18", "max_stride": 16,
              "neck": "fpn", "deform": False, "gru": False, "head_conv": 32, "neck_channels": 32,
              "input_size": [64, 96]},
    "data": {"symmetry_variants": 1},
})


def test_config_reads_the_table():
    assert CFG.model.heads == ALL_HEADS and CFG.model.output_stride == OUTPUT_STRIDE
    fields = {f.name: f.default for f in dataclasses.fields(LossWeights)}
    assert fields == {name: spec.weight for name, spec in HEADS.items()}
    assert sorted(TERM_ORDER) == sorted(ALL_HEADS)


def test_model_outputs_have_the_table_channels():
    torch.manual_seed(0)
    model = build_model(CFG.model).eval()
    with torch.no_grad():
        out = model(torch.zeros(1, 3, 96, 64))
    assert tuple(out) == ALL_HEADS
    for name, t in out.items():
        assert t.shape == (1, head_channels(name, 2), 96 // OUTPUT_STRIDE, 64 // OUTPUT_STRIDE), name


def test_targets_and_oracle_maps_match_the_table():
    sample = Augmenter(CFG.data, CFG.model.input_size, train=False)(
        make_fixture_samples(1, 2, size=(48, 64), categories=["cup", "shoe"])[0])
    t = build_targets(sample, CFG)
    maps = maps_from_targets(t)
    for name, spec in HEADS.items():
        channels = head_channels(name, 2)
        assert maps[name].shape[1] == channels, name
        if spec.channels == PER_CLASS or spec.loss == "focal":
            assert t[name].shape[0] == channels, name  # a heatmap: (C, h, w)
        else:
            assert t[name].shape[-1] == channels, name  # per object (K, C) or per corner (K, 8, C)
