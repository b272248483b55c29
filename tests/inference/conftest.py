"""Fixtures for the inference tests: a tiny random-init model and its checkpoint."""

from __future__ import annotations

import pytest
import torch
from inference_helpers import tiny_config

torch.set_num_threads(1)


@pytest.fixture(scope="session")
def tiny_model():
    """(model, cfg): a random-init tiny CenterPoseNet (96x64 input, 2 categories)."""
    from catpose.models.centerpose import build_model

    torch.manual_seed(0)
    cfg = tiny_config()
    return build_model(cfg.model).eval(), cfg


@pytest.fixture(scope="session")
def tiny_checkpoint(tmp_path_factory, tiny_model):
    from catpose.models.checkpoint import save_checkpoint

    model, cfg = tiny_model
    path = tmp_path_factory.mktemp("ckpt") / "tiny.pt"
    save_checkpoint(path, model, cfg, step=0)
    return path
