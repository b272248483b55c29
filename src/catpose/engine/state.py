"""What the training loop's parts share: the run's mutable state, the hook contract and the result.

Hooks (:mod:`catpose.engine.hooks`) see a :class:`LoopState` after every step and epoch; the
loop (:mod:`catpose.engine.train`) owns it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import torch

from catpose.config import ExperimentConfig
from catpose.engine.distributed import DistInfo


@dataclass
class LoopState:
    """Mutable state of one run (what hooks see)."""

    cfg: ExperimentConfig
    model: torch.nn.Module
    optimizer: torch.optim.Optimizer
    scaler: Any
    device: torch.device
    dist: DistInfo
    run_dir: Path
    steps_per_epoch: int
    step: int = 0
    epoch: int = 0
    images: int = 0
    train_time_s: float = 0.0
    wall_time_s: float = 0.0
    best_metric: float = -math.inf
    last_metrics: dict = field(default_factory=dict)
    stop: bool = False
    ema: Any = None  # catpose.engine.ema.ModelEMA when train.ema_decay > 0

    def deployed_model(self) -> torch.nn.Module:
        """The weights validation scores and ``best.pt`` / ``model.pt`` / snapshots hold: the
        moving average when ``train.ema_decay`` is set, else the trained network (unwrapped)."""
        if self.ema is not None:
            return self.ema.module
        from catpose.models.checkpoint import unwrap_model

        return unwrap_model(self.model)

    def snapshot(self) -> dict:
        return {
            "step": self.step, "epoch": self.epoch, "images": self.images,
            "train_time_s": self.train_time_s, "wall_time_s": self.wall_time_s,
            "best_metric": self.best_metric, "metrics": dict(self.last_metrics),
        }  # fmt: skip


class Hook(Protocol):
    def after_step(self, state: LoopState) -> None: ...
    def after_epoch(self, state: LoopState) -> None: ...


@dataclass(frozen=True)
class TrainResult:
    run_dir: Path
    steps: int
    epochs: int
    train_time_s: float
    images_per_s: float
    final_loss: float
    metrics: dict
