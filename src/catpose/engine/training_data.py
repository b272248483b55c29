"""Training data: the frames of a run and the torch Dataset that turns them into batches.

(The readers of every Objectron form, and the streaming / map-style datasets over them, are
:mod:`catpose.data`'s; this module only picks the run's frames and maps each to network input and
targets.)

Frames come from Example shards (synthetic or Objectron) through ``catpose.data.read_samples``
(files, folders or globs), kept decoded in memory (``frames="decoded"``: no decoding cost per
step), kept encoded in memory and decoded per step (``"encoded"``: a tenth of the memory,
:class:`catpose.data.encoded.EncodedFrames`), or read on demand from disk with
``catpose.data.ObjectronMapDataset`` (``"disk"``).
"""

from __future__ import annotations

import glob
import logging
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import Dataset

from catpose.config import FRAME_HOLDS, ExperimentConfig
from catpose.data import read_samples
from catpose.data.targets import build_targets
from catpose.data.transforms import Augmenter, image_to_tensor
from catpose.structures import Sample

log = logging.getLogger(__name__)


def expand_paths(patterns: Sequence[str]) -> list[str]:
    """Globs expanded; every pattern must match something (error names it)."""
    out = []
    for p in patterns:
        hits = sorted(glob.glob(str(p), recursive=True)) if any(c in str(p) for c in "*?[") else [str(p)]
        if not hits or not all(Path(h).exists() for h in hits):
            raise FileNotFoundError(f"data path not found: {p}")
        out += hits
    return out


def load_frames(patterns: Sequence[str], max_frames: int = 0, hold: str = "decoded") -> Sequence[Sample]:
    """All frames of ``patterns``, held as ``hold`` says: ``"decoded"``, ``"encoded"`` or
    ``"disk"`` (module docstring). With ``max_frames`` > 0 (validation) they are evenly
    subsampled to ``max_frames`` and kept decoded."""
    paths = expand_paths(patterns)
    if not paths:
        return []
    if hold not in FRAME_HOLDS:
        raise ValueError(f"data.frames: expected one of {', '.join(FRAME_HOLDS)}, got {hold!r}")
    if hold == "encoded" and not max_frames:
        from catpose.data.encoded import EncodedFrames

        held = EncodedFrames(paths)
        log.info("%d frames from %s (%.2f GB encoded)", len(held), ", ".join(paths), held.nbytes / 1e9)
        return held
    if hold == "disk" and not max_frames:
        from catpose.data import ObjectronMapDataset

        held = ObjectronMapDataset(paths)
        log.info("%d frames from %s (read from disk)", len(held), ", ".join(paths))
        return held
    frames = [s for p in paths for s in read_samples(p)]
    if max_frames and len(frames) > max_frames:
        idx = np.linspace(0, len(frames) - 1, max_frames).round().astype(int)
        frames = [frames[i] for i in idx]
    log.info("%d frames from %s", len(frames), ", ".join(paths))
    return frames


class TrainingDataset(Dataset):
    """frames[i] → {"image": (3, H, W) float32 normalised, **targets} (targets as tensors).

    Augmentation randomness comes from torch's RNG (seeded per worker and epoch by the
    DataLoader), so every epoch sees new crops/flips.
    """

    def __init__(self, frames: Sequence[Sample], cfg: ExperimentConfig, train: bool = True) -> None:
        self.frames = frames
        self.cfg = cfg
        self.augment = Augmenter(cfg.data, tuple(cfg.model.input_size), train=train)

    def __len__(self) -> int:
        return len(self.frames)

    def __getitem__(self, i: int) -> dict[str, torch.Tensor]:
        seed = int(torch.randint(0, 2**31 - 1, (1,)).item())
        rng = np.random.default_rng([seed, i])
        sample = self.augment(self.frames[i], rng)
        t = build_targets(sample, self.cfg)
        out = {k: torch.from_numpy(v) for k, v in t.items()}
        out["image"] = image_to_tensor(sample.image, self.cfg.model.mean, self.cfg.model.std)
        return out
