"""Every registered backbone gives a forward pass with the right shapes; neck/GRU/head options;
checkpoint round trip and errors."""

from __future__ import annotations

import dataclasses

import pytest
import torch

from catpose.config import config_from_dict
from catpose.heads import ALL_HEADS
from catpose.models import (
    BACKBONES,
    CheckpointError,
    build_model,
    create_backbone,
    load_checkpoint,
    save_checkpoint,
)
from catpose.models.gru import ConvGRU
from catpose.models.heads import HEATMAP_BIAS

torch.set_num_threads(1)

CHANNELS = {"hm": 2, "wh": 2, "reg": 2, "hm_hp": 8, "hp_offset": 2, "hps": 16, "scale": 3}


def _cfg(**model):
    base = {"categories": ["cup", "shoe"], "backbone": "resnet18", "deform": False, "head_conv": 32,
            "gru": False, "input_size": [64, 96]}
    return config_from_dict({"model": {**base, **model}})


@pytest.mark.parametrize("name", sorted(BACKBONES))
def test_backbone_registry_forward(name):
    bb = create_backbone(name, max_stride=32)
    assert bb.strides == (4, 8, 16, 32)
    feats = bb(torch.zeros(1, 3, 64, 96))
    for f, c, s in zip(feats, bb.channels, bb.strides, strict=True):
        assert f.shape == (1, c, 64 // s, 96 // s)


@pytest.mark.parametrize("name", ["efficientnet_lite0", "objectron_chair", "efficientnet_b0"])
def test_efficientnet_backbones_drop_the_stages_after_the_last_map_they_return(name):
    """Same maps as timm's forward over every stage, without holding or running the unused ones."""
    from catpose.models.backbones import keep_unused_stages

    with keep_unused_stages():
        full = create_backbone(name, max_stride=16).eval()
    bb = create_backbone(name, max_stride=16).eval()
    bb.load_state_dict(full.state_dict())
    assert len(bb.body.blocks) == bb._block_outputs[-1] + 1 == 5
    ran = []
    for i, block in enumerate(full.body.blocks):
        block.register_forward_hook(lambda *_, i=i: ran.append(i))
    x = torch.rand(2, 3, 64, 96)
    with torch.no_grad():
        ours = bb(x)
        reference = list(full.body(x))  # timm's forward
    assert len(ours) == len(reference) == 3
    assert all(torch.equal(a, b) for a, b in zip(ours, reference, strict=True))
    if name != "objectron_chair":  # its builder leaves out the stride-32 stages altogether
        assert max(ran) > 4 and bb.dropped  # timm's forward runs them; ours does not hold them
    else:
        assert bb.dropped == ()


def test_backbone_truncation_and_typo():
    assert create_backbone("resnet18", max_stride=16).strides == (4, 8, 16)
    with pytest.raises(ValueError, match="(?i)did you mean 'resnet18'"):
        create_backbone("resnet-18")


@pytest.mark.parametrize(
    "opts",
    [
        {},
        {"gru": True},
        {"neck": "fpn"},
        {"deform": True, "gru": True, "max_stride": 16},
        {"backbone": "mobilenetv3_small_100", "neck": "dla_up"},
        {"heads": ["hm", "hps", "scale"]},
    ],
)
def test_model_outputs(opts):
    cfg = _cfg(**opts)
    model = build_model(cfg.model)
    out = model(torch.zeros(2, 3, 96, 64))
    heads = opts.get("heads", ALL_HEADS)
    assert set(out) == set(heads) and set(model.head_names) == set(heads)
    for k, v in out.items():
        assert v.shape == (2, CHANNELS[k], 24, 16), k
    assert model.categories == ("cup", "shoe") and model.output_stride == 4


def test_heatmap_bias_and_group_norm():
    model = build_model(_cfg(gru=True).model)
    assert torch.allclose(model.heads["hm"].body[-1].bias, torch.full((2,), HEATMAP_BIAS))
    assert torch.allclose(model.heads["hm_hp"].body[-1].bias, torch.full((8,), HEATMAP_BIAS))
    assert isinstance(model.heads["hps"].body[1], torch.nn.GroupNorm)
    assert not any(isinstance(m, torch.nn.GroupNorm) for m in build_model(_cfg().model).modules())


def test_gru_any_size_and_zero_state():
    gru = ConvGRU(8, hidden=8, steps=3)
    for h, w in ((5, 7), (12, 4)):
        states = gru(torch.randn(1, 8, h, w))
        assert len(states) == 3 and all(s.shape == (1, 8, h, w) for s in states)
    # the first step from h0 = 0 is (z ⊙ n): differs from later steps with the same input
    assert not torch.allclose(states[0], states[1])


def test_input_checks():
    model = build_model(_cfg().model)
    with pytest.raises(ValueError, match="multiples of 32"):
        model(torch.zeros(1, 3, 90, 64))
    with pytest.raises(ValueError, match=r"\(B, 3, H, W\)"):
        model(torch.zeros(3, 96, 64))


def test_deform_conv_gradients_reach_offsets():
    cfg = _cfg(deform=True)
    model = build_model(cfg.model)
    out = model(torch.randn(1, 3, 96, 64))
    sum(v.float().abs().mean() for v in out.values()).backward()
    node = next(m for m in model.modules() if type(m).__name__ == "DeformConv")
    assert node.offset_mask.weight.grad is not None


def test_checkpoint_round_trip(tmp_path):
    cfg = _cfg(gru=True)
    model = build_model(cfg.model).eval()
    x = torch.randn(1, 3, 96, 64)
    path = save_checkpoint(tmp_path / "m.pt", model, cfg, step=7)
    assert not list(tmp_path.glob("*.tmp"))
    loaded, cfg2, extra = load_checkpoint(path)
    assert cfg2 == cfg and extra["step"] == 7 and extra["categories"] == ["cup", "shoe"]
    with torch.no_grad():
        a, b = model(x), loaded(x)
    assert all(torch.allclose(a[k], b[k]) for k in a)
    raw = torch.load(path, weights_only=True)
    assert raw["format"] == "catpose-checkpoint-v1" and raw["config"]["model"]["gru"] is True


def test_checkpoint_errors(tmp_path):
    with pytest.raises(CheckpointError, match="not found"):
        load_checkpoint(tmp_path / "missing.pt")
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="bad.pt"):
        load_checkpoint(bad)
    other = tmp_path / "other.pt"
    torch.save({"state_dict": {}}, other)
    with pytest.raises(CheckpointError, match="not a catpose checkpoint"):
        load_checkpoint(other)


