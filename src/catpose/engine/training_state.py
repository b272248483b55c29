"""The run folder's checkpoints: ``last.pt`` (full training state, for resume), ``best.pt``
(weights of the best validation) and ``model.pt`` (final weights).

The checkpoint file format itself (config + weights, atomic writes, loading a model) is
:mod:`catpose.models.checkpoint`'s; this module adds the optimiser / scaler state of a run.

All are ordinary catpose checkpoints (:func:`catpose.models.save_checkpoint`, atomic writes),
carrying besides the weights: ``step``, ``epoch``, ``train_time_s``, ``wall_time_s``,
``best_metric`` and the latest ``metrics``; ``last.pt`` also ``optimizer`` and ``scaler``.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import torch

from catpose.config import ExperimentConfig
from catpose.models.checkpoint import read_checkpoint, save_checkpoint, unwrap_model

log = logging.getLogger(__name__)

LAST = "last.pt"
BEST = "best.pt"
FINAL = "model.pt"


def save_training_state(run_dir: Path, name: str, model, cfg: ExperimentConfig, optimizer,
                        scaler, **state: Any) -> Path:
    return save_checkpoint(
        Path(run_dir) / name, model, cfg,
        optimizer=optimizer.state_dict(),
        scaler=scaler.state_dict() if scaler is not None else None,
        **state,
    )  # fmt: skip


def load_training_state(path: Path, model, optimizer=None, scaler=None,
                        map_location: str | torch.device = "cpu") -> dict[str, Any]:
    """Restore weights (and optimizer/scaler if given) from ``path``; return the other state."""
    data = read_checkpoint(path, map_location)
    unwrap_model(model).load_state_dict(data["model"])
    if optimizer is not None and data.get("optimizer"):
        optimizer.load_state_dict(data["optimizer"])
    if scaler is not None and data.get("scaler"):
        scaler.load_state_dict(data["scaler"])
    return {k: v for k, v in data.items() if k not in ("model", "optimizer", "scaler", "format")}
