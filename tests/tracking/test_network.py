"""The cue network: shapes per cue set, zero-contribution warm start, loading as a CueModel."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import torch

from catpose.config import ModelConfig
from catpose.models.checkpoint import load_checkpoint, save_checkpoint
from catpose.tracking.cues import CueConfig
from catpose.tracking.model import OPTIONAL_HEADS, CueModel
from catpose.tracking.network import (
    CUE_CHECKPOINT_KIND,
    TRACK_HEADS,
    CueNet,
    TrackNetConfig,
    load_cue_model,
    warm_start,
)

BUNDLED = Path(__file__).resolve().parents[2] / "src/catpose/assets/weights/cpu_cup_mug_shoe/best.pt"

TINY = ModelConfig(categories=("cup", "shoe"), backbone="resnet18", max_stride=16, neck="fpn",
                   deform=False, neck_channels=32, head_conv=32, gru=False, input_size=(64, 64))

CUE_SETS = {
    "rgb_only": CueConfig(cue_set="none"),
    "prev_image": CueConfig(prev_image=True, heatmaps=False, fields=False),
    "heatmaps": CueConfig(heatmaps=True, fields=False),
    "heatmaps_fields": CueConfig(),
    "centerposetrack": CueConfig(cue_set="centerposetrack"),
}


@pytest.mark.parametrize("name", list(CUE_SETS))
@pytest.mark.parametrize("fusion,depth,tdepth", [("sum", -1, 1), ("concat", 1, 0)])
def test_output_shapes_for_each_cue_set(name, fusion, depth, tdepth):
    cues = CUE_SETS[name]
    net = CueNet(TINY, TrackNetConfig(cues=cues, fusion=fusion, fusion_depth=depth, transformer_depth=tdepth,
                                      cue_channels=(8, 16), transformer_heads=2))
    expected_channels = {"rgb_only": 0, "prev_image": 3, "heatmaps": 9, "heatmaps_fields": 25, "centerposetrack": 12}
    assert cues.num_channels == expected_channels[name]
    out = net(torch.randn(2, 3, 64, 96), torch.randn(2, cues.num_channels, 64, 96))
    sizes = {"hm": 2, "wh": 2, "reg": 2, "hm_hp": 8, "hp_offset": 2, "hps": 16, "scale": 3, **OPTIONAL_HEADS}
    assert set(out) == set(sizes)
    for k, v in out.items():
        assert tuple(v.shape) == (2, sizes[k], 16, 24), k
    assert (net.cue_encoder is None) == (name == "rgb_only")
    assert len(net.fuse) == (0 if name == "rgb_only" else (3 if depth == -1 else 1))  # strides 4, 8, 16


def test_point_heads_equal_the_dense_maps_at_those_pixels():
    """run_sparse: the dense heads as before, the tracking heads and the centre-peak estimator
    heads only where sampled, with the dense maps' values there (borders included: the head's
    zero padding is reproduced); decoding with them gives the dense maps' detections."""
    from catpose.inference.decode import decode
    from catpose.tracking.network import CENTRE_PEAK_HEADS, CueNetModel

    torch.manual_seed(0)
    net = CueNet(TINY, TrackNetConfig(cue_channels=(8, 16), transformer_depth=1, transformer_heads=2))
    for p in net.parameters():  # non-trivial tracking heads (they start near zero)
        p.data.add_(0.05 * torch.randn_like(p))
    model = CueNetModel(net)
    x, c = torch.randn(1, 3, 64, 96), torch.rand(1, 25, 64, 96)
    dense = model(x, c)
    maps, sample = model.run_sparse(x, c)
    point = tuple(h for h in CENTRE_PEAK_HEADS if h in net.estimator_heads) + TRACK_HEADS
    assert model.point_heads == point and {"reg", "hps", "scale"} <= set(point)
    assert set(maps) == set(dense) - set(point) and {"hm", "hm_hp"} <= set(maps)
    for k, v in maps.items():
        torch.testing.assert_close(v, dense[k])
    pts = [(0, 0), (23, 15), (0, 15), (23, 0), (7, 9)]
    for xy in pts:
        for name in point:
            want = dense[name][0, :, xy[1], xy[0]].double().numpy()
            got = sample(name, xy)
            assert got.shape == want.shape and abs(got - want).max() < 1e-5 * (1 + abs(want).max()), (name, xy)
    batch = sample.at("hps", torch.tensor(pts))
    want = torch.stack([dense["hps"][0, :, y, x] for x, y in pts])
    torch.testing.assert_close(batch, want, atol=1e-5, rtol=1e-5)
    assert sample("hm", (0, 0)) is None and sample.at("hm", torch.tensor(pts)) is None  # not point heads
    maps = {**maps, "hm": maps["hm"] + 4.0 * (torch.rand_like(maps["hm"]) > 0.97)}  # some peaks
    dense = {**dense, "hm": maps["hm"]}
    a, b = decode(dense)[0], decode(maps, point_heads=sample.at)[0]
    assert len(a) >= 3 and len(a) == len(b)
    for f in ("scores", "centers", "sizes", "keypoints_disp", "dims"):
        np.testing.assert_allclose(getattr(b, f), getattr(a, f), atol=1e-5, err_msg=f)
    with pytest.raises(ValueError, match="needs a batch of one image"):
        decode({k: v.expand(2, -1, -1, -1) for k, v in maps.items()}, point_heads=sample.at)
    with pytest.raises(ValueError, match="no 'hps' head"):
        decode({k: v for k, v in maps.items()}, point_heads=lambda name, xy: None)
    with pytest.raises(ValueError, match="outside the 24x16 output map"):
        net.sample_heads(net.forward_sparse(x, c, TRACK_HEADS)[1], TRACK_HEADS, torch.tensor([[24, 0]]))


