"""Checkpoints and training states written while the backbone still held its never-run
stride-32 stages load into today's backbone, which drops them."""

from __future__ import annotations

import dataclasses

import pytest
import torch

from catpose.config import config_from_dict
from catpose.engine.optim import make_optimizer
from catpose.engine.training_state import load_training_state, save_training_state
from catpose.models import build_model, load_checkpoint
from catpose.models.backbones import create_backbone, keep_unused_stages
from catpose.models.checkpoint import save_checkpoint

torch.set_num_threads(2)


def _cfg(tmp_path):
    return config_from_dict({
        "name": "old",
        "model": {"categories": ["cup", "shoe"], "backbone": "efficientnet_lite0", "pretrained": False,
                  "max_stride": 16, "freeze_at": 4, "frozen_bn": True, "deform": False, "gru": False,
                  "head_conv": 32, "neck_channels": 32, "input_size": [64, 96]},
        "train": {"optimizer": "adamw", "lr": 1e-3, "run_root": str(tmp_path)},
    })  # fmt: skip


def test_lite0_at_stride_16_drops_the_stages_it_never_runs_with_identical_maps():
    with keep_unused_stages():
        old = create_backbone("efficientnet_lite0", max_stride=16)
    new = create_backbone("efficientnet_lite0", max_stride=16)
    assert new.dropped == ("body.blocks.5.", "body.blocks.6.") and old.dropped == ()
    assert not any(k.startswith("body.blocks.5.") for k in new.state_dict())
    assert sum(p.numel() for p in new.parameters()) < 0.3 * sum(p.numel() for p in old.parameters())
    new.load_state_dict(old.state_dict())  # the old layout's extra weights are ignored
    x = torch.randn(2, 3, 64, 96)
    for a, b in zip(old.eval()(x), new.eval()(x), strict=True):
        assert torch.equal(a, b)
    assert create_backbone("efficientnet_lite0", max_stride=32).dropped == ()
    broken = {k: v for k, v in old.state_dict().items() if not k.startswith("body.blocks.4.")}
    with pytest.raises(RuntimeError, match="Missing key"):  # a weight that is used is still required
        new.load_state_dict(broken)


def test_old_checkpoint_and_training_state_resume_on_the_new_layout(tmp_path):
    cfg = _cfg(tmp_path)
    with keep_unused_stages():
        old = build_model(cfg.model)
    opt = make_optimizer(cfg, old)
    x = torch.randn(2, 3, 96, 64)
    sum(o.float().mean() for o in old(x).values()).backward()
    opt.step()
    save_checkpoint(tmp_path / "best.pt", old, cfg)
    save_training_state(tmp_path, "last.pt", old, cfg, opt, None, step=1)
    model, _, _ = load_checkpoint(tmp_path / "best.pt")
    assert model.backbone.dropped
    new = build_model(dataclasses.replace(cfg.model))
    new_opt = make_optimizer(cfg, new)
    def rebuild():
        net = build_model(cfg.model)
        return net, make_optimizer(cfg, net)

    extra = load_training_state(tmp_path / "last.pt", new, new_opt, rebuild=rebuild)
    assert extra["step"] == 1
    old_names = {id(p): n for n, p in old.named_parameters()}
    new_params = dict(new.named_parameters())
    moved = 0
    for p, st in opt.state.items():
        name = old_names[id(p)]
        if name in new_params:
            torch.testing.assert_close(new_opt.state[new_params[name]]["exp_avg"], st["exp_avg"])
            moved += 1
    assert moved == len(new_opt.state) > 0
    with pytest.raises(ValueError):  # without rebuild the old optimizer state cannot be mapped
        load_training_state(tmp_path / "last.pt", new, make_optimizer(cfg, new))
