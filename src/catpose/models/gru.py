"""Convolutional GRU for CenterPose's sequential feature association.

The same feature map ``x`` is fed at every step with ``h0 = 0``; the hidden state after step
``k`` feeds the heads of group ``k`` (0: hm/wh/reg, 1: hm_hp/hp_offset/hps, 2: scale). No
buffers depend on the input size, so any (H, W) works.
"""

from __future__ import annotations

import torch
from torch import nn


class ConvGRUCell(nn.Module):
    """``z, r = σ(conv([x, h]))``; ``n = tanh(conv([x, r ⊙ h]))``; ``h' = (1 − z) ⊙ h + z ⊙ n``."""

    def __init__(self, in_channels: int, hidden: int = 64, kernel: int = 3) -> None:
        super().__init__()
        pad = kernel // 2
        self.hidden = hidden
        self.gates = nn.Conv2d(in_channels + hidden, 2 * hidden, kernel, padding=pad)
        self.cand = nn.Conv2d(in_channels + hidden, hidden, kernel, padding=pad)

    def forward(self, x: torch.Tensor, h: torch.Tensor) -> torch.Tensor:
        zr = torch.sigmoid(self.gates(torch.cat([x, h], dim=1)))
        z, r = zr.chunk(2, dim=1)
        n = torch.tanh(self.cand(torch.cat([x, r * h], dim=1)))
        return (1 - z) * h + z * n


class ConvGRU(nn.Module):
    """Runs :class:`ConvGRUCell` for ``steps`` steps on the same input.

    x: (B, C, H, W) → list of ``steps`` hidden states (B, hidden, H, W).
    """

    def __init__(self, in_channels: int, hidden: int = 64, kernel: int = 3, steps: int = 3) -> None:
        super().__init__()
        self.cell = ConvGRUCell(in_channels, hidden, kernel)
        self.steps = steps

    def forward(self, x: torch.Tensor) -> list[torch.Tensor]:
        h = x.new_zeros(x.shape[0], self.cell.hidden, x.shape[2], x.shape[3])
        out = []
        for _ in range(self.steps):
            h = self.cell(x, h)
            out.append(h)
        return out
