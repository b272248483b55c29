"""CenterPoseNet: backbone → neck (one 64-channel stride-4 map) → [convGRU] → heads.

``model(x)`` takes ``x: (B, 3, H, W)`` float32 normalised as ``(img/255 − mean)/std`` (RGB) and
returns ``dict[str, Tensor]`` of raw outputs at stride 4 (``(B, C, H/4, W/4)``):

- ``hm`` (C = categories) and ``hm_hp`` (8): heatmap **logits** (no sigmoid);
- ``reg`` (2), ``wh`` (2), ``hps`` (16), ``hp_offset`` (2), ``scale`` (3): see
  :data:`catpose.heads.HEADS`.

Heads disabled in the config are absent from the dict.
"""

from __future__ import annotations

import torch
from torch import nn

from catpose.config import ModelConfig
from catpose.heads import HEADS, OUTPUT_STRIDE, head_channels
from catpose.models.backbones import create_backbone
from catpose.models.gru import ConvGRU
from catpose.models.heads import Head
from catpose.models.neck import build_neck


class CenterPoseNet(nn.Module):
    """The single-frame CenterPose network (see module docstring for inputs and outputs)."""

    output_stride = OUTPUT_STRIDE

    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.categories = tuple(cfg.categories)
        self.head_names = tuple(h for h in HEADS if h in cfg.heads)
        self.backbone = create_backbone(
            cfg.backbone, pretrained=cfg.pretrained, max_stride=cfg.max_stride,
            freeze_at=cfg.freeze_at, frozen_bn=cfg.frozen_bn,
        )
        self.neck = build_neck(
            cfg.neck, self.backbone.channels, self.backbone.strides, cfg.neck_channels, cfg.deform
        )
        c = cfg.neck_channels
        self.gru = ConvGRU(c, hidden=c, kernel=3, steps=3) if cfg.gru else None
        self.heads = nn.ModuleDict()
        for name in self.head_names:
            out = head_channels(name, len(self.categories))
            self.heads[name] = Head(HEADS[name], c, out, cfg.head_conv, group_norm=cfg.gru)

    @staticmethod
    def _checked(x: torch.Tensor) -> torch.Tensor:
        if x.ndim != 4 or x.shape[1] != 3:
            raise ValueError(f"CenterPoseNet: expected input (B, 3, H, W), got {tuple(x.shape)}")
        if x.shape[2] % 32 or x.shape[3] % 32:
            raise ValueError(f"CenterPoseNet: H and W must be multiples of 32, got {tuple(x.shape)}")
        return x

    def features(self, x: torch.Tensor) -> torch.Tensor:
        """x: (B, 3, H, W) → neck map (B, neck_channels, H/4, W/4)."""
        return self.neck(self.backbone(self._checked(x)))

    def forward(self, x: torch.Tensor) -> dict[str, torch.Tensor]:
        return self.forward_from_backbone(self.backbone(self._checked(x)))

    def forward_from_backbone(self, feats: list[torch.Tensor]) -> dict[str, torch.Tensor]:
        """The outputs of :meth:`forward` from the backbone's feature maps (finest first), e.g.
        those another network with the same frozen backbone computed on the same input."""
        feat = self.neck(list(feats))
        states = self.gru(feat) if self.gru is not None else None
        out = {}
        for name in self.head_names:
            inp = states[HEADS[name].gru_step] if states is not None else feat
            out[name] = self.heads[name](inp)
        return out


def build_model(cfg: ModelConfig) -> CenterPoseNet:
    """Build the network described by ``cfg`` (random init unless ``cfg.pretrained``)."""
    return CenterPoseNet(cfg)
