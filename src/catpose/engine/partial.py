"""Training part of a model (``train.trainable``): refit one head with everything else fixed."""

from __future__ import annotations

import dataclasses

import torch

from catpose.config import ExperimentConfig
from catpose.models import build_model


def _under(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


def check_trainable(model: torch.nn.Module, trainable: tuple[str, ...] | list[str]) -> tuple[str, ...]:
    """The names of ``trainable``, checked: ValueError for a name under which ``model`` has no
    parameter (the message lists the model's parts)."""
    prefixes = tuple(str(p).strip() for p in trainable)
    names = [n for n, _ in model.named_parameters()]
    unknown = [p for p in prefixes if not any(_under(n, p) for n in names)]
    if unknown:
        parts = sorted({".".join(n.split(".")[:2]) for n in names})
        raise ValueError(f"train.trainable: the model has no parameters under {unknown}; its parts: {', '.join(parts)}")
    return prefixes


def check_trainable_config(cfg: ExperimentConfig) -> None:
    """``cfg.train.trainable`` checked against the model ``cfg.model`` builds (without loading
    pretrained weights); nothing to check when it is empty. ValueError as :func:`check_trainable`."""
    if cfg.train.trainable:
        check_trainable(build_model(dataclasses.replace(cfg.model, pretrained=False)), cfg.train.trainable)


def restrict_training(model: torch.nn.Module, trainable: tuple[str, ...] | list[str]) -> list[str]:
    """Train only the parameters under the module names ``trainable`` (e.g. ``("heads.scale",)``).

    Every other parameter gets ``requires_grad = False``, and every module outside them (and not
    an ancestor of one) is put in eval mode before every forward pass in training mode, so that no
    BatchNorm outside the trained part updates its running statistics: the fixed part computes
    exactly what it did before training. Returns the names of the trained parameters.

    Raises:
        ValueError: a name under which the model has no parameter (the message lists its parts).
    """
    prefixes = check_trainable(model, trainable)
    trained = []
    for n, p in model.named_parameters():
        keep = p.requires_grad and any(_under(n, q) for q in prefixes)  # model.freeze_at still holds
        p.requires_grad_(keep)
        if keep:
            trained.append(n)
    fixed = [m for name, m in model.named_modules()
             if name and not any(_under(name, q) or _under(q, name) for q in prefixes)]

    def keep_fixed_in_eval(module: torch.nn.Module, _args) -> None:
        if module.training:
            for m in fixed:
                m.eval()

    # a forward pre-hook, not an override of train(): a deep copy of the model (the EMA's) keeps
    # its own train(), and its hook does nothing while the copy is in eval mode
    model.register_forward_pre_hook(keep_fixed_in_eval)
    return trained
