"""Flip test: average the head maps of an image and of its mirror image (``decode.flip_test``).

The network is run on the input ``x`` (B, 3, H, W) and on ``x[..., ::-1]``; the mirror image's
head maps are mapped back to the frame of ``x`` (:func:`unflip_outputs`) and averaged with the
first (:func:`flip_average`). Output-map coordinates are continuous, pixel-corner model
(``docs/conventions.md``): mirroring maps ``x → w − x`` on a map ``w`` cells wide, so an integer
cell ``i`` becomes ``w − 1 − i`` and a sub-cell offset ``o`` becomes ``1 − o``. A mirrored
object's corner ``j`` is the original's corner :data:`catpose.geometry.box.FLIP_PERMUTATION`
``[j]`` (the −x / +x faces swap), as in training's flip augmentation
(:func:`catpose.data.transforms.flip_sample`).

Per head (maps of the mirror image ``m``, flipped back spatially):

- ``hm``: per class, unchanged (a mirrored cup is a cup); probabilities averaged.
- ``hm_hp``: channel ``j`` from channel ``perm[j]``; probabilities averaged.
- ``wh``, ``scale``: unchanged values (mirroring keeps a box's size and its dimensions).
- ``reg``, ``hp_offset``: x → 1 − x.
- ``hps``: corner ``j`` from corner ``perm[j]``, dx → 1 − dx (the centre cell moves by one
  under ``i → w − 1 − i``), dy unchanged.

Heads not listed (e.g. a tracker's extra heads) keep the first pass's maps. Exact for a network
that is itself mirror-equivariant in this sense (tested); for a trained one it is the usual
CenterNet flip test, at twice the network time.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import torch

from catpose.geometry.box import FLIP_PERMUTATION

#: Corner-channel permutation of the 8 corner heads (0-based: corner j ↔ perm[j]).
CORNER_PERM: tuple[int, ...] = tuple(p - 1 for p in FLIP_PERMUTATION[1:])

_PROBABILITY_HEADS = ("hm", "hm_hp")
_SAME_VALUE_HEADS = ("wh", "scale")
_OFFSET_HEADS = ("reg", "hp_offset")


def mirror_input(x: np.ndarray) -> np.ndarray:
    """(B, C, H, W) network input → its horizontal mirror (contiguous)."""
    if x.ndim != 4:
        raise ValueError(f"mirror_input: expected a (B, C, H, W) array, got shape {x.shape}")
    return np.ascontiguousarray(x[..., ::-1])


def unflip_outputs(outputs: Mapping[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """Head maps (B, C, h, w) of a mirrored input, in the frame of the unmirrored input."""
    back: dict[str, torch.Tensor] = {}
    perm = list(CORNER_PERM)
    for name, m in outputs.items():
        if m.ndim != 4:
            raise ValueError(f"unflip_outputs: head {name!r}: expected (B, C, h, w), got {tuple(m.shape)}")
        f = torch.flip(m, dims=[3])
        if name == "hm_hp":
            f = f[:, perm]
        elif name in _OFFSET_HEADS:
            f = torch.cat([1.0 - f[:, :1], f[:, 1:2]], dim=1)
        elif name == "hps":
            B, C, h, w = f.shape
            f = f.reshape(B, C // 2, 2, h, w)[:, perm]
            f = torch.stack([1.0 - f[:, :, 0], f[:, :, 1]], dim=2).reshape(B, C, h, w)
        elif name not in _PROBABILITY_HEADS + _SAME_VALUE_HEADS:
            continue
        back[name] = f
    return back


def _logit_of_mean(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    p = 0.5 * (torch.sigmoid(a) + torch.sigmoid(b))
    eps = torch.finfo(p.dtype).eps
    return torch.logit(p, eps=eps)


def flip_average(
    outputs: Mapping[str, torch.Tensor], mirrored: Mapping[str, torch.Tensor]
) -> dict[str, torch.Tensor]:
    """The flip test's head maps: ``outputs`` (of ``x``) averaged with ``mirrored`` (of
    :func:`mirror_input` ``(x)``) mapped back. Heatmaps (logits) are averaged as
    probabilities and returned as logits; regression maps are averaged as values."""
    back = unflip_outputs(mirrored)
    avg: dict[str, torch.Tensor] = {}
    for name, m in outputs.items():
        if name not in back:
            avg[name] = m
        elif name in _PROBABILITY_HEADS:
            avg[name] = _logit_of_mean(m, back[name])
        else:
            avg[name] = 0.5 * (m + back[name])
    return avg