def test_average_checkpoints_is_the_mean_of_the_weights(tmp_path):
    from catpose.cli import main
    from catpose.models import average_checkpoints

    cfg = _cfg()
    torch.manual_seed(0)
    a, b = build_model(cfg.model), build_model(cfg.model)
    seeded = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, seed=3))  # training may differ
    pa, pb = save_checkpoint(tmp_path / "a.pt", a, cfg), save_checkpoint(tmp_path / "b.pt", b, seeded)
    assert main(["average", str(pa), str(pb), "--out", str(tmp_path / "soup.pt")]) == 0
    soup, cfg2, extra = load_checkpoint(tmp_path / "soup.pt")
    assert cfg2 == cfg and extra["averaged_from"] == [str(pa), str(pb)]
    sa, sb, ss = a.state_dict(), b.state_dict(), soup.state_dict()
    for k, v in ss.items():
        want = (sa[k].double() + sb[k].double()) / 2 if v.is_floating_point() else sa[k]
        assert torch.allclose(v.double(), want.double(), atol=1e-7), k
    other = _cfg(head_conv=16)
    pc = save_checkpoint(tmp_path / "c.pt", build_model(other.model), other)
    with pytest.raises(CheckpointError, match="c.pt: config section 'model' differs"):
        average_checkpoints([pa, pc], tmp_path / "x.pt")
    with pytest.raises(CheckpointError, match="at least two"):
        average_checkpoints([pa], tmp_path / "x.pt")
    # a checkpoint written before a decode option existed decodes as its default: still one layout
    old = torch.load(pb, weights_only=False)
    del old["config"]["decode"]["upright_robust"]
    torch.save(old, tmp_path / "old.pt")
    average_checkpoints([pa, tmp_path / "old.pt"], tmp_path / "y.pt")
    robust = dataclasses.replace(cfg, decode=dataclasses.replace(cfg.decode, upright_robust=0.05))
    pr = save_checkpoint(tmp_path / "r.pt", b, robust)
    with pytest.raises(CheckpointError, match="section 'decode' differs .*field 'upright_robust': 0.05 vs 0.0"):
        average_checkpoints([pa, pr], tmp_path / "x.pt")
    assert main(["average", str(pa), str(tmp_path / "nope.pt"), "--out", str(tmp_path / "x.pt")]) == 2
    assert not (tmp_path / "x.pt").exists()
