"""Decode CenterPose head maps into per-image detections (torch ops, numpy results).

Every coordinate here is in **output-map pixels** (input pixels / stride), x along columns.
The centre of a detection is the integer peak of the centre heatmap plus the ``reg`` offset;
displacement keypoints are ``integer centre + hps`` (``hps`` = corner − integer centre, see
``docs/conventions.md``); heatmap keypoints are the integer peaks of the corner heatmaps
plus the shared ``hp_offset``.

Heads (``outputs`` keys, channels as in :data:`catpose.heads.HEADS`): ``hm`` (B, C, h, w) centre logits and ``hps`` (B, 16, h, w) are
required; ``reg`` (B, 2), ``wh`` (B, 2), ``hm_hp`` (B, 8) logits, ``hp_offset`` (B, 2) and
``scale`` (B, 3) are optional (ablation configs drop some of them).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F

from catpose.config import DecodeConfig
from catpose.heads import HEADS, NUM_CORNERS, PER_CLASS


@dataclass(frozen=True, eq=False)
class CornerPeaks:
    """Top peaks of the 8 corner heatmaps of one image.

    Attributes:
        points: (8, P, 2) peak positions (integer peak + ``hp_offset``), output px.
        scores: (8, P) sigmoid scores, descending per corner.
        valid: (8, P) ``scores > hp_threshold``.
    """

    points: np.ndarray
    scores: np.ndarray
    valid: np.ndarray


@dataclass(frozen=True, eq=False)
class Detections:
    """The detections of one image, sorted by descending score.

    Attributes:
        scores: (N,) centre-heatmap scores in (0, 1).
        categories: (N,) category indices (channel of ``hm``).
        centers_int: (N, 2) integer peak positions (x, y), output px.
        centers: (N, 2) sub-pixel centres (peak + ``reg``), output px.
        sizes: (N, 2) 2D box (w, h), output px: the ``wh`` head, or the extent of the
            displacement keypoints when the model has no ``wh`` head.
        keypoints_disp: (N, 8, 2) displacement keypoints (corners 1..8), output px.
        dims: (N, 3) relative dims [sx/sy, 1, sz/sy] from the ``scale`` head, or None.
        corner_peaks: corner-heatmap peaks of the image, or None without a ``hm_hp`` head.
        output_size: (w, h) of the output maps.
    """

    scores: np.ndarray
    categories: np.ndarray
    centers_int: np.ndarray
    centers: np.ndarray
    sizes: np.ndarray
    keypoints_disp: np.ndarray
    dims: np.ndarray | None
    corner_peaks: CornerPeaks | None
    output_size: tuple[int, int]

    def __len__(self) -> int:
        return int(self.scores.shape[0])

    @property
    def boxes(self) -> np.ndarray:
        """(N, 4) 2D boxes [x0, y0, x1, y1] around ``centers``, output px."""
        half = self.sizes / 2.0
        return np.concatenate([self.centers - half, self.centers + half], axis=1)


def peak_nms(heat: torch.Tensor, kernel: int = 3) -> torch.Tensor:
    """Zero every value of ``heat`` (B, C, h, w) that is not the maximum of its ``kernel`` window."""
    hmax = F.max_pool2d(heat, kernel, stride=1, padding=kernel // 2)
    return heat * (hmax == heat).to(heat.dtype)


def topk_peaks(heat: torch.Tensor, k: int) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Top ``k`` values over all channels and pixels of ``heat`` (B, C, h, w).

    Returns:
        scores (B, k), channel indices (B, k), flat pixel indices y·w + x (B, k).
    """
    b, c, h, w = heat.shape
    k = min(k, c * h * w)
    scores, flat = torch.topk(heat.reshape(b, -1), k)
    return scores, flat // (h * w), flat % (h * w)


def gather_features(feat: torch.Tensor, pix: torch.Tensor) -> torch.Tensor:
    """Values of ``feat`` (B, D, h, w) at flat pixel indices ``pix`` (B, ...) → (B, ..., D)."""
    b, d = feat.shape[:2]
    flat = feat.reshape(b, d, -1)
    idx = pix.reshape(b, 1, -1).expand(b, d, -1)
    out = torch.gather(flat, 2, idx)  # (B, D, n)
    return out.permute(0, 2, 1).reshape(*pix.shape, d)


