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
from collections.abc import Callable
from pathlib import Path
from typing import Any

import torch

from catpose.config import ExperimentConfig
from catpose.models.checkpoint import read_checkpoint, save_checkpoint, unwrap_model

log = logging.getLogger(__name__)

LAST = "last.pt"
BEST = "best.pt"
FINAL = "model.pt"
RAW_FINAL = "model_raw.pt"  # the trained weights when model.pt holds their moving average


def save_training_state(run_dir: Path, name: str, model, cfg: ExperimentConfig, optimizer,
                        scaler, **state: Any) -> Path:
    return save_checkpoint(
        Path(run_dir) / name, model, cfg,
        optimizer=optimizer.state_dict(),
        scaler=scaler.state_dict() if scaler is not None else None,
        **state,
    )  # fmt: skip


def load_training_state(path: Path, model, optimizer=None, scaler=None,
                        map_location: str | torch.device = "cpu",
                        rebuild: Callable[[], tuple[torch.nn.Module, torch.optim.Optimizer]] | None = None,
                        ) -> dict[str, Any]:
    """Restore weights (and optimizer/scaler if given) from ``path``; return the other state.

    An optimiser state written while the backbone still held its never-run stages (before
    2026-12-18; :class:`catpose.models.backbones.Backbone`) is mapped onto today's parameters by
    name when ``rebuild`` is given: it builds the run's network and optimiser afresh (it is called
    inside :func:`~catpose.models.backbones.keep_unused_stages`, so in the old layout).
    """
    data = read_checkpoint(path, map_location)
    unwrap_model(model).load_state_dict(data["model"])
    if optimizer is not None and data.get("optimizer"):
        saved = data["optimizer"]
        if rebuild is not None and _group_sizes(saved) != _group_sizes(optimizer.state_dict()):
            saved = _optimizer_state_without_dropped(path, saved, rebuild, unwrap_model(model), optimizer)
        optimizer.load_state_dict(saved)
    if scaler is not None and data.get("scaler"):
        scaler.load_state_dict(data["scaler"])
    return {k: v for k, v in data.items() if k not in ("model", "optimizer", "scaler", "format")}


def _group_sizes(optimizer_state: dict) -> list[int]:
    return [len(g["params"]) for g in optimizer_state["param_groups"]]


def _parameter_order(model: torch.nn.Module, optimizer: torch.optim.Optimizer) -> list[str]:
    """Names of the optimiser's parameters in its state's index order."""
    names = {id(p): n for n, p in model.named_parameters()}
    return [names[id(p)] for g in optimizer.param_groups for p in g["params"]]


def _optimizer_state_without_dropped(path: Path, saved: dict, rebuild, model, optimizer) -> dict:
    """``saved`` (an optimiser state of the old backbone layout) re-indexed for ``optimizer``."""
    from catpose.models.backbones import keep_unused_stages

    with keep_unused_stages():
        old_model, old_optimizer = rebuild()
    old_order = _parameter_order(old_model, old_optimizer)
    if len(old_order) != sum(_group_sizes(saved)):
        raise ValueError(f"--resume {path}: its optimizer state has {_group_sizes(saved)} parameters "
                         f"per group, this model {_group_sizes(optimizer.state_dict())} (and "
                         f"{len(old_order)} in the layout before unused backbone stages were dropped)")
    new_index = {n: i for i, n in enumerate(_parameter_order(model, optimizer))}
    state = {new_index[old_order[i]]: v for i, v in saved["state"].items() if old_order[i] in new_index}
    groups = [{**old_group, "params": group["params"]}
              for old_group, group in zip(saved["param_groups"], optimizer.state_dict()["param_groups"],
                                          strict=True)]
    log.info("--resume %s: optimizer state mapped onto the backbone without its unused stages", path)
    return {"state": state, "param_groups": groups}


#: Model keys that may change on ``--resume`` (they do not change the network or its weights).
_RESUMABLE_MODEL_KEYS = ("pretrained",)


def check_resume(cfg: ExperimentConfig, path: Path) -> None:
    """Refuse ``--resume`` of ``path`` (``run_dir/last.pt``) before anything is written when it
    is missing or was trained with another model config, naming each differing ``model.*`` key.

    Raises:
        FileNotFoundError: no checkpoint to resume.
        ValueError: the checkpoint's model config differs from ``cfg.model``.
    """
    from catpose.config import config_from_dict, config_to_dict
    from catpose.models.checkpoint import read_checkpoint

    if not path.is_file():
        raise FileNotFoundError(f"--resume: no checkpoint {path} (train without --resume to start "
                                f"this run)")
    saved = read_checkpoint(path).get("config", {}).get("model", {})
    try:  # defaults filled in for keys added since the run was started
        saved = config_to_dict(config_from_dict({"model": saved}).model)
    except ValueError:
        pass
    current = config_to_dict(cfg.model)
    diff = [k for k in sorted(set(saved) | set(current))
            if k not in _RESUMABLE_MODEL_KEYS and saved.get(k) != current.get(k)]
    if diff:
        changes = "; ".join(f"model.{k}: run has {saved.get(k)!r}, config has {current.get(k)!r}"
                            for k in diff)
        raise ValueError(f"--resume {path}: the model config differs from the run's ({changes}); "
                         f"resume with the run's model settings or start a new run with name=...")