def test_estimator_reuses_the_cue_networks_encoder_maps_only_when_they_are_its_own():
    """share_backbone: a cue network warm-started from the estimator (frozen encoder) hands its
    encoder maps to the estimator, whose outputs from them equal its own forward pass; one changed
    encoder weight and the tracker does not share."""
    from catpose.inference.predictor import Predictor
    from catpose.tracking.network import CueNetModel
    from catpose.tracking.tracker import _shared_backbone_estimator

    est, cfg, _ = load_checkpoint(BUNDLED)
    model_cfg = dataclasses.replace(cfg.model, pretrained=False)
    net = CueNet(model_cfg, TrackNetConfig(transformer_depth=1))
    warm_start(net, BUNDLED)
    model, pred = CueNetModel(net), Predictor.from_checkpoint(BUNDLED)
    h, w = model_cfg.input_size
    x, c = torch.randn(1, 3, h, w), torch.rand(1, 25, h, w)
    _, sampler = model.run_sparse(x, c)
    shared = _shared_backbone_estimator(pred, model)
    assert shared is pred.backend.model
    with torch.inference_mode():
        got = shared.forward_from_backbone(sampler.backbone_features)
    want = pred.backend(x.numpy())
    assert set(got) == set(want)
    for k in want:
        torch.testing.assert_close(got[k], want[k], atol=1e-5, rtol=1e-5)
    with torch.no_grad():
        next(net.backbone.parameters()).view(-1)[0] += 1e-3
    assert _shared_backbone_estimator(pred, model) is None


def test_wrong_cue_channels_is_a_clear_error():
    net = CueNet(TINY, TrackNetConfig(cue_channels=(8,), transformer_depth=0))
    with pytest.raises(ValueError, match=r"expected cues of shape \(1, 25, 64, 64\)"):
        net(torch.randn(1, 3, 64, 64), torch.randn(1, 9, 64, 64))


def test_config_errors_name_the_field():
    with pytest.raises(ValueError, match="tracknet.fusion"):
        TrackNetConfig(fusion="add")
    with pytest.raises(ValueError, match="tracknet.heads"):
        TrackNetConfig(heads=("tracking", "offsets"))
    with pytest.raises(ValueError, match="transformer_heads"):
        CueNet(TINY, TrackNetConfig(transformer_heads=3))  # 256 bottleneck channels


