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


def unwrap_model(model: torch.nn.Module) -> torch.nn.Module:
    """The network inside a ``DistributedDataParallel`` / ``torch.compile`` wrapper."""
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
    net = unwrap_model(model)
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
    _atomic_save(payload, path)
    return path


def _atomic_save(payload: dict, path: Path) -> None:
    """``torch.save`` to a temporary file beside ``path``, fsync, rename over ``path``."""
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


#: Config sections that fix a network's layout and decoding: averaged checkpoints must agree on them
#: (the rest — name, data, priors, train, seed ... — is how each run was trained and may differ).
LAYOUT_SECTIONS = ("model", "tracknet", "decode")


def _layout_section(config: dict, key: str):
    """A checkpoint config's section ``key``; the ``decode`` section with the fields it lacks at
    their defaults (a checkpoint written before a decode option existed decodes as its default)."""
    section = config.get(key)
    if key == "decode" and isinstance(section, dict):
        from catpose.config import DecodeConfig

        return {**config_to_dict(DecodeConfig()), **section}
    return section


def average_checkpoints(paths: list[str | Path], out: str | Path) -> Path:
    """Write the uniform average of the weights of several checkpoints of one network layout
    (a "model soup": e.g. fine-tunes of one warm start with different seeds or augmentations).

    Floating-point tensors are averaged (in float64, stored in the first checkpoint's dtype);
    integer ones (BatchNorm step counts) are the first checkpoint's. The result has the first
    checkpoint's config and ``kind``, plus ``averaged_from`` (the input paths).

    Raises:
        CheckpointError: fewer than two inputs, an unreadable one, or inputs whose layout
            sections (:data:`LAYOUT_SECTIONS`), kind or tensor names / shapes differ (the message
            names the file and the first difference).
    """
    if len(paths) < 2:
        raise CheckpointError(f"average: expected at least two checkpoints, got {len(paths)}")
    datas = [read_checkpoint(p) for p in paths]
    first, p0 = datas[0], Path(paths[0])
    for p, d in zip(paths[1:], datas[1:], strict=True):
        for key in LAYOUT_SECTIONS:
            mine, theirs = _layout_section(first["config"], key), _layout_section(d["config"], key)
            if mine != theirs:
                which = ""
                if isinstance(mine, dict) and isinstance(theirs, dict):
                    field = min(k for k in mine.keys() | theirs.keys() if mine.get(k) != theirs.get(k))
                    which = f" (field {field!r}: {theirs.get(field)!r} vs {mine.get(field)!r})"
                raise CheckpointError(
                    f"{p}: config section {key!r} differs from {p0}'s{which} (another network layout)"
                )
        if first.get("kind") != d.get("kind"):
            raise CheckpointError(f"{p}: kind {d.get('kind')!r} differs from {p0}'s {first.get('kind')!r}")
        a, b = first["model"], d["model"]
        if a.keys() != b.keys():
            name = sorted(set(a) ^ set(b))[0]
            raise CheckpointError(f"{p}: tensor {name!r} is in only one of {p0} and {p}")
        for name, t in a.items():
            if tuple(t.shape) != tuple(b[name].shape):
                raise CheckpointError(
                    f"{p}: tensor {name!r} has shape {tuple(b[name].shape)}, {tuple(t.shape)} in {p0}"
                )
    soup = {}
    for name, t in first["model"].items():
        if t.is_floating_point():
            mean = torch.stack([d["model"][name].double() for d in datas]).mean(0)
            soup[name] = mean.to(t.dtype)
        else:
            soup[name] = t
    payload = {"format": FORMAT, "config": first["config"], "model": soup,
               "categories": first.get("categories", []), "averaged_from": [str(p) for p in paths]}
    if "kind" in first:
        payload["kind"] = first["kind"]
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    _atomic_save(payload, out)
    return out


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
