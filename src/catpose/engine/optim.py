"""Optimiser and learning-rate schedule (``train.optimizer``, ``train.schedule``, warmup)."""

from __future__ import annotations

import math

import torch

from catpose.config import ExperimentConfig
from catpose.engine.state import LoopState


def make_optimizer(cfg: ExperimentConfig, model: torch.nn.Module) -> torch.optim.Optimizer:
    t = cfg.train
    decay, no_decay = [], []
    for p in model.parameters():
        if p.requires_grad:
            (no_decay if p.ndim <= 1 else decay).append(p)
    groups = [{"params": decay, "weight_decay": t.weight_decay}, {"params": no_decay, "weight_decay": 0.0}]
    if t.optimizer == "adam":
        return torch.optim.Adam(groups, lr=t.lr)
    if t.optimizer == "adamw":
        return torch.optim.AdamW(groups, lr=t.lr)
    return torch.optim.SGD(groups, lr=t.lr, momentum=0.9, nesterov=True)


def lr_factor(cfg: ExperimentConfig, state: LoopState) -> float:
    """Learning-rate multiplier for the current step (warmup × schedule)."""
    t = cfg.train
    f = 1.0
    if t.warmup_steps > 0:
        f *= min(1.0, (state.step + 1) / t.warmup_steps)
    if t.schedule == "step":
        f *= 0.1 ** sum(state.epoch >= e for e in t.lr_steps)
    elif t.schedule == "cosine":
        if t.max_steps > 0:
            p = state.step / t.max_steps
        elif t.time_budget_min > 0:
            p = state.train_time_s / (60.0 * t.time_budget_min)
        else:
            p = (state.step / max(state.steps_per_epoch, 1)) / max(t.epochs, 1)
        p = min(max(p, 0.0), 1.0)
        f *= 0.01 + 0.99 * 0.5 * (1.0 + math.cos(math.pi * p))
    return f