def _require(outputs: Mapping[str, torch.Tensor], name: str) -> torch.Tensor:
    """Head ``name`` as a float tensor, checked against the head table's channels."""
    channels = HEADS[name].channels if HEADS[name].channels != PER_CLASS else None
    if name not in outputs:
        raise ValueError(
            f"decode: the network outputs have no {name!r} head (got {sorted(outputs)}); "
            f"it is required for decoding"
        )
    t = torch.as_tensor(outputs[name])
    if t.ndim != 4 or (channels is not None and t.shape[1] != channels):
        want = f"(B, {channels}, h, w)" if channels else "(B, C, h, w)"
        raise ValueError(f"decode: head {name!r}: expected shape {want}, got {tuple(t.shape)}")
    return t.float()


def _optional(outputs: Mapping[str, torch.Tensor], name: str) -> torch.Tensor | None:
    if name not in outputs or outputs[name] is None:
        return None
    return _require(outputs, name)


def merge_channel_groups(heat: torch.Tensor, groups: Sequence[int]) -> tuple[torch.Tensor, torch.Tensor]:
    """Merge heatmap channels that report the same category (e.g. cup and mug).

    Args:
        heat: (B, C, h, w) scores.
        groups: (C,) group id of each channel, ids 0..G−1.

    Returns:
        merged (B, G, h, w), the maximum over each group's channels, and channel (B, G, h, w)
        int64, the channel that gave it.
    """
    g = torch.as_tensor(list(groups), dtype=torch.int64)
    if g.numel() != heat.shape[1]:
        raise ValueError(f"decode: {g.numel()} channel groups for a heatmap of {heat.shape[1]} channels")
    n = int(g.max()) + 1
    merged, channel = [], []
    for k in range(n):
        idx = torch.nonzero(g == k).flatten()
        if idx.numel() == 0:
            raise ValueError(f"decode: channel group {k} has no channel (groups {list(groups)})")
        v, a = heat[:, idx].max(dim=1)
        merged.append(v)
        channel.append(idx[a])
    return torch.stack(merged, 1), torch.stack(channel, 1)


PointHeads = Callable[[str, torch.Tensor], "torch.Tensor | None"]
"""``point_heads(name, xy) -> (K, D)``: head ``name`` evaluated only at the output pixels ``xy``
(K, 2) long ``(x, y)`` of the single image of a batch, or None for a head it does not have."""


