"""Typed head layout: which heads exist, their channels, activation, loss and GRU step.

A head is ``3x3 conv (in → head_conv) [+ GroupNorm(32) when the convGRU is used] + ReLU +
1x1 conv (head_conv → channels)``. Heatmap heads output logits (sigmoid applied by the loss /
decoder) and their last bias is initialised to −2.19 (prior probability 0.1).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import torch
from torch import nn

HEATMAP_BIAS = -2.19


@dataclass(frozen=True)
class HeadSpec:
    """One output head.

    Attributes:
        name: output key.
        channels: output channels (``-1`` = one per category, for ``hm``).
        activation: applied at decoding time (the network returns raw values).
        loss: loss used in training.
        gru_step: which convGRU step's hidden state feeds it (0, 1 or 2).
        description: meaning and units.
    """

    name: str
    channels: int
    activation: Literal["sigmoid", "none"]
    loss: Literal["focal", "l1", "masked_l1"]
    gru_step: int
    description: str


#: The seven CenterPose heads, in convGRU-step order.
HEAD_SPECS: dict[str, HeadSpec] = {
    s.name: s
    for s in (
        HeadSpec("hm", -1, "sigmoid", "focal", 0, "object centre heatmap, one channel per category"),
        HeadSpec("wh", 2, "none", "l1", 0, "2D box (w, h) of the 8 projected corners, output px"),
        HeadSpec("reg", 2, "none", "l1", 0, "centre sub-pixel offset, output px"),
        HeadSpec("hm_hp", 8, "sigmoid", "focal", 1, "corner heatmaps (corners 1..8)"),
        HeadSpec("hp_offset", 2, "none", "l1", 1, "corner sub-pixel offset (shared), output px"),
        HeadSpec("hps", 16, "none", "masked_l1", 1, "corner − integer centre [dx1,dy1..dx8,dy8], output px"),
        HeadSpec("scale", 3, "none", "l1", 2, "relative dims [sx/sy, 1, sz/sy]"),
    )
}


class Head(nn.Module):
    """3x3 conv → [GroupNorm] → ReLU → 1x1 conv."""

    def __init__(self, spec: HeadSpec, in_channels: int, out_channels: int, head_conv: int,
                 group_norm: bool) -> None:
        super().__init__()
        layers: list[nn.Module] = [nn.Conv2d(in_channels, head_conv, 3, padding=1, bias=not group_norm)]
        if group_norm:
            layers.append(nn.GroupNorm(32, head_conv))
        layers += [nn.ReLU(inplace=True), nn.Conv2d(head_conv, out_channels, 1)]
        self.body = nn.Sequential(*layers)
        last = self.body[-1]
        if spec.activation == "sigmoid":
            nn.init.constant_(last.bias, HEATMAP_BIAS)
        else:
            nn.init.normal_(last.weight, std=1e-3)
            nn.init.zeros_(last.bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.body(x)
