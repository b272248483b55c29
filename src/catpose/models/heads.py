"""The head module. Which heads exist, their channels, activation, loss and GRU step: the head
table :data:`catpose.heads.HEADS`.

A head is ``3x3 conv (in → head_conv) [+ GroupNorm(32) when the convGRU is used] + ReLU +
1x1 conv (head_conv → channels)``. Heatmap heads output logits (sigmoid applied by the loss /
decoder) and their last bias is initialised to −2.19 (prior probability 0.1).
"""

from __future__ import annotations

import torch
from torch import nn

from catpose.heads import HeadSpec

HEATMAP_BIAS = -2.19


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