def decode(outputs: Mapping[str, torch.Tensor], cfg: DecodeConfig | None = None,
           groups: Sequence[int] | None = None, point_heads: PointHeads | None = None,
           thresholds: Sequence[float] | None = None) -> list[Detections]:
    """Decode a batch of head maps into one :class:`Detections` per image.

    Steps: sigmoid of ``hm``, 3x3 max-pool NMS (per category, or across categories with
    ``cfg.cross_category_nms``), top-K over categories and pixels, keep
    ``score > hm_threshold``, gather ``reg``, ``wh``, ``hps``, ``scale`` at the peaks. Corner
    heatmaps (``hm_hp``) get their own NMS and per-channel top-K, plus ``hp_offset``.

    Args:
        outputs: head maps, each (B, D, h, w) (torch tensors or numpy arrays).
        cfg: decoding options (defaults when None).
        groups: (C,) group id per ``hm`` channel; channels of one group (sub-classes of one
            category) share NMS and top-K, so one object gives one detection, labelled with
            the channel of the highest score (:func:`merge_channel_groups`). None: every
            channel on its own.
        point_heads: for a batch of one image, where the centre-peak heads (``reg``, ``wh``,
            ``hps``, ``scale``) are absent from ``outputs``: evaluates them at the detections'
            peaks only (:data:`PointHeads`; e.g. the tracker's cue network). Same detections as
            with the dense maps.
        thresholds: (C,) centre-score threshold per ``hm`` channel, replacing
            ``cfg.hm_threshold`` (``DecodeConfig.class_threshold``, resolved by the predictor's
            :meth:`~catpose.inference.predictor.Predictor.channel_thresholds`). None: the global one.

    Returns:
        B :class:`Detections`, in output-map pixels.
    """
    cfg = cfg or DecodeConfig()
    with torch.no_grad():
        hm = _require(outputs, "hm")
        b, _, h, w = hm.shape
        if point_heads is not None and b != 1:
            raise ValueError(f"decode: point_heads needs a batch of one image, got {b}")
        if point_heads is None or "hps" in outputs:
            _require(outputs, "hps")
        for name, t in outputs.items():
            if t is not None and tuple(t.shape[-2:]) != (h, w):
                raise ValueError(f"decode: head {name!r} is {tuple(t.shape)}, expected maps of {h}x{w}")

        heat = torch.sigmoid(hm)
        channel = None
        if groups is not None:
            heat, channel = merge_channel_groups(heat, groups)
        if cfg.cross_category_nms:  # the best category in the window, as well as the best pixel
            k = cfg.nms_kernel
            best = F.max_pool2d(heat.amax(dim=1, keepdim=True), k, stride=1, padding=k // 2)
            heat = peak_nms(heat, k) * (heat >= best).to(heat.dtype)
        else:
            heat = peak_nms(heat, cfg.nms_kernel)
        scores, cats, pix = topk_peaks(heat, cfg.max_objects)
        if channel is not None:  # group index → the channel that won at that pixel
            hw = h * w
            cats = torch.gather(channel.reshape(b, -1), 1, cats * hw + pix)
        xs = (pix % w).float()
        ys = (pix // w).float()
        centers_int = torch.stack([xs, ys], dim=-1)  # (B, K, 2)
        above = _above_threshold(scores, cats, cfg.hm_threshold, thresholds, hm.shape[1])
        kept = above[0].nonzero().flatten() if point_heads is not None else None

        def at_peaks(name: str) -> torch.Tensor | None:  # (B, K, D) head values at the peaks
            if name in outputs or point_heads is None:
                t = _optional(outputs, name)
                return None if t is None else gather_features(t, pix)
            v = point_heads(name, centers_int[0, kept].long())  # only where a detection is kept
            if v is None:
                return None
            v = torch.as_tensor(v).float()
            d = HEADS[name].channels
            if v.ndim != 2 or v.shape != (len(kept), d):
                raise ValueError(f"decode: point head {name!r}: expected shape {(len(kept), d)}, got {tuple(v.shape)}")
            full = v.new_zeros(1, pix.shape[1], d)
            full[0, kept] = v
            return full

        reg, hps_at, wh_at, dims = at_peaks("reg"), at_peaks("hps"), at_peaks("wh"), at_peaks("scale")
        if hps_at is None:
            _require(outputs, "hps")  # the clear error
        centers = centers_int + reg if reg is not None else centers_int
        kps = centers_int[:, :, None, :] + hps_at.reshape(b, -1, NUM_CORNERS, 2)
        if wh_at is not None:
            sizes = wh_at.clamp(min=0.0)
        else:
            sizes = kps.amax(dim=2) - kps.amin(dim=2)
        peaks = _corner_peaks(outputs, cfg)

    results = []
    for i in range(b):
        keep = above[i].numpy()
        results.append(
            Detections(
                scores=scores[i].numpy()[keep].astype(np.float64),
                categories=cats[i].numpy()[keep].astype(np.int64),
                centers_int=centers_int[i].numpy()[keep].astype(np.int64),
                centers=centers[i].numpy()[keep].astype(np.float64),
                sizes=sizes[i].numpy()[keep].astype(np.float64),
                keypoints_disp=kps[i].numpy()[keep].astype(np.float64),
                dims=None if dims is None else dims[i].numpy()[keep].astype(np.float64),
                corner_peaks=None if peaks is None else _slice_peaks(peaks, i),
                output_size=(w, h),
            )
        )
    return results


def _above_threshold(scores: torch.Tensor, cats: torch.Tensor, threshold: float,
                     thresholds: Sequence[float] | None, channels: int) -> torch.Tensor:
    """(B, K) whether each peak's score is above its channel's threshold (or the global one)."""
    if thresholds is None:
        return scores > threshold
    table = torch.as_tensor(np.asarray(thresholds, dtype=np.float32))
    if table.ndim != 1 or table.shape[0] != channels:
        raise ValueError(f"decode: thresholds must have one value per hm channel ({channels}), "
                         f"got shape {tuple(table.shape)}")
    return scores > table[cats]


def _corner_peaks(outputs: Mapping[str, torch.Tensor], cfg: DecodeConfig):
    hm_hp = _optional(outputs, "hm_hp")
    if hm_hp is None:
        return None
    b, _, h, w = hm_hp.shape
    heat = peak_nms(torch.sigmoid(hm_hp), cfg.nms_kernel)
    k = min(cfg.hp_topk, h * w)
    scores, pix = torch.topk(heat.reshape(b, NUM_CORNERS, -1), k)  # (B, 8, P)
    points = torch.stack([(pix % w).float(), (pix // w).float()], dim=-1)  # (B, 8, P, 2)
    offset = _optional(outputs, "hp_offset")
    if offset is not None:
        points = points + gather_features(offset, pix)
    return scores, points, scores > cfg.hp_threshold


def _slice_peaks(peaks, i: int) -> CornerPeaks:
    scores, points, valid = peaks
    return CornerPeaks(
        points=points[i].numpy().astype(np.float64),
        scores=scores[i].numpy().astype(np.float64),
        valid=valid[i].numpy(),
    )
