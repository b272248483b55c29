"""Prior-frame cues: a previous pose estimate rendered as images aligned with the frame.

The tracker feeds the previous frame's estimate to a cue-conditioned model as extra input
channels of the same height and width as the image (``docs/tracking.md``, "How it works").
Two cue sets are rendered here, vectorised in torch over a batch and over several objects:

- the seed's (Mei et al. 2025): **9 keypoint heatmaps** (centre + 8 corners, in catpose's
  keypoint order, ``docs/conventions.md``) and **16 affinity fields** (for each corner an x and a y
  channel holding the unit vector from the corner towards the centre keypoint, written on the
  pixels near the corner→centre segment, zero elsewhere);
- CenterPoseTrack's (Lin et al. 2022): the previous image (3 channels), a previous centre heatmap
  (at the centre of the 2D box of the 8 corners, CenterPose's detection centre) and 8 previous
  corner heatmaps, both with CenterNet's Gaussian radius.

Pixel model: the pixel in row ``i``, column ``j`` samples the point ``(x, y) = (j + 0.5, i + 0.5)``
of the keypoints' pixel frame (the pixel-corner model of the training targets: the integer cell
``(x, y)`` covers ``[x, x+1) × [y, y+1)``), so a keypoint at ``(3.5, 2.5)`` peaks exactly at
row 2, column 3.

Shapes: keypoints ``(B, N, 9, 2)`` pixels (x along columns), ``valid (B, N)`` bool (padding
objects are ``False``); heatmaps ``(B, 9, H, W)``; fields ``(B, 16, H, W)`` ordered
``[u1, v1, u2, v2, ..., u8, v8]`` (corner 1's x and y components first).

Design choices the paper leaves open are :class:`CueConfig` values (documented in
``docs/tracking.md``):

- Gaussian size: ``σ = max(r · s, sigma_min_px)`` with ``s = sqrt(w · h)`` of the 2D box of the
  8 projected corners (``heatmap_sigma="relative"``), or CenterNet's ``σ = (2·radius + 1) / 6``
  with ``radius = gaussian_radius((h, w), 0.7)`` (``"centernet"``, the estimator's own targets).
- Field width: a pixel belongs to corner k's field if its projection onto the segment falls
  within it (``0 ≤ t ≤ L``) and its distance to the segment's line is at most
  ``max(field_halfwidth_px, field_halfwidth_rel · s)``. Where fields of several objects overlap,
  their unit vectors are averaged (OpenPose's part-affinity-field rule).
- Several objects: heatmaps take the element-wise maximum over objects.

Example:
    >>> import torch
    >>> kp = torch.zeros(1, 1, 9, 2)
    >>> kp[0, 0, :, 0], kp[0, 0, :, 1] = 8.0, 8.0
    >>> kp[0, 0, 1] = torch.tensor([2.0, 8.0])
    >>> hm = keypoint_heatmaps(kp, torch.ones(1, 1, dtype=torch.bool), (16, 16), CueConfig())
    >>> tuple(hm.shape)
    (1, 9, 16, 16)
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal

import torch

NUM_KEYPOINTS = 9
NUM_CORNERS = 8

HeatmapSigma = Literal["relative", "centernet"]
CueSet = Literal["none", "seed", "centerposetrack"]
CUE_SETS: tuple[str, ...] = ("none", "seed", "centerposetrack")


@dataclass(frozen=True)
class CueConfig:
    """Which cues are rendered and how (each field a config value, for the ablations).

    Attributes:
        cue_set: ``"seed"`` (9 heatmaps + 16 fields, switchable below), ``"centerposetrack"``
            (previous image + centre heatmap + 8 corner heatmaps) or ``"none"`` (RGB only).
        prev_image: seed set: also give the previous image (3 channels) as the first channels.
        heatmaps: seed set: the 9 keypoint heatmaps.
        fields: seed set: the 16 affinity fields.
        heatmap_sigma: ``"relative"`` (σ = r·s) or ``"centernet"`` (CenterNet's radius).
        r: the adaptive factor of ``"relative"``: σ as a fraction of the object's projected size s.
        sigma_min_px: lower bound of σ in pixels.
        field_halfwidth_px: affinity fields: minimum half-width of the written band, pixels.
        field_halfwidth_rel: affinity fields: half-width as a fraction of s (the larger wins).
    """

    cue_set: CueSet = "seed"
    prev_image: bool = False
    heatmaps: bool = True
    fields: bool = True
    heatmap_sigma: HeatmapSigma = "relative"
    r: float = 0.05
    sigma_min_px: float = 1.0
    field_halfwidth_px: float = 1.0
    field_halfwidth_rel: float = 0.02

    def __post_init__(self) -> None:
        if self.cue_set not in CUE_SETS:
            raise ValueError(f"CueConfig.cue_set: expected one of {list(CUE_SETS)}, got {self.cue_set!r}")
        if self.heatmap_sigma not in ("relative", "centernet"):
            raise ValueError(
                f"CueConfig.heatmap_sigma: expected 'relative' or 'centernet', got {self.heatmap_sigma!r}"
            )
        for name in ("r", "sigma_min_px", "field_halfwidth_px", "field_halfwidth_rel"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"CueConfig.{name}: expected a finite number >= 0, got {v}")
        if self.heatmap_sigma == "relative" and self.r <= 0 and self.sigma_min_px <= 0:
            raise ValueError("CueConfig: r and sigma_min_px cannot both be 0 (zero-width Gaussians)")

    @property
    def num_channels(self) -> int:
        """Number of cue channels :func:`render_cues` returns."""
        if self.cue_set == "none":
            return 0
        if self.cue_set == "centerposetrack":
            return 3 + 1 + NUM_CORNERS
        return 3 * self.prev_image + NUM_KEYPOINTS * self.heatmaps + 2 * NUM_CORNERS * self.fields

    def replace(self, **kw) -> CueConfig:
        return dataclasses.replace(self, **kw)


# ---------------------------------------------------------------------------- helpers
def check_keypoints(keypoints: torch.Tensor, valid: torch.Tensor | None) -> tuple[torch.Tensor, torch.Tensor]:
    """Validate ``keypoints (B, N, 9, 2)`` and ``valid (B, N)``; returns float keypoints and bool valid."""
    if not isinstance(keypoints, torch.Tensor):
        keypoints = torch.as_tensor(keypoints)
    if keypoints.ndim != 4 or keypoints.shape[2:] != (NUM_KEYPOINTS, 2):
        raise ValueError(f"cues: keypoints must have shape (B, N, 9, 2), got {tuple(keypoints.shape)}")
    b, n = keypoints.shape[:2]
    if valid is None:
        valid = torch.ones(b, n, dtype=torch.bool, device=keypoints.device)
    elif not isinstance(valid, torch.Tensor):
        valid = torch.as_tensor(valid)
    if tuple(valid.shape) != (b, n):
        raise ValueError(f"cues: valid must have shape (B, N) = {(b, n)}, got {tuple(valid.shape)}")
    kp = keypoints.float()
    valid = valid.to(torch.bool) & torch.isfinite(kp).all(dim=-1).all(dim=-1)
    return torch.nan_to_num(kp), valid


def _check_size(size) -> tuple[int, int]:
    try:
        h, w = int(size[0]), int(size[1])
    except (TypeError, ValueError, IndexError):
        raise ValueError(f"cues: size must be (H, W), got {size!r}") from None
    if h < 1 or w < 1:
        raise ValueError(f"cues: size must be positive (H, W), got {size!r}")
    return h, w


def projected_size(keypoints: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Width, height and ``s = sqrt(w·h)`` of the 2D box of the 8 corners: each (B, N), pixels."""
    corners = keypoints[..., 1:, :]
    wh = corners.amax(dim=-2) - corners.amin(dim=-2)
    w, h = wh[..., 0].clamp_min(0), wh[..., 1].clamp_min(0)
    return w, h, torch.sqrt(w * h)


def centernet_radius(h: torch.Tensor, w: torch.Tensor, min_overlap: float = 0.7) -> torch.Tensor:
    """CenterNet's ``gaussian_radius((h, w), min_overlap)`` element-wise (the minimum of three
    quadratic roots), as :func:`catpose.data.targets.gaussian_radius`; tensors of any shape."""
    h, w = h.double(), w.double()
    b1 = h + w
    c1 = w * h * (1 - min_overlap) / (1 + min_overlap)
    r1 = (b1 + torch.sqrt((b1 * b1 - 4 * c1).clamp_min(0))) / 2
    b2 = 2 * (h + w)
    c2 = (1 - min_overlap) * w * h
    r2 = (b2 + torch.sqrt((b2 * b2 - 16 * c2).clamp_min(0))) / 2
    a3 = 4 * min_overlap
    b3 = -2 * min_overlap * (h + w)
    c3 = (min_overlap - 1) * w * h
    r3 = (b3 + torch.sqrt((b3 * b3 - 4 * a3 * c3).clamp_min(0))) / 2
    return torch.minimum(torch.minimum(r1, r2), r3).float()


def heatmap_sigma(keypoints: torch.Tensor, cfg: CueConfig) -> torch.Tensor:
    """σ (B, N) in pixels of each object's Gaussians under ``cfg.heatmap_sigma``."""
    w, h, s = projected_size(keypoints)
    if cfg.heatmap_sigma == "centernet":
        radius = torch.floor(centernet_radius(h, w)).clamp_min(0)
        sigma = (2 * radius + 1) / 6.0
    else:
        sigma = cfg.r * s
    return sigma.clamp_min(max(cfg.sigma_min_px, 1e-3))


def _grid(h: int, w: int, device) -> tuple[torch.Tensor, torch.Tensor]:
    ys = torch.arange(h, device=device, dtype=torch.float32) + 0.5
    xs = torch.arange(w, device=device, dtype=torch.float32) + 0.5
    return xs.view(1, 1, 1, 1, w), ys.view(1, 1, 1, h, 1)


# ---------------------------------------------------------------------------- cue maps
def gaussian_heatmaps(
    points: torch.Tensor, sigma: torch.Tensor, valid: torch.Tensor, size: tuple[int, int]
) -> torch.Tensor:
    """Element-wise max over objects of Gaussians ``exp(−d² / 2σ²)`` (peak 1).

    Args:
        points: (B, N, K, 2) pixel positions (K channels).
        sigma: (B, N) σ of each object's Gaussians, pixels.
        valid: (B, N) objects to draw.
        size: (H, W) of the maps.

    Returns:
        (B, K, H, W) float32 in [0, 1].
    """
    h, w = _check_size(size)
    b, n, k = points.shape[:3]
    if n == 0:
        return points.new_zeros(b, k, h, w)
    xs, ys = _grid(h, w, points.device)
    px = points[..., 0].reshape(b, n, k, 1, 1)
    py = points[..., 1].reshape(b, n, k, 1, 1)
    inv = (1.0 / (2.0 * sigma.float() ** 2)).reshape(b, n, 1, 1, 1)
    # separable: exp(-(dx² + dy²)/2σ²) = exp(-dx²/2σ²) · exp(-dy²/2σ²), a row times a column, so
    # the only full-size (B, N, K, H, W) operation is one product (the tracker renders per frame)
    gx = torch.exp(-((xs - px) ** 2) * inv) * valid.reshape(b, n, 1, 1, 1)  # (B, N, K, 1, W)
    gy = torch.exp(-((ys - py) ** 2) * inv)  # (B, N, K, H, 1)
    if n == 1:
        return (gx * gy)[:, 0]
    return (gx * gy).amax(dim=1)


def keypoint_heatmaps(
    keypoints: torch.Tensor, valid: torch.Tensor | None, size: tuple[int, int], cfg: CueConfig
) -> torch.Tensor:
    """The seed's 9 keypoint heatmaps (centre + 8 corners): (B, 9, H, W).

    Args:
        keypoints: (B, N, 9, 2) projected cuboid keypoints, pixels of the maps' frame.
        valid: (B, N) which objects exist (None = all).
        size: (H, W).
        cfg: Gaussian size rule (``heatmap_sigma``, ``r``, ``sigma_min_px``).
    """
    kp, valid = check_keypoints(keypoints, valid)
    return gaussian_heatmaps(kp, heatmap_sigma(kp, cfg), valid, size)


def affinity_fields(
    keypoints: torch.Tensor, valid: torch.Tensor | None, size: tuple[int, int], cfg: CueConfig
) -> torch.Tensor:
    """The seed's 16 affinity fields: (B, 16, H, W), ``[u1, v1, ..., u8, v8]``.

    For corner k (1..8) the field holds the unit vector ``(c0 − ck) / |c0 − ck|`` on the pixels
    whose sample point p satisfies ``0 ≤ (p − ck)·e ≤ L`` and ``|(p − ck) × e| ≤ half-width``
    (``e`` the unit vector, ``L`` the segment length), zero elsewhere; overlapping objects'
    vectors are averaged. A corner that coincides with the centre (L < 1e-6) writes nothing.

    Args:
        keypoints: (B, N, 9, 2) projected cuboid keypoints, pixels.
        valid: (B, N) which objects exist (None = all).
        size: (H, W).
        cfg: band half-width (``field_halfwidth_px``, ``field_halfwidth_rel``).
    """
    kp, valid = check_keypoints(keypoints, valid)
    h, w = _check_size(size)
    b, n = kp.shape[:2]
    if n == 0:
        return kp.new_zeros(b, 2 * NUM_CORNERS, h, w)
    _, _, s = projected_size(kp)
    half = (cfg.field_halfwidth_rel * s).clamp_min(cfg.field_halfwidth_px).reshape(b, n, 1, 1, 1)
    centre = kp[:, :, :1, :]  # (B, N, 1, 2)
    corners = kp[:, :, 1:, :]  # (B, N, 8, 2)
    vec = centre - corners
    length = vec.norm(dim=-1)  # (B, N, 8)
    ok = (length > 1e-6) & valid[..., None]
    e = vec / length.clamp_min(1e-6)[..., None]
    acc = kp.new_zeros(b, NUM_CORNERS, 2, h, w)
    cnt = kp.new_zeros(b, NUM_CORNERS, h, w)
    # Each object writes only near its segments: compute it on the crop of its 9 keypoints
    # widened by its half-width (same values as the full image, a fraction of the work).
    half = torch.where(ok.reshape(b, n, NUM_CORNERS, 1, 1), half, torch.full_like(half, -1.0))
    xs, ys = _grid(h, w, kp.device)
    reach = half.amax(dim=2).reshape(b, n, 1)
    lo = (kp.amin(dim=2) - reach).floor() - 1.0
    hi = (kp.amax(dim=2) + reach).ceil() + 1.0
    lim = torch.tensor([w, h], dtype=kp.dtype, device=kp.device)
    lo = torch.minimum(lo.clamp_min(0.0), lim).long().tolist()
    hi = torch.minimum(hi.clamp_min(0.0), lim).long().tolist()
    for bi, ni in ok.any(dim=-1).nonzero().tolist():
        (x0, y0), (x1, y1) = lo[bi][ni], hi[bi][ni]
        if x1 <= x0 or y1 <= y0:
            continue
        ck, ek = corners[bi, ni].reshape(NUM_CORNERS, 2, 1, 1), e[bi, ni].reshape(NUM_CORNERS, 2, 1, 1)
        dx = xs[0, 0, :, :, x0:x1] - ck[:, 0]  # (8, 1, w')
        dy = ys[0, 0, :, y0:y1, :] - ck[:, 1]  # (8, h', 1)
        along = dx * ek[:, 0] + dy * ek[:, 1]
        across = (dx * ek[:, 1] - dy * ek[:, 0]).abs_()
        on = ((along >= 0) & (along <= length[bi, ni].reshape(NUM_CORNERS, 1, 1))
              & (across <= half[bi, ni].reshape(NUM_CORNERS, 1, 1))).float()
        acc[bi, :, :, y0:y1, x0:x1] += on[:, None] * ek
        cnt[bi, :, y0:y1, x0:x1] += on
    out = acc / cnt.clamp_min(1.0)[:, :, None]
    return out.reshape(b, 2 * NUM_CORNERS, h, w)


def box_centers(keypoints: torch.Tensor) -> torch.Tensor:
    """(B, N, 2) centre of the 2D box of the 8 corners (CenterPose's detection centre)."""
    corners = keypoints[..., 1:, :]
    return (corners.amax(dim=-2) + corners.amin(dim=-2)) / 2.0


def centerposetrack_heatmaps(
    keypoints: torch.Tensor, valid: torch.Tensor | None, size: tuple[int, int]
) -> torch.Tensor:
    """CenterPoseTrack's previous centre heatmap and 8 corner heatmaps: (B, 1 + 8, H, W).

    The centre is that of the corners' 2D box; σ = (2·radius + 1)/6 with CenterNet's radius.
    """
    kp, valid = check_keypoints(keypoints, valid)
    cfg = CueConfig(heatmap_sigma="centernet", sigma_min_px=1.0 / 6.0)
    pts = torch.cat([box_centers(kp)[:, :, None, :], kp[:, :, 1:, :]], dim=2)
    return gaussian_heatmaps(pts, heatmap_sigma(kp, cfg), valid, size)


def render_cues(
    keypoints: torch.Tensor,
    valid: torch.Tensor | None,
    size: tuple[int, int],
    cfg: CueConfig,
    prev_image: torch.Tensor | None = None,
) -> torch.Tensor:
    """The cue tensor of ``cfg``: (B, cfg.num_channels, H, W), float32.

    Args:
        keypoints: (B, N, 9, 2) previous projected cuboids, pixels of the (network input) frame.
        valid: (B, N) which objects exist (None = all).
        size: (H, W) of the frame.
        cfg: the cue set.
        prev_image: (B, 3, H, W) previous (normalised) image; required when the set uses it.
    """
    kp, valid = check_keypoints(keypoints, valid)
    h, w = _check_size(size)
    b = kp.shape[0]
    parts: list[torch.Tensor] = []
    uses_image = cfg.cue_set == "centerposetrack" or (cfg.cue_set == "seed" and cfg.prev_image)
    if uses_image:
        if prev_image is None:
            raise ValueError(f"render_cues: cue set {cfg.cue_set!r} needs prev_image (B, 3, H, W)")
        if tuple(prev_image.shape) != (b, 3, h, w):
            raise ValueError(
                f"render_cues: prev_image must have shape {(b, 3, h, w)}, got {tuple(prev_image.shape)}"
            )
        parts.append(prev_image.float())
    if cfg.cue_set == "centerposetrack":
        parts.append(centerposetrack_heatmaps(kp, valid, (h, w)))
    elif cfg.cue_set == "seed":
        if cfg.heatmaps:
            parts.append(keypoint_heatmaps(kp, valid, (h, w), cfg))
        if cfg.fields:
            parts.append(affinity_fields(kp, valid, (h, w), cfg))
    if not parts:
        return kp.new_zeros(b, 0, h, w)
    return torch.cat(parts, dim=1)
