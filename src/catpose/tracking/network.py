"""The cue-conditioned network (Trans-UNet style) and its loading as a :class:`CueModel`.

Layout (``docs/tracking.md``, "Layout")::

    image (B,3,H,W) ──RGB encoder (the estimator's backbone)──► maps at strides 4, 8, 16[, 32]
    cues  (B,C,H,W) ──light cue encoder (conv-BN-ReLU, ×2 per level)──► maps at the same strides
                     fusion at the ``fusion_depth`` finest levels: sum (zero-initialised 1x1
                     projection of the cue map, added) or concat + 1x1 (initialised to pass the
                     RGB map through unchanged)
    bottleneck tokens (deepest map, h·w tokens) ──``transformer_depth`` pre-norm layers──►
    U-Net decoder with skips down to stride 4: the estimator's neck (DLA-up / FPN: coarse-to-fine
    aggregation of every level, the skips) → (B, neck_channels, H/4, W/4)
    heads: the estimator's (``hm``, ``wh``, ``reg``, ``hm_hp``, ``hp_offset``, ``hps``,
    ``scale``) + ``tracking`` (2), ``tracking_hp`` (16), ``hps_logvar`` (16),
    ``hm_hp_logvar`` (16), ``scale_logvar`` (3) (see :mod:`catpose.tracking.model`).

**Warm start** (:func:`warm_start`): the RGB encoder, the decoder (the estimator's neck, so every
weight matches) and the estimator's heads are copied from a single-frame checkpoint. The cue
branch's contribution is zero at initialisation (zero 1x1 projections / identity concat-fusion,
transformer layers whose output projections are zero, so each layer is the identity), so the
network's estimator heads reproduce the single-frame estimator exactly (in eval mode) until
training moves them.

Cue sets (:class:`~catpose.tracking.cues.CueConfig`): ``none`` (RGB only: no cue branch),
``seed`` with ``prev_image`` / ``heatmaps`` / ``fields`` switches, ``centerposetrack``.

Shapes: input ``(B, 3, H, W)`` normalised RGB (H, W multiples of 32) and ``(B, C, H, W)`` cues;
output head maps ``(B, C_head, H/4, W/4)``; offsets and log-variances in output-map pixels
(log px²) and, for ``scale_logvar``, log of the relative dims' variance.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import torch
from torch import nn

from catpose.config import ModelConfig
from catpose.heads import HEADS, HeadSpec, head_channels
from catpose.inference.model_info import ModelInfo
from catpose.models.backbones import create_backbone
from catpose.models.heads import Head
from catpose.models.neck import build_neck
from catpose.tracking.cues import CueConfig
from catpose.tracking.model import OPTIONAL_HEADS

Fusion = Literal["sum", "concat"]

#: The cue model's extra heads (names and channels from :data:`catpose.tracking.model.OPTIONAL_HEADS`).
#: Rows in the form of the estimator's head table (:data:`catpose.heads.HEADS`); their loss weights
#: are the tracker training config's (``tracking``, ``tracking_hp``, ``nll``).
TRACK_HEAD_SPECS: dict[str, HeadSpec] = {
    name: HeadSpec(name, ch, "none", loss, weight, 0, corner, desc)
    for name, ch, loss, weight, corner, desc in (
        ("tracking", OPTIONAL_HEADS["tracking"], "l1_centre", 1.0, False,
         "centre → previous-frame centre, output px"),
        ("tracking_hp", OPTIONAL_HEADS["tracking_hp"], "l1_centre_visible", 0.1, True,
         "corners → previous-frame corners, output px"),
        ("hps_logvar", OPTIONAL_HEADS["hps_logvar"], "gaussian_nll", 0.1, True,
         "log-variance of hps coordinates, log px²"),
        ("hm_hp_logvar", OPTIONAL_HEADS["hm_hp_logvar"], "gaussian_nll", 0.1, True,
         "log-variance of heatmap corners, log px²"),
        ("scale_logvar", OPTIONAL_HEADS["scale_logvar"], "gaussian_nll", 0.1, False,
         "log-variance of the relative dims"),
    )
}  # fmt: skip
TRACK_HEADS: tuple[str, ...] = tuple(TRACK_HEAD_SPECS)


@dataclass(frozen=True)
class TrackNetConfig:
    """The cue network's own options (the RGB side follows the estimator's :class:`ModelConfig`).

    Attributes:
        cues: which cues are rendered and fed (the ablation axis).
        fusion: ``"sum"`` or ``"concat"`` (concat + 1x1 conv).
        fusion_depth: fuse the cue map into the RGB map at this many encoder levels, finest
            (stride 4) first; 0 = no fusion (the cue branch is unused), -1 = every level.
        cue_channels: width of the cue encoder at each level, finest first (one per backbone
            level; shorter lists repeat their last value).
        transformer_depth: pre-norm transformer layers on the bottleneck tokens (0 disables).
        transformer_heads: attention heads (must divide the bottleneck channels).
        transformer_mlp: MLP hidden width as a multiple of the bottleneck channels.
        heads: the extra heads (subset of :data:`TRACK_HEADS`).
        logvar_init: initial log-variance of the uncertainty heads (bias of their last conv).
        freeze_bn: BatchNorm layers of the estimator's parts (RGB encoder, neck) keep their
            statistics and affine parameters (for small-batch fine-tuning after a warm start).
        init_from: a single-frame checkpoint to warm-start from ("" = none).
    """

    cues: CueConfig = field(default_factory=CueConfig)
    fusion: Fusion = "sum"
    fusion_depth: int = -1
    cue_channels: tuple[int, ...] = (16, 32, 64, 64)
    transformer_depth: int = 1
    transformer_heads: int = 4
    transformer_mlp: float = 2.0
    heads: tuple[str, ...] = TRACK_HEADS
    logvar_init: float = 0.0
    freeze_bn: bool = True
    init_from: str = ""

    def __post_init__(self) -> None:
        if self.fusion not in ("sum", "concat"):
            raise ValueError(f"tracknet.fusion: expected 'sum' or 'concat', got {self.fusion!r}")
        if int(self.fusion_depth) != self.fusion_depth or self.fusion_depth < -1:
            raise ValueError(f"tracknet.fusion_depth: expected an integer >= -1, got {self.fusion_depth}")
        if not self.cue_channels or any(int(c) < 1 for c in self.cue_channels):
            raise ValueError(f"tracknet.cue_channels: expected positive widths, got {list(self.cue_channels)}")
        if self.transformer_depth < 0 or self.transformer_heads < 1 or self.transformer_mlp <= 0:
            raise ValueError(
                "tracknet: transformer_depth must be >= 0, transformer_heads >= 1, transformer_mlp > 0; got "
                f"{self.transformer_depth}, {self.transformer_heads}, {self.transformer_mlp}"
            )
        bad = [h for h in self.heads if h not in TRACK_HEAD_SPECS]
        if bad:
            raise ValueError(f"tracknet.heads: unknown head(s) {bad}; expected a subset of {list(TRACK_HEADS)}")


def _conv_bn(cin: int, cout: int, stride: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, 3, stride=stride, padding=1, bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True)
    )


class CueEncoder(nn.Module):
    """Light encoder of the cue channels: one map per backbone stride, finest first.

    Level 0 (stride 4): two stride-2 conv-BN-ReLU; every further level: one stride-2 and one
    stride-1 conv-BN-ReLU.
    """

    def __init__(self, in_channels: int, widths: tuple[int, ...], strides: tuple[int, ...]) -> None:
        super().__init__()
        widths = tuple(widths) + (widths[-1],) * max(0, len(strides) - len(widths))
        self.widths = widths[: len(strides)]
        levels = []
        prev, c0 = in_channels, self.widths[0]
        levels.append(nn.Sequential(_conv_bn(prev, c0, 2), _conv_bn(c0, c0, 2)))
        prev = c0
        for s0, s1, c in zip(strides, strides[1:], self.widths[1:], strict=False):
            if s1 != 2 * s0:
                raise ValueError(f"CueEncoder: backbone strides must double, got {strides}")
            levels.append(nn.Sequential(_conv_bn(prev, c, 2), _conv_bn(c, c, 1)))
            prev = c
        self.levels = nn.ModuleList(levels)

    def forward(self, x: torch.Tensor) -> list[torch.Tensor]:
        out = []
        for level in self.levels:
            x = level(x)
            out.append(x)
        return out


class Fuse(nn.Module):
    """Fuse a cue map into an RGB map of the same resolution; the identity at initialisation."""

    def __init__(self, rgb_channels: int, cue_channels: int, mode: Fusion) -> None:
        super().__init__()
        self.mode = mode
        if mode == "sum":
            self.proj = nn.Conv2d(cue_channels, rgb_channels, 1)
            nn.init.zeros_(self.proj.weight)
            nn.init.zeros_(self.proj.bias)
        else:
            self.proj = nn.Conv2d(rgb_channels + cue_channels, rgb_channels, 1)
            with torch.no_grad():
                self.proj.weight.zero_()
                self.proj.weight[:, :rgb_channels, 0, 0].copy_(torch.eye(rgb_channels))
                self.proj.bias.zero_()

    def forward(self, rgb: torch.Tensor, cue: torch.Tensor) -> torch.Tensor:
        if self.mode == "sum":
            return rgb + self.proj(cue)
        return self.proj(torch.cat([rgb, cue], dim=1))


def sincos_2d(h: int, w: int, dim: int, device, dtype) -> torch.Tensor:
    """Fixed 2D sine-cosine position embedding: (h·w, dim), row-major tokens (any input size)."""
    q = max(1, dim // 4)
    omega = 1.0 / (10000 ** (torch.arange(q, device=device, dtype=torch.float32) / q))
    ys, xs = torch.meshgrid(
        torch.arange(h, device=device, dtype=torch.float32),
        torch.arange(w, device=device, dtype=torch.float32), indexing="ij",
    )
    oy, ox = ys.reshape(-1, 1) * omega, xs.reshape(-1, 1) * omega
    emb = torch.cat([ox.sin(), ox.cos(), oy.sin(), oy.cos()], dim=1)
    if emb.shape[1] < dim:
        emb = torch.cat([emb, emb.new_zeros(emb.shape[0], dim - emb.shape[1])], dim=1)
    return emb[:, :dim].to(dtype)


class BottleneckTransformer(nn.Module):
    """Pre-norm transformer layers on the tokens of a (B, C, h, w) map; returns the same shape.

    The position embedding is added to the residual stream before the layers and removed after;
    every layer's attention output projection and second MLP linear are zero-initialised, so the
    module is the identity at initialisation.
    """

    def __init__(self, channels: int, depth: int, heads: int, mlp: float) -> None:
        super().__init__()
        if channels % heads:
            raise ValueError(
                f"tracknet.transformer_heads: {heads} does not divide the bottleneck channels {channels}"
            )
        self.layers = nn.ModuleList(
            nn.TransformerEncoderLayer(channels, heads, int(round(mlp * channels)), dropout=0.0,
                                       activation="gelu", batch_first=True, norm_first=True)
            for _ in range(depth)
        )
        for layer in self.layers:
            nn.init.zeros_(layer.self_attn.out_proj.weight)
            nn.init.zeros_(layer.self_attn.out_proj.bias)
            nn.init.zeros_(layer.linear2.weight)
            nn.init.zeros_(layer.linear2.bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, c, h, w = x.shape
        pos = sincos_2d(h, w, c, x.device, x.dtype)
        t = x.flatten(2).transpose(1, 2) + pos
        for layer in self.layers:
            t = layer(t)
        return (t - pos).transpose(1, 2).reshape(b, c, h, w)


class CueNet(nn.Module):
    """RGB encoder + cue encoder, fused; bottleneck transformer; U-Net decoder; heads.

    ``forward(image (B,3,H,W), cues (B,C,H,W)) -> dict`` of head maps at stride 4 (module
    docstring). With ``cues.cue_set == "none"`` or ``fusion_depth == 0`` the cue input is ignored
    (it may be a (B, 0, H, W) tensor).
    """

    output_stride = 4

    def __init__(self, model_cfg: ModelConfig, net_cfg: TrackNetConfig) -> None:
        super().__init__()
        if model_cfg.gru:
            raise ValueError("tracknet: the estimator's convGRU is not supported by the cue network (model.gru)")
        self.model_cfg = model_cfg
        self.net_cfg = net_cfg
        self.categories = tuple(model_cfg.categories)
        self.backbone = create_backbone(
            model_cfg.backbone, pretrained=model_cfg.pretrained, max_stride=model_cfg.max_stride,
            freeze_at=model_cfg.freeze_at, frozen_bn=model_cfg.frozen_bn,
        )
        chans, strides = self.backbone.channels, self.backbone.strides
        self.num_cue_channels = net_cfg.cues.num_channels
        depth = len(strides) if net_cfg.fusion_depth < 0 else min(net_cfg.fusion_depth, len(strides))
        self.fusion_levels = depth if self.num_cue_channels > 0 else 0
        if self.fusion_levels:
            self.cue_encoder = CueEncoder(self.num_cue_channels, tuple(net_cfg.cue_channels),
                                          strides[: self.fusion_levels])
            self.fuse = nn.ModuleList(
                Fuse(chans[i], self.cue_encoder.widths[i], net_cfg.fusion) for i in range(self.fusion_levels)
            )
        else:
            self.cue_encoder = None
            self.fuse = nn.ModuleList()
        self.transformer = (
            BottleneckTransformer(chans[-1], net_cfg.transformer_depth, net_cfg.transformer_heads,
                                  net_cfg.transformer_mlp)
            if net_cfg.transformer_depth > 0 else None
        )
        self.neck = build_neck(model_cfg.neck, chans, strides, model_cfg.neck_channels, model_cfg.deform)
        c = model_cfg.neck_channels
        self.estimator_heads = tuple(h for h in HEADS if h in model_cfg.heads)
        self.track_heads = tuple(h for h in TRACK_HEADS if h in net_cfg.heads)
        self.heads = nn.ModuleDict()
        for name in self.estimator_heads:
            out = head_channels(name, len(self.categories))
            self.heads[name] = Head(HEADS[name], c, out, model_cfg.head_conv, group_norm=False)
        for name in self.track_heads:
            spec = TRACK_HEAD_SPECS[name]
            self.heads[name] = Head(spec, c, spec.channels, model_cfg.head_conv, group_norm=False)
            if name.endswith("_logvar"):
                nn.init.constant_(self.heads[name].body[-1].bias, net_cfg.logvar_init)
        if net_cfg.freeze_bn:
            self.freeze_estimator_bn()

    def _estimator_bns(self):
        for part in (self.backbone, self.neck):
            for m in part.modules():
                if isinstance(m, nn.modules.batchnorm._BatchNorm):
                    yield m

    def freeze_estimator_bn(self) -> None:
        """Fix the statistics and affine parameters of the RGB encoder's and neck's BatchNorms."""
        for m in self._estimator_bns():
            for p in m.parameters():
                p.requires_grad_(False)
        self._bn_frozen = True

    def train(self, mode: bool = True) -> CueNet:
        super().train(mode)
        if getattr(self, "_bn_frozen", False):
            for m in self._estimator_bns():
                m.eval()
        return self

    @property
    def head_names(self) -> tuple[str, ...]:
        return self.estimator_heads + self.track_heads

    def forward(self, image: torch.Tensor, cues: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
        self._check_input(image)
        x = self.neck(self._encode(image, cues)[0])
        return {name: self.heads[name](x) for name in self.head_names}

    @staticmethod
    def _check_input(image: torch.Tensor) -> None:
        if image.ndim != 4 or image.shape[1] != 3:
            raise ValueError(f"CueNet: expected image (B, 3, H, W), got {tuple(image.shape)}")
        h, w = image.shape[2:]
        if h % 32 or w % 32:
            raise ValueError(f"CueNet: H and W must be multiples of 32, got {tuple(image.shape)}")

    def _encode(self, image: torch.Tensor, cues: torch.Tensor | None) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
        # RGB encoder + cue encoder, fused, and the bottleneck transformer: the decoder's inputs;
        # and the RGB encoder's own maps (untouched)
        b, _, h, w = image.shape
        rgb = list(self.backbone(image))
        feats = list(rgb)
        if self.cue_encoder is not None:
            if cues is None or tuple(cues.shape) != (b, self.num_cue_channels, h, w):
                got = None if cues is None else tuple(cues.shape)
                raise ValueError(
                    f"CueNet: expected cues of shape {(b, self.num_cue_channels, h, w)} "
                    f"(cue set {self.net_cfg.cues.cue_set!r}), got {got}"
                )
            cue_maps = self.cue_encoder(cues.to(image.dtype))
            feats = [self.fuse[i](f, cue_maps[i]) if i < self.fusion_levels else f for i, f in enumerate(feats)]
        if self.transformer is not None:
            feats[-1] = self.transformer(feats[-1])
        return feats, rgb

    def forward_sparse(
        self, image: torch.Tensor, cues: torch.Tensor | None, point_heads: tuple[str, ...]
    ) -> tuple[dict[str, torch.Tensor], torch.Tensor, list[torch.Tensor]]:
        """As :meth:`forward`, but the heads in ``point_heads`` are not evaluated densely.

        Returns:
            the other heads' maps; the decoder features ``(B, neck_channels, H/4, W/4)`` from
            which :meth:`sample_heads` evaluates ``point_heads`` at chosen output pixels; and the
            RGB encoder's maps (finest first, before fusion with the cues).
        """
        self._check_input(image)
        feats, rgb = self._encode(image, cues)
        x = self.neck(feats)
        return {name: self.heads[name](x) for name in self.head_names if name not in point_heads}, x, rgb

    def sample_heads(self, features: torch.Tensor, names: tuple[str, ...], xy: torch.Tensor) -> dict[str, torch.Tensor]:
        """Heads evaluated only at output pixels: ``{name: (K, C)}`` equal to ``forward(...)[name]
        [0, :, y, x]`` for each row ``(x, y)`` of ``xy`` (K, 2) int, batch element 0.

        A head is a 3x3 conv (zero padding 1) + ReLU + 1x1 conv, so its value at a pixel depends
        only on the 3x3 neighbourhood of the features there: the K neighbourhoods are cut out of
        the zero-padded features and run through the head as a batch of 3x3 images, the 3x3 conv
        without padding (one output pixel each: the head's value there).
        """
        if features.ndim != 4 or xy.ndim != 2 or xy.shape[1] != 2:
            raise ValueError(f"CueNet.sample_heads: expected features (B, C, h, w) and xy (K, 2), "
                             f"got {tuple(features.shape)} and {tuple(xy.shape)}")
        h, w = features.shape[2:]
        x, y = xy[:, 0].long(), xy[:, 1].long()
        if len(xy) and (x.min() < 0 or y.min() < 0 or x.max() >= w or y.max() >= h):
            raise ValueError(f"CueNet.sample_heads: points outside the {w}x{h} output map")
        padded = nn.functional.pad(features[:1], (1, 1, 1, 1))[0]  # (C, h + 2, w + 2)
        d = torch.arange(3, device=features.device)
        rows = (y[:, None] + d[None, :])[:, :, None]  # (K, 3, 1)
        cols = (x[:, None] + d[None, :])[:, None, :]  # (K, 1, 3)
        patches = padded[:, rows, cols].permute(1, 0, 2, 3)  # (K, C, 3, 3)
        out = {}
        for name in names:
            body = self.heads[name].body
            conv = body[0] if len(body) == 3 else None
            if not (isinstance(conv, nn.Conv2d) and conv.kernel_size == (3, 3) and conv.padding == (1, 1)
                    and conv.stride == (1, 1) and conv.dilation == (1, 1) and conv.groups == 1):
                # e.g. a GroupNorm head normalises over the whole map: no local form
                raise ValueError(f"CueNet.sample_heads: head {name!r} is not conv3x3-ReLU-conv")
            mid = nn.functional.conv2d(patches, conv.weight, conv.bias)  # (K, C, 1, 1)
            out[name] = body[2](body[1](mid))[:, :, 0, 0]  # (K, C_head)
        return out

    def info(self) -> ModelInfo:
        m = self.model_cfg
        return ModelInfo(
            input_size=(int(m.input_size[0]), int(m.input_size[1])), categories=self.categories,
            mean=tuple(float(v) for v in m.mean), std=tuple(float(v) for v in m.std),
            heads=self.head_names, output_stride=4,
        )


@dataclass(frozen=True)
class WarmStartReport:
    """What :func:`warm_start` copied: parameter/buffer names loaded and those left as initialised."""

    loaded: tuple[str, ...]
    skipped: tuple[str, ...]


def warm_start(net: CueNet, path: str | Path) -> WarmStartReport:
    """Copy the RGB encoder, the neck (decoder) and the estimator's heads from a single-frame
    catpose checkpoint into ``net``; everything else keeps its (zero-contribution) initialisation.

    Raises:
        ValueError: not a catpose checkpoint, or one whose estimator layout differs (names the
            first mismatching tensor).
    """
    from catpose.models.checkpoint import read_checkpoint

    data = read_checkpoint(path)
    src = data["model"]
    own = net.state_dict()
    loaded, skipped = [], []
    for name, value in own.items():
        parts = name.split(".")
        estimator_part = parts[0] in ("backbone", "neck") or (
            parts[0] == "heads" and len(parts) > 1 and parts[1] in net.estimator_heads
        )
        if name in src and estimator_part:
            if tuple(src[name].shape) != tuple(value.shape):
                raise ValueError(
                    f"{path}: warm start: tensor {name!r} has shape {tuple(src[name].shape)} in the "
                    f"checkpoint but {tuple(value.shape)} in the cue network (different model config)"
                )
            own[name] = src[name].to(value.dtype)
            loaded.append(name)
        else:
            skipped.append(name)
    needed = [n for n in own if n.startswith(("backbone.", "neck.")) and n not in loaded]
    if needed:
        raise ValueError(f"{path}: warm start: the checkpoint lacks {needed[:3]} (a different backbone/neck?)")
    net.load_state_dict(own)
    return WarmStartReport(tuple(loaded), tuple(skipped))


CENTRE_PEAK_HEADS = ("reg", "wh", "hps", "scale")
"""Estimator heads that decoding reads only at centre peaks (``hm``, ``hm_hp``, ``hp_offset``
are searched or read at corner peaks, so they stay dense)."""


class CueNetModel:
    """A trained :class:`CueNet` as a :class:`~catpose.tracking.model.CueModel` (eval mode).

    Attributes:
        info: the network's :class:`ModelInfo` (estimator heads + tracking heads).
        cue_config: the cue set it was trained with.
        net: the module.
    """

    def __init__(self, net: CueNet, device: str | torch.device = "cpu") -> None:
        self.net = net.eval().to(device)
        self.device = torch.device(device)
        self.info = net.info()
        self.cue_config = net.net_cfg.cues

    def __call__(self, image: torch.Tensor, cues: torch.Tensor) -> dict[str, torch.Tensor]:
        with torch.inference_mode():
            return self.net(image.to(self.device), cues.to(self.device))

    @property
    def point_heads(self) -> tuple[str, ...]:
        """The heads :meth:`run_sparse` evaluates only where asked: the tracking heads and the
        estimator heads read only at centre peaks (``reg``, ``wh``, ``hps``, ``scale``)."""
        return tuple(h for h in CENTRE_PEAK_HEADS if h in self.net.estimator_heads) + self.net.track_heads

    def run_sparse(self, image: torch.Tensor, cues: torch.Tensor) -> tuple[dict[str, torch.Tensor], PointSampler]:
        """The tracker's fast path: the dense heads (``hm``, ``hm_hp``, ``hp_offset``) as maps
        and a :class:`PointSampler` for :attr:`point_heads`, which the runtime reads only at
        detection centres (``catpose.tracking.model``; :func:`catpose.inference.decode.decode`
        with ``point_heads``): nine fewer stride-4 head convolutions per frame."""
        with torch.inference_mode():
            maps, feats, rgb = self.net.forward_sparse(image.to(self.device), cues.to(self.device),
                                                       self.point_heads)
        return maps, PointSampler(self.net, feats, self.point_heads, rgb)


class PointSampler:
    """``sampler(name, xy) -> (C,) float64`` value of a point head at output pixel ``xy = (x, y)``
    of batch element 0 (None for a head it does not have); all its heads at a pixel are computed
    once (:meth:`CueNet.sample_heads`).

    Attributes:
        backbone_features: the RGB encoder's maps of this frame (finest first), which a
            single-frame estimator with the same frozen encoder can reuse on the same input
            (:meth:`catpose.models.CenterPoseNet.forward_from_backbone`); None if not kept.
    """

    def __init__(self, net: CueNet, features: torch.Tensor, names: tuple[str, ...],
                 backbone_features: list[torch.Tensor] | None = None) -> None:
        self.net, self.features, self.names = net, features, tuple(names)
        self.backbone_features = backbone_features
        self._cache: dict[tuple[int, int], dict[str, torch.Tensor]] = {}

    def at(self, name: str, xy: torch.Tensor) -> torch.Tensor | None:
        """Head ``name`` at the output pixels ``xy`` (K, 2) long: (K, C) (None if not a point
        head) — the batch form, :data:`catpose.inference.decode.PointHeads`."""
        if name not in self.names:
            return None
        with torch.inference_mode():
            return self.net.sample_heads(self.features, (name,), xy.to(self.features.device))[name].float().cpu()

    def __call__(self, name: str, xy) -> np.ndarray | None:
        if name not in self.names:
            return None
        key = (int(xy[0]), int(xy[1]))
        if key not in self._cache:
            with torch.inference_mode():
                pts = torch.tensor([key], device=self.features.device)
                self._cache[key] = self.net.sample_heads(self.features, self.names, pts)
        return self._cache[key][name][0].double().cpu().numpy()


def load_cue_model(path: str | Path, device: str | torch.device = "cpu", backend: str = "torch"):
    """A cue model ready for the tracker.

    ``backend="torch"``: a checkpoint written by ``catpose train-track`` → :class:`CueNetModel`;
    ``backend="onnx"``: its export (``catpose export onnx``) →
    :class:`~catpose.tracking.onnx.OnnxCueModel`.

    Raises:
        FileNotFoundError: no such file.
        ValueError: not a catpose cue model of that backend (e.g. a single-frame one), or weights
            that do not match its saved config.
    """
    from catpose.models.checkpoint import read_checkpoint
    from catpose.tracking.training import track_config_from_dict

    path = Path(path)
    if backend not in ("torch", "onnx"):
        raise ValueError(f"load_cue_model: unknown backend {backend!r}; expected 'torch' or 'onnx'")
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such cue-model checkpoint file")
    if backend == "onnx":
        if path.suffix != ".onnx":
            raise ValueError(f"{path}: the onnx backend needs an exported cue model (catpose export onnx "
                             f"--weights {path} --out {path.with_suffix('.onnx').name})")
        from catpose.tracking.onnx import OnnxCueModel

        return OnnxCueModel(path, device=str(device))
    if path.suffix == ".onnx":
        raise ValueError(f"{path}: an ONNX cue model needs the onnx backend (--backend onnx, with an "
                         f"ONNX --weights too)")
    data = read_checkpoint(path)
    if data.get("kind") != CUE_CHECKPOINT_KIND:
        raise ValueError(
            f"{path}: not a cue-model checkpoint (kind {data.get('kind')!r}, expected "
            f"{CUE_CHECKPOINT_KIND!r}); single-frame weights go to --weights, cue models to --cue-weights"
        )
    try:
        cfg = track_config_from_dict(data["config"])
    except ValueError as exc:
        raise ValueError(f"{path}: invalid config inside the cue-model checkpoint: {exc}") from None
    net = CueNet(dataclasses.replace(cfg.model, pretrained=False), cfg.tracknet)
    try:
        net.load_state_dict({k: v.float() if v.is_floating_point() else v for k, v in data["model"].items()})
    except RuntimeError as exc:
        raise ValueError(f"{path}: weights do not match the saved cue-network config: {exc}") from None
    return CueNetModel(net, device)


CUE_CHECKPOINT_KIND = "catpose-cue-model-v1"


def count_parameters(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())
