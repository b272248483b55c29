"""Exponential moving average of a network's weights (``train.ema_decay``).

A shadow copy of the network whose floating-point parameters and buffers follow the trained
ones, ``ema ← d·ema + (1 − d)·w`` after every optimiser step, with the warm-up of
``d_n = min(d, (1 + n) / (10 + n))`` for the n-th update, so that the first updates do not
freeze the starting weights in. Integer buffers (BatchNorm's ``num_batches_tracked``) are copied.
The shadow is what validation scores and what ``best.pt`` / ``model.pt`` / snapshots hold when
the decay is set; the trained weights are kept beside it (``*_raw.pt``) for comparison.

    >>> import torch
    >>> net = torch.nn.Linear(2, 1)
    >>> ema = ModelEMA(net, decay=0.9)
    >>> with torch.no_grad():
    ...     _ = net.weight.add_(1.0)
    >>> ema.update(net)
    >>> ema.updates
    1
"""

from __future__ import annotations

import copy
from typing import Any

import torch


class ModelEMA:
    """Shadow weights of ``model`` (``module``: a frozen deep copy in eval mode).

    Args:
        model: the trained network (unwrapped: not DDP).
        decay: the decay ``d`` in (0, 1); the average's horizon is about ``1 / (1 - d)`` steps.
    """

    def __init__(self, model: torch.nn.Module, decay: float) -> None:
        if not 0.0 < decay < 1.0:
            raise ValueError(f"train.ema_decay: expected a decay in (0, 1), got {decay}")
        self.decay = float(decay)
        self.updates = 0
        self.module = copy.deepcopy(model).eval()
        for p in self.module.parameters():
            p.requires_grad_(False)

    def current_decay(self) -> float:
        """The decay the next update uses (warm-up: ``min(d, (1 + n) / (10 + n))``)."""
        return min(self.decay, (1.0 + self.updates) / (10.0 + self.updates))

    @torch.no_grad()
    def update(self, model: torch.nn.Module) -> None:
        """Move the shadow towards ``model``'s current weights (call after each optimiser step)."""
        d = self.current_decay()
        own = self.module.state_dict()
        for name, value in model.state_dict().items():
            target = own[name]
            if target.is_floating_point():
                target.lerp_(value.detach().to(target.dtype), 1.0 - d)
            else:
                target.copy_(value)
        self.updates += 1

    def state_dict(self) -> dict[str, Any]:
        """What ``last.pt`` keeps to resume the average: weights, update count and decay."""
        return {"weights": {k: v.detach().cpu() for k, v in self.module.state_dict().items()},
                "updates": self.updates, "decay": self.decay}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore :meth:`state_dict` (the decay stays the configured one)."""
        self.module.load_state_dict(state["weights"])
        self.updates = int(state.get("updates", 0))
