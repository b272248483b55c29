"""A tiny model overfits a handful of synthetic frames (slow): loss falls and AP@0.5 3D IoU on
those frames (through the project's predictor + evaluator) becomes high."""

from __future__ import annotations

import os

import pytest
import torch

from catpose.config import config_from_dict
from catpose.engine.train import train


@pytest.mark.slow
def test_tiny_model_overfits(painted, tmp_path):
    torch.set_num_threads(int(os.environ.get("CATPOSE_TEST_THREADS", "2")))
    frames = painted(8, seed=0, size=(96, 128), categories=("cup", "shoe"))
    cfg = config_from_dict({
        "name": "overfit",
        "data": {"workers": 0, "flip": 0.0, "scale_min": 1.0, "scale_max": 1.0, "shift": 0.0,
                 "color_jitter": 0.0, "pca_lighting": 0.0},
        "model": {"categories": ["cup", "shoe"], "backbone": "resnet18", "max_stride": 16,
                  "deform": False, "head_conv": 64, "gru": False, "input_size": [96, 128]},
        "train": {"batch_size": 8, "max_steps": 400, "epochs": 100000, "optimizer": "adamw",
                  "lr": 2e-3, "schedule": "cosine", "warmup_steps": 20, "run_root": str(tmp_path),
                  "log_every": 50, "tensorboard": False, "checkpoint_every_min": 0},
        "eval": {"every_min": 0},
    })  # fmt: skip
    result = train(cfg, train_frames=frames, val_frames=frames)
    assert result.final_loss < 1.5, result
    assert result.metrics["ap_iou50"] >= 0.9, result.metrics  # the bar
