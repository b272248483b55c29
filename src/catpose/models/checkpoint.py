"""Checkpoints: one self-describing file per model (config + weights + training state).

Layout (a dict saved with ``torch.save``)::

    {"format": "catpose-checkpoint-v1", "config": <ExperimentConfig as dict>,
     "model": <state_dict>, "categories": [...], **state}

``state`` holds whatever the caller adds (``step``, ``epoch``, ``optimizer``, ``metrics`` ...).
Writes are atomic (temporary file in the same folder + ``os.replace``), so a kill never leaves a
truncated checkpoint.
"""

from __future__ import annotations

import dataclasses
import os
import tempfile
from pathlib import Path
from typing import Any

import torch

from catpose.config import ExperimentConfig, config_from_dict, config_to_dict

FORMAT = "catpose-checkpoint-v1"


class CheckpointError(ValueError):
    """A file that is missing, unreadable or not a catpose checkpoint."""


def _unwrap(model: torch.nn.Module) -> torch.nn.Module:
    model = getattr(model, "module", model)  # DistributedDataParallel
    return getattr(model, "_orig_mod", model)  # torch.compile


def save_checkpoint(path: str | Path, model: torch.nn.Module, cfg: ExperimentConfig, *,
                    half: bool = False, **state: Any) -> Path:
    """Atomically write ``model``'s weights, the resolved ``cfg`` and ``state`` to ``path``.

    ``half=True`` stores floating-point weights as float16 (half the size; loading casts them
    back to the model's float32 parameters).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    net = _unwrap(model)
    weights = {k: v.detach().cpu() for k, v in net.state_dict().items()}
    if half:
        weights = {k: v.half() if v.is_floating_point() else v for k, v in weights.items()}
    payload = {
        "format": FORMAT,
        "config": config_to_dict(cfg),
        "model": weights,
        "categories": list(cfg.model.categories),
        **state,
    }
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            torch.save(payload, f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)  # mkstemp creates 0600
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def read_checkpoint(path: str | Path, map_location: str | torch.device = "cpu") -> dict:
    """Load and check the raw checkpoint dict (raises :class:`CheckpointError`)."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint not found: {path}")
    try:
        data = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as exc:
        raise CheckpointError(f"{path}: not a readable checkpoint ({type(exc).__name__}: {exc})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        fmt = data.get("format") if isinstance(data, dict) else type(data).__name__
        raise CheckpointError(f"{path}: not a catpose checkpoint (format {fmt!r}, expected {FORMAT!r})")
    for key in ("config", "model"):
        if key not in data:
            raise CheckpointError(f"{path}: catpose checkpoint without {key!r}")
    return data


def load_checkpoint(path: str | Path, map_location: str | torch.device = "cpu"):
    """Rebuild the model from a checkpoint.

    Returns:
        (model in eval mode, ExperimentConfig, extra state dict without format/config/model).
    """
    from catpose.models.centerpose import build_model

    data = read_checkpoint(path, map_location)
    try:
        cfg = config_from_dict(data["config"])
    except ValueError as exc:
        raise CheckpointError(f"{path}: invalid config inside checkpoint: {exc}") from None
    # The checkpoint holds every weight: never fetch the ImageNet initialisation again.
    model = build_model(dataclasses.replace(cfg.model, pretrained=False))
    try:
        model.load_state_dict(data["model"])
    except RuntimeError as exc:
        raise CheckpointError(f"{path}: weights do not match the saved config: {exc}") from None
    model.eval()
    extra = {k: v for k, v in data.items() if k not in ("format", "config", "model")}
    return model, cfg, extra