@pytest.mark.parametrize("fusion", ["sum", "concat"])
def test_warm_start_reproduces_the_estimator_then_training_moves_it(fusion):
    est, cfg, _ = load_checkpoint(BUNDLED)
    model_cfg = dataclasses.replace(cfg.model, pretrained=False, input_size=(64, 96))
    net = CueNet(model_cfg, TrackNetConfig(fusion=fusion, transformer_depth=1))
    report = warm_start(net, BUNDLED)
    assert any(n.startswith("backbone.") for n in report.loaded)
    assert any(n.startswith("cue_encoder.") for n in report.skipped)
    assert not any(n.startswith(("backbone.", "neck.")) for n in report.skipped)
    net.eval()
    torch.manual_seed(0)
    x, cues = torch.randn(1, 3, 96, 64), torch.rand(1, 25, 96, 64)
    with torch.no_grad():
        ref, out = est(x), net(x, cues)
        for k in ref:
            assert torch.allclose(ref[k], out[k], atol=1e-4, rtol=1e-4), k
        # the cue branch matters once its fusion weights leave zero
        for f in net.fuse:
            f.proj.weight.add_(0.05)
        moved = net(x, cues)
    assert (moved["hm"] - ref["hm"]).abs().max() > 1e-3


def test_warm_start_rejects_a_different_layout(tmp_path):
    from catpose.config import ExperimentConfig
    from catpose.models.centerpose import build_model

    other = dataclasses.replace(TINY, neck="dla_up")
    path = save_checkpoint(tmp_path / "x.pt", build_model(other), ExperimentConfig(model=other))
    net = CueNet(dataclasses.replace(TINY, neck_channels=16), TrackNetConfig(transformer_depth=0))
    with pytest.raises(ValueError, match="warm start"):
        warm_start(net, path)


def test_checkpoint_loads_as_a_cue_model(tmp_path):
    from catpose.config import ExperimentConfig
    from catpose.tracking.training import TrackExperimentConfig

    cfg = TrackExperimentConfig(model=TINY, tracknet=TrackNetConfig(cues=CueConfig(cue_set="centerposetrack"),
                                                                    transformer_depth=1, transformer_heads=2))
    net = CueNet(TINY, cfg.tracknet)
    path = save_checkpoint(tmp_path / "model.pt", net, cfg, kind=CUE_CHECKPOINT_KIND)
    model = load_cue_model(path)
    assert isinstance(model, CueModel)
    assert model.cue_config.cue_set == "centerposetrack"
    assert set(TRACK_HEADS) <= set(model.info.heads)
    x, c = torch.randn(1, 3, 64, 64), torch.randn(1, 12, 64, 64)
    net.eval()
    with torch.no_grad():
        assert torch.allclose(model(x, c)["hm"], net(x, c)["hm"])
    # a single-frame checkpoint is refused with a pointer to --weights
    from catpose.models.centerpose import build_model

    single = save_checkpoint(tmp_path / "sf.pt", build_model(TINY), ExperimentConfig(model=TINY))
    with pytest.raises(ValueError, match="not a cue-model checkpoint"):
        load_cue_model(single)
    with pytest.raises(FileNotFoundError):
        load_cue_model(tmp_path / "missing.pt")


@pytest.mark.slow
def test_tracker_takes_a_cue_checkpoint_path(tmp_path):
    from catpose.tracking.tracker import Tracker
    from catpose.tracking.training import TrackExperimentConfig

    _, cfg, _ = load_checkpoint(BUNDLED)
    tcfg = TrackExperimentConfig(model=cfg.model, tracknet=TrackNetConfig(transformer_depth=0))
    net = CueNet(dataclasses.replace(cfg.model, pretrained=False), tcfg.tracknet)
    warm_start(net, BUNDLED)
    path = save_checkpoint(tmp_path / "model.pt", net, tcfg, kind=CUE_CHECKPOINT_KIND)
    tracker = Tracker(BUNDLED, cue_model=path)
    assert tracker.cue_model.cue_config == tcfg.tracknet.cues
    with pytest.raises(ValueError, match="not a cue-model checkpoint"):
        Tracker(BUNDLED, cue_model=BUNDLED)
