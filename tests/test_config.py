"""Config parsing: YAML + overrides into frozen dataclasses, unknown keys rejected."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import yaml

from catpose.config import (
    ExperimentConfig,
    config_from_dict,
    config_to_dict,
    load_config,
    save_config,
)

CONFIGS = sorted((Path(__file__).parents[1] / "configs").glob("*.yaml"))


def test_defaults_are_the_paper():
    cfg = ExperimentConfig()
    assert cfg.model.backbone == "dla34" and cfg.model.deform and cfg.model.gru
    assert cfg.model.head_conv == 256 and cfg.model.input_size == (512, 512)
    assert cfg.train.loss_weights.wh == 0.1 and cfg.train.lr == 1.25e-4
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.model.backbone = "x"  # type: ignore[misc]


def test_overrides_and_types():
    cfg = config_from_dict({"model": {"input_size": [128, 160]}},
                           ["train.lr=3e-3", "model.gru=false", "model.categories=cup,shoe",
                            "train.loss_weights.wh=0.5", "name=x"])
    assert cfg.train.lr == 0.003 and cfg.model.gru is False
    assert cfg.model.categories == ("cup", "shoe") and cfg.model.input_size == (128, 160)
    assert cfg.train.loss_weights.wh == 0.5 and cfg.name == "x"
    assert config_from_dict(config_to_dict(cfg)) == cfg


@pytest.mark.parametrize(
    ("data", "overrides", "match"),
    [
        ({"modle": {}}, [], "did you mean 'model'"),
        ({}, ["model.backbon=x"], "did you mean 'backbone'"),
        ({}, ["train.lr=fast"], "train.lr: expected a number"),
        ({}, ["model.categories=[mugg]"], "unknown category 'mugg'; did you mean 'mug'"),
        ({}, ["model.categories=[cup,cup]"], "expected each category once"),
        ({}, ["model.input_size=[100,100]"], "multiples of 32"),
        ({}, ["model.heads=[wh]"], "'hm' is required"),
        ({}, ["train.optimizer=lamb"], "optimizer"),
        ({}, ["model.gru=maybe"], "true/false"),
        ({}, ["noequals"], "key.path=value"),
        ({}, ["data.blur=1.5"], "data.blur: expected a probability"),
        ({}, ["data.noise=-0.1"], "data.noise: expected a noise std"),
    ],
)
def test_bad_configs_are_rejected(data, overrides, match):
    with pytest.raises(ValueError, match=match):
        config_from_dict(data, overrides)


def test_yaml_round_trip_and_file_errors(tmp_path):
    cfg = config_from_dict({}, ["model.backbone=resnet18"])
    save_config(cfg, tmp_path / "c.yaml")
    assert load_config(tmp_path / "c.yaml") == cfg
    with pytest.raises(FileNotFoundError):
        load_config(tmp_path / "missing.yaml")
    (tmp_path / "bad.yaml").write_text("model: {backbone: resnet18\n")
    with pytest.raises(ValueError, match="bad.yaml"):
        load_config(tmp_path / "bad.yaml")


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.name)
def test_shipped_configs_parse(path):
    if "tracknet" in (yaml.safe_load(path.read_text()) or {}):  # a cue-network config (train-track)
        from catpose.tracking.training import load_track_config

        cfg = load_track_config(path)
    else:
        cfg = load_config(path)
    assert cfg.name


def test_decode_section_defaults_overrides_and_validation():
    from catpose.config import DecodeConfig

    assert config_from_dict({}).decode == DecodeConfig()  # configs written before the section
    cfg = config_from_dict({"decode": {"hm_threshold": 0.2}}, ["decode.strategy=heatmap"])
    assert (cfg.decode.hm_threshold, cfg.decode.strategy) == (0.2, "heatmap")
    assert config_from_dict(config_to_dict(cfg)) == cfg
    with pytest.raises(ValueError, match="did you mean 'hm_threshold'"):
        config_from_dict({}, ["decode.hm_thresh=0.2"])
    with pytest.raises(ValueError, match="did you mean 'disp_heatmap'"):
        config_from_dict({}, ["decode.strategy=disp_heatmaps"])


def test_bundled_checkpoint_without_decode_section_loads_with_defaults():
    from catpose.config import DecodeConfig
    from catpose.models.checkpoint import read_checkpoint
    from catpose.zoo import bundled_models

    weights = bundled_models().get("cpu_cup_mug_shoe")  # trained before configs had a decode section
    if weights is None:
        pytest.skip("no bundled cpu_cup_mug_shoe weights")
    data = read_checkpoint(weights)
    assert "decode" not in data["config"]
    assert config_from_dict(data["config"]).decode == DecodeConfig()
