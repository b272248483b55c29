"""Necks that aggregate backbone maps into one stride-4 map.

- :class:`DLAUpNeck`: the paper's DLA-up (iterative deep aggregation, coarse to fine) followed
  by IDA-up over the results, with modulated deformable conv (DCNv2 through
  ``torchvision.ops.deform_conv2d`` with ``mask``) or plain conv in every aggregation node.
- :class:`FPNNeck`: a light top-down sum (1x1 laterals, bilinear upsampling, one 3x3 node per
  level), for CPU training.

Up-sampling in DLA-up is a depthwise transposed conv initialised to bilinear interpolation.
All shapes: inputs ``[(B, C_i, H/s_i, W/s_i)]`` finest first with s_0 = 4; output
``(B, out_channels, H/4, W/4)``.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn


class DeformConv(nn.Module):
    """3x3 modulated deformable conv (offsets and mask from a 3x3 conv) + BN + ReLU.

    The offset/mask conv is zero-initialised, so at init it equals a plain conv with mask 0.5.
    """

    def __init__(self, cin: int, cout: int) -> None:
        super().__init__()
        self.weight = nn.Parameter(torch.empty(cout, cin, 3, 3))
        self.bias = nn.Parameter(torch.zeros(cout))
        nn.init.kaiming_uniform_(self.weight, a=math.sqrt(5))
        self.offset_mask = nn.Conv2d(cin, 27, 3, padding=1)
        nn.init.zeros_(self.offset_mask.weight)
        nn.init.zeros_(self.offset_mask.bias)
        self.bn = nn.BatchNorm2d(cout)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        from torchvision.ops import deform_conv2d

        om = self.offset_mask(x)
        offset, mask = om[:, :18], torch.sigmoid(om[:, 18:])
        y = deform_conv2d(x, offset, self.weight, self.bias, padding=(1, 1), mask=mask)
        return F.relu(self.bn(y), inplace=True)


class PlainConv(nn.Sequential):
    """3x3 conv + BN + ReLU (the export/speed alternative to :class:`DeformConv`)."""

    def __init__(self, cin: int, cout: int) -> None:
        super().__init__(
            nn.Conv2d(cin, cout, 3, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True)
        )


def _node(cin: int, cout: int, deform: bool) -> nn.Module:
    return DeformConv(cin, cout) if deform else PlainConv(cin, cout)


class BilinearUp(nn.ConvTranspose2d):
    """Depthwise transposed conv ×``factor`` initialised to bilinear interpolation."""

    def __init__(self, channels: int, factor: int) -> None:
        super().__init__(
            channels, channels, 2 * factor, stride=factor, padding=factor // 2,
            groups=channels, bias=False,
        )  # fmt: skip
        k = 2 * factor
        center = (k - 1) / 2 if k % 2 == 1 else factor - 0.5
        og = torch.arange(k, dtype=torch.float32)
        filt = 1 - (og - center).abs() / factor
        with torch.no_grad():
            self.weight.copy_((filt[:, None] * filt[None, :]).expand_as(self.weight))


class IDAUp(nn.Module):
    """Iterative deep aggregation: fold maps ``start+1..end`` into ``layers[start]``'s scale.

    ``in_channels[i]`` and ``up_factors[i]`` describe ``layers[start + i]``; every map is
    projected to ``out_channels``, up-sampled by its factor and merged into the previous one
    by a node conv. Modifies ``layers`` in place (as DLA-up needs).
    """

    def __init__(self, out_channels: int, in_channels: list[int], up_factors: list[int], deform: bool):
        super().__init__()
        self.proj = nn.ModuleList()
        self.up = nn.ModuleList()
        self.node = nn.ModuleList()
        for c, f in zip(in_channels[1:], up_factors[1:], strict=True):
            self.proj.append(_node(c, out_channels, deform))
            self.up.append(BilinearUp(out_channels, int(f)) if f > 1 else nn.Identity())
            self.node.append(_node(out_channels, out_channels, deform))

    def forward(self, layers: list[torch.Tensor], start: int, end: int) -> None:
        for i in range(start + 1, end):
            j = i - start - 1
            layers[i] = self.up[j](self.proj[j](layers[i]))
            layers[i] = self.node[j](layers[i] + layers[i - 1])


class DLAUpNeck(nn.Module):
    """DLA-up (coarse-to-fine iterative aggregation) then IDA-up to one stride-4 map."""

    def __init__(self, channels: tuple[int, ...], strides: tuple[int, ...], out_channels: int = 64,
                 deform: bool = True) -> None:
        super().__init__()
        channels, strides = list(channels), list(strides)
        n = len(channels)
        self.out_channels = out_channels
        self.idas = nn.ModuleList()
        scales = [s // strides[0] for s in strides]
        in_ch = list(channels)
        for i in range(n - 1):
            j = n - i - 2
            self.idas.append(
                IDAUp(channels[j], in_ch[j:], [s // scales[j] for s in scales[j:]], deform)
            )
            for k in range(j + 1, n):
                scales[k] = scales[j]
                in_ch[k] = channels[j]
        # Final IDA-up over the DLA-up outputs of all levels but the coarsest.
        m = max(n - 1, 1)
        ups = [s // strides[0] for s in strides[:m]]
        self.final = IDAUp(out_channels, [out_channels] + list(channels[1:m]), ups, deform)
        self.first_proj = (
            _node(channels[0], out_channels, deform) if channels[0] != out_channels else nn.Identity()
        )

    def forward(self, feats: list[torch.Tensor]) -> torch.Tensor:
        layers = list(feats)
        outs = [layers[-1]]
        n = len(layers)
        for i, ida in enumerate(self.idas):
            ida(layers, n - i - 2, n)
            outs.insert(0, layers[-1])
        ys = outs[: max(n - 1, 1)]
        ys[0] = self.first_proj(ys[0])
        self.final(ys, 0, len(ys))
        return ys[-1]


class FPNNeck(nn.Module):
    """1x1 laterals to ``out_channels``, top-down bilinear up-sampling and sum, 3x3 nodes."""

    def __init__(self, channels: tuple[int, ...], strides: tuple[int, ...], out_channels: int = 64,
                 deform: bool = False) -> None:
        super().__init__()
        self.out_channels = out_channels
        self.lateral = nn.ModuleList(nn.Conv2d(c, out_channels, 1) for c in channels)
        self.node = nn.ModuleList(_node(out_channels, out_channels, deform) for _ in channels[:-1])

    def forward(self, feats: list[torch.Tensor]) -> torch.Tensor:
        x = self.lateral[-1](feats[-1])
        for i in range(len(feats) - 2, -1, -1):
            lat = self.lateral[i](feats[i])
            x = F.interpolate(x, size=lat.shape[-2:], mode="bilinear", align_corners=False)
            x = self.node[i](lat + x)
        return x


def build_neck(kind: str, channels, strides, out_channels: int, deform: bool) -> nn.Module:
    if kind == "dla_up":
        return DLAUpNeck(channels, strides, out_channels, deform)
    if kind == "fpn":
        return FPNNeck(channels, strides, out_channels, deform)
    raise ValueError(f"unknown neck {kind!r}: expected 'dla_up' or 'fpn'")
