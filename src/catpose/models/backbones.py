"""Backbones through timm (``features_only``), reporting their channels and strides.

Every backbone returns the feature maps of strides 4, 8, ..., ``max_stride`` (finest first).
``create_backbone(name)`` accepts the registered names below; a typo lists the known names.
ImageNet weights are opt-in (``pretrained=True``) because they need a download.

Example:
    >>> bb = create_backbone("resnet18", max_stride=32)
    >>> bb.strides, bb.channels
    ((4, 8, 16, 32), (64, 128, 256, 512))
"""

from __future__ import annotations

import difflib
import logging

import torch
from torch import nn

log = logging.getLogger(__name__)

#: Registered backbones: name → one-line description (all are timm model names).
BACKBONES = {
    "dla34": "DLA-34, the paper's backbone (GPU)",
    "resnet18": "ResNet-18 (CPU-friendly; max_stride=16 keeps layers 1-3)",
    "resnet34": "ResNet-34",
    "mobilenetv3_large_100": "MobileNetV3-Large 1.0 (CPU-friendly)",
    "mobilenetv3_small_100": "MobileNetV3-Small 1.0 (fastest)",
    "efficientnet_b0": "EfficientNet-B0",
    "mobilenetv2_100": "MobileNetV2 1.0",
}

#: timm ``out_indices`` of the stride 2, 4, 8, 16, 32 maps (DLA's index 0 is the stride-1 stem).
_STRIDE_INDICES = {"dla34": (1, 2, 3, 4, 5)}


class PretrainedWeightsError(RuntimeError, ValueError):
    """ImageNet weights could not be loaded (offline, no cache): a user-facing error."""


class Backbone(nn.Module):
    """A timm feature extractor.

    Attributes:
        name: timm model name.
        channels: channels of each returned map (finest first).
        strides: stride of each returned map (4, 8, ...).
    """

    def __init__(self, name: str, pretrained: bool = False, max_stride: int = 32) -> None:
        super().__init__()
        import timm

        if max_stride not in (8, 16, 32):
            raise ValueError(f"backbone {name!r}: max_stride must be 8, 16 or 32, got {max_stride}")
        by_stride = dict(zip((2, 4, 8, 16, 32), _STRIDE_INDICES.get(name, (0, 1, 2, 3, 4)), strict=True))
        out_indices = tuple(by_stride[s] for s in (4, 8, 16, 32) if s <= max_stride)
        try:
            self.body = timm.create_model(
                name, features_only=True, pretrained=pretrained, out_indices=out_indices
            )
        except Exception as exc:  # hub download failures come in many types
            if pretrained:
                raise PretrainedWeightsError(
                    f"backbone {name!r}: could not load ImageNet weights ({type(exc).__name__}: "
                    f"{exc}). They are downloaded from the Hugging Face hub; offline, set "
                    f"model.pretrained=false (random init) or pre-populate the timm/HF cache."
                ) from exc
            raise
        self.name = name
        self.channels = tuple(int(c) for c in self.body.feature_info.channels())
        self.strides = tuple(int(r) for r in self.body.feature_info.reduction())
        if self.strides[0] != 4:
            raise ValueError(f"backbone {name!r}: expected the first map at stride 4, got {self.strides}")

    def forward(self, x: torch.Tensor) -> list[torch.Tensor]:
        """x: (B, 3, H, W) → maps (B, C_i, H/s_i, W/s_i), finest first."""
        return list(self.body(x))


def create_backbone(name: str, pretrained: bool = False, max_stride: int = 32) -> Backbone:
    """Build a registered backbone; a wrong name raises ValueError listing the known names."""
    if name not in BACKBONES:
        close = difflib.get_close_matches(name, list(BACKBONES), n=1)
        hint = f" Did you mean {close[0]!r}?" if close else ""
        raise ValueError(
            f"unknown backbone {name!r}.{hint} Known: {', '.join(sorted(BACKBONES))}"
        )
    return Backbone(name, pretrained=pretrained, max_stride=max_stride)
