"""Training the cue network on video with simulated priors (``catpose train-track``).

Each training item is a frame ``t`` of a video and the ground truth of a frame ``t − k``
(``k`` uniform in ``[gap_min, gap_max]``, clipped at the video's start) of the same video. Both
frames get the same augmentation (one random draw: zoom, shift, flip, colour), the current frame
gets the estimator's targets (:func:`catpose.data.targets.build_targets`) plus the tracking
targets, and the previous frame's projected cuboids are turned into a **simulated prior**
(:func:`simulate_priors`, CenterPoseTrack's recipe) and rendered as cues
(:func:`render_prior_cues`, identical to :func:`catpose.tracking.cues.render_cues` when nothing
is dropped).

Prior simulation per previous-frame object (s = ``sqrt(w·h)`` of its corners' 2D box, w/h its
sides, all in network-input pixels):

- dropped with probability ``drop_center`` (no cue for it);
- otherwise all 9 keypoints shifted by ``N(0, (jitter_center·w)²)`` in x and
  ``N(0, (jitter_center·h)²)`` in y, then each corner moved by ``N(0, (jitter_corner·s)²)``;
- each corner dropped with probability ``drop_corner`` (its heatmap and field not drawn), or
  else, with probability ``fp_corner``, drawn at a uniformly random point of the object's box
  grown by 25 % (a false corner);
- with probability ``fp_center`` a false-positive object is added: a copy of the prior shifted
  by ``s · U(0.5, 1.5)`` in a uniformly random direction.

Losses (:func:`track_loss`): the estimator's (:func:`catpose.engine.losses.centerpose_loss`,
min over symmetry variants), L1 of ``tracking`` (2D box centre → previous centre, output px) at
objects present in both frames, L1 of ``tracking_hp`` at corners visible in both frames of
non-symmetric objects, and Gaussian negative log-likelihoods ``½(e²·exp(−v) + v)`` of the
log-variance heads ``v`` against the (detached) errors ``e`` of the displacement corners
(``hps_logvar``), of the heatmap corners (``hm_hp_logvar``: the highest ``hm_hp`` peak within
``nll_window`` cells of the true corner + ``hp_offset``) and of the relative dims
(``scale_logvar``). Detaching the errors keeps the NLL from pulling the estimates themselves.

Run folder (``train.run_root / name``): ``config.yaml``, ``train_log.csv``, ``last.pt`` (full
state, written every ``train.checkpoint_every_min`` and at the end; ``--resume`` continues it),
``model.pt`` (final weights). Checkpoints are catpose checkpoints with ``kind`` =
:data:`~catpose.tracking.network.CUE_CHECKPOINT_KIND`; :func:`~catpose.tracking.network.load_cue_model`
loads them.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import signal
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset

from catpose.config import (
    DataConfig,
    EvalConfig,
    LossWeights,
    ModelConfig,
    TrainConfig,
    _build,
    apply_overrides,
)
from catpose.data.targets import build_targets
from catpose.data.transforms import Augmenter, image_to_tensor
from catpose.engine.losses import centerpose_loss, gather_feat, select_variants
from catpose.engine.run_folder import worker_ignores_sigterm
from catpose.structures import Sample
from catpose.tracking.cues import (
    NUM_CORNERS,
    CueConfig,
    affinity_fields,
    box_centers,
    centernet_radius,
    gaussian_heatmaps,
    heatmap_sigma,
)
from catpose.tracking.network import CUE_CHECKPOINT_KIND, CueNet, TrackNetConfig, warm_start

log = logging.getLogger(__name__)

LAST = "last.pt"
FINAL = "model.pt"


# ------------------------------------------------------------------------------------ config
@dataclass(frozen=True)
class PriorConfig:
    """Simulated-prior rates (CenterPoseTrack's defaults; see the module docstring)."""

    jitter_center: float = 0.05
    drop_center: float = 0.2
    fp_center: float = 0.1
    jitter_corner: float = 0.03
    drop_corner: float = 0.1
    fp_corner: float = 0.05

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = float(getattr(self, f.name))
            if not math.isfinite(v) or v < 0 or (f.name.startswith(("drop", "fp")) and v > 1):
                kind = "a probability in [0, 1]" if f.name.startswith(("drop", "fp")) else "a number >= 0"
                raise ValueError(f"priors.{f.name}: expected {kind}, got {v}")


@dataclass(frozen=True)
class TrackTrainConfig:
    """Video sampling and the extra loss weights.

    Attributes:
        gap_min / gap_max: the prior comes from the frame ``k`` earlier, k uniform in
            [gap_min, gap_max].
        rgb_lr_mult: learning-rate multiplier of the warm-started parts (RGB encoder, neck,
            estimator heads); the cue branch, transformer and new heads use ``train.lr``.
        tracking / tracking_hp / nll: loss weights of the offsets and of the NLL terms.
        nll_window: half-size (cells) of the window searched for a corner's heatmap peak.
        logvar_clamp: log-variances are clamped to ±this in the NLL.
        estimator_share: probability that an item's prior is, instead of simulated, the
            single-frame estimator's own output on the previous image (the frozen
            ``tracknet.init_from`` model, detections above ``estimator_threshold``; the centre
            keypoint is taken as the mean of the 8 corners). Costs one estimator forward per such
            item and step.
        estimator_threshold: centre-score threshold of those detections.
        val_videos: at most this many validation videos for the validation loss.
    """

    gap_min: int = 1
    gap_max: int = 3
    rgb_lr_mult: float = 0.1
    tracking: float = 1.0
    tracking_hp: float = 0.1
    nll: float = 0.1
    nll_window: int = 2
    logvar_clamp: float = 10.0
    estimator_share: float = 0.0
    estimator_threshold: float = 0.3
    val_videos: int = 8

    def __post_init__(self) -> None:
        if not 1 <= self.gap_min <= self.gap_max:
            raise ValueError(f"track: expected 1 <= gap_min <= gap_max, got {self.gap_min}, {self.gap_max}")
        for name in ("rgb_lr_mult", "tracking", "tracking_hp", "nll", "logvar_clamp"):
            v = float(getattr(self, name))
            if not math.isfinite(v) or v < 0:
                raise ValueError(f"track.{name}: expected a number >= 0, got {v}")
        if not 0 <= self.estimator_share <= 1 or not 0 < self.estimator_threshold < 1:
            raise ValueError(
                f"track: expected estimator_share in [0, 1] and estimator_threshold in (0, 1), got "
                f"{self.estimator_share}, {self.estimator_threshold}"
            )
        if self.nll_window < 0:
            raise ValueError(f"track.nll_window: expected >= 0, got {self.nll_window}")


@dataclass(frozen=True)
class TrackExperimentConfig:
    """One cue-network training run: the estimator's sections plus ``tracknet``, ``priors``, ``track``.

    ``model`` describes the RGB side (backbone, neck, heads, input size, categories); when
    ``tracknet.init_from`` names a checkpoint, its model section is the default and the YAML's
    ``model`` keys override it (e.g. ``model.freeze_at``).
    """

    name: str = "track"
    data: DataConfig = field(default_factory=DataConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    train: TrainConfig = field(default_factory=TrainConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    tracknet: TrackNetConfig = field(default_factory=TrackNetConfig)
    priors: PriorConfig = field(default_factory=PriorConfig)
    track: TrackTrainConfig = field(default_factory=TrackTrainConfig)

    @property
    def run_dir(self) -> Path:
        return Path(self.train.run_root) / self.name


def track_config_from_dict(data: dict | None, overrides: Sequence[str] = ()) -> TrackExperimentConfig:
    """Validate a YAML-like dict (+ ``a.b=value`` overrides) into a :class:`TrackExperimentConfig`.

    Raises:
        ValueError: unknown keys (closest known key suggested), wrong types or values; names the
            field.
    """
    data = apply_overrides(data or {}, list(overrides))
    net = data.get("tracknet")
    init = net.get("init_from") if isinstance(net, dict) else None
    if init:
        from catpose.models.checkpoint import read_checkpoint

        try:
            model = dict(read_checkpoint(init)["config"]["model"])
        except (ValueError, KeyError, TypeError) as exc:
            raise ValueError(f"tracknet.init_from: {exc}") from None
        given = data.get("model") or {}
        if not isinstance(given, dict):
            raise ValueError(f"model: expected a mapping, got {given!r}")
        data["model"] = {**model, **given}  # the checkpoint's layout, the YAML's keys win
    try:
        return _build(TrackExperimentConfig, data)
    except TypeError as exc:
        raise ValueError(str(exc)) from None


def load_track_config(path: str | Path, overrides: Sequence[str] = ()) -> TrackExperimentConfig:
    """Read a YAML cue-network config (e.g. ``configs/track_cpu.yaml``) plus overrides."""
    from catpose.config import read_yaml_mapping

    data = read_yaml_mapping(path)
    try:
        return track_config_from_dict(data, overrides)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


# ------------------------------------------------------------------------------------ priors
@dataclass(frozen=True)
class SimulatedPriors:
    """Priors of one image (network-input pixels).

    Attributes:
        keypoints: (M, 9, 2) keypoints of the drawn objects (M = kept objects + false positives).
        keep: (M, 9) bool: which keypoints are drawn (the centre always, corners unless dropped).
        false_positive: (M,) bool: added false-positive objects.
    """

    keypoints: np.ndarray
    keep: np.ndarray
    false_positive: np.ndarray


def simulate_priors(keypoints: np.ndarray, cfg: PriorConfig, rng: np.random.Generator) -> SimulatedPriors:
    """CenterPoseTrack-style noisy priors from ground-truth keypoints ``(N, 9, 2)`` (module docstring)."""
    kp = np.asarray(keypoints, dtype=np.float64).reshape(-1, 9, 2)
    out_kp, out_keep, out_fp = [], [], []
    for obj in kp:
        corners = obj[1:]
        lo, hi = corners.min(axis=0), corners.max(axis=0)
        w, h = np.maximum(hi - lo, 1e-6)
        s = math.sqrt(w * h)
        if rng.random() < cfg.drop_center:
            continue
        p = obj + rng.normal(0.0, 1.0, 2) * (cfg.jitter_center * np.array([w, h]))
        p[1:] += rng.normal(0.0, cfg.jitter_corner * s, (NUM_CORNERS, 2))
        keep = np.ones(9, bool)
        dropped = rng.random(NUM_CORNERS) < cfg.drop_corner
        keep[1:] = ~dropped
        false = (~dropped) & (rng.random(NUM_CORNERS) < cfg.fp_corner)
        if false.any():
            c, half = (lo + hi) / 2, 0.625 * np.array([w, h])
            p[1:][false] = c + rng.uniform(-1.0, 1.0, (int(false.sum()), 2)) * half
        out_kp.append(p)
        out_keep.append(keep)
        out_fp.append(False)
        if rng.random() < cfg.fp_center:
            ang = rng.uniform(0, 2 * math.pi)
            shift = s * rng.uniform(0.5, 1.5) * np.array([math.cos(ang), math.sin(ang)])
            out_kp.append(p + shift)
            out_keep.append(keep.copy())
            out_fp.append(True)
    if not out_kp:
        return SimulatedPriors(np.zeros((0, 9, 2)), np.zeros((0, 9), bool), np.zeros(0, bool))
    return SimulatedPriors(np.stack(out_kp), np.stack(out_keep), np.array(out_fp))


def render_prior_cues(
    keypoints: torch.Tensor, keep: torch.Tensor, size: tuple[int, int], cfg: CueConfig,
    prev_image: torch.Tensor | None = None,
) -> torch.Tensor:
    """:func:`~catpose.tracking.cues.render_cues` with per-keypoint drops: (B, cfg.num_channels, H, W).

    Args:
        keypoints: (B, N, 9, 2) prior keypoints, pixels; ``keep`` (B, N, 9) bool (an object with
            no kept keypoint is absent; padding objects are all-False).
        size: (H, W).
        cfg: the cue set.
        prev_image: (B, 3, H, W), for the sets that use the previous image.
    """
    kp = torch.nan_to_num(keypoints.float())
    keep = keep.bool()
    valid = keep.any(dim=-1)
    h, w = size
    b = kp.shape[0]
    parts = []
    uses_image = cfg.cue_set == "centerposetrack" or (cfg.cue_set == "seed" and cfg.prev_image)
    if uses_image:
        if prev_image is None or tuple(prev_image.shape) != (b, 3, h, w):
            raise ValueError(f"render_prior_cues: cue set {cfg.cue_set!r} needs prev_image (B, 3, H, W)")
        parts.append(prev_image.float())
    far = torch.full_like(kp, -1e4)
    if cfg.cue_set == "centerposetrack":
        pts = torch.cat([box_centers(kp)[:, :, None, :], kp[:, :, 1:, :]], dim=2)
        pts = torch.where(keep[..., None], pts, far)
        corners = kp[..., 1:, :]
        wh = (corners.amax(dim=-2) - corners.amin(dim=-2)).clamp_min(0)
        radius = torch.floor(centernet_radius(wh[..., 1], wh[..., 0])).clamp_min(0)
        sigma = ((2 * radius + 1) / 6.0).clamp_min(1.0 / 6.0)
        parts.append(gaussian_heatmaps(pts, sigma, valid, (h, w)))
    elif cfg.cue_set == "seed":
        if cfg.heatmaps:
            sigma = heatmap_sigma(kp, cfg)
            parts.append(gaussian_heatmaps(torch.where(keep[..., None], kp, far), sigma, valid, (h, w)))
        if cfg.fields:
            centre = kp[:, :, :1, :].expand_as(kp)
            # a dropped corner is put on the centre: its field writes nothing (the band width,
            # from the corners' box, may then shrink slightly; it is >= field_halfwidth_px anyway)
            fk = torch.where(keep[..., None], kp, centre)
            parts.append(affinity_fields(fk, valid, (h, w), cfg))
    if not parts:
        return kp.new_zeros(b, 0, h, w)
    return torch.cat(parts, dim=1)



# ------------------------------------------------------------------------------------ data
def load_videos(patterns: Sequence[str], max_videos: int = 0) -> list[list[Sample]]:
    """Whole videos (frames sorted by ``frame_id``) from SequenceExample shards / folders / globs."""
    from catpose.data import read_sequences
    from catpose.engine.training_data import expand_paths

    videos = []
    for p in expand_paths(patterns):
        for frames in read_sequences(p):
            if frames:
                videos.append(sorted(frames, key=lambda s: s.frame_id))
    if max_videos and len(videos) > max_videos:
        idx = np.linspace(0, len(videos) - 1, max_videos).round().astype(int)
        videos = [videos[i] for i in idx]
    log.info("%d videos, %d frames from %s", len(videos), sum(map(len, videos)), ", ".join(map(str, patterns)))
    return videos


MAX_PRIORS = 8


def tracking_targets(cur: Sample, prev: Sample, targets: dict, stride: int = 4) -> dict[str, np.ndarray]:
    """``tracking`` (K, 2), ``tracking_mask`` (K,), ``tracking_hp`` (K, 16), ``tracking_hp_mask``
    (K, 16) for the objects of ``targets`` (output px; the current objects are found by their 2D
    box centre, the previous ones by ``object_id``)."""
    K = targets["mask"].shape[0]
    h, w = targets["hm"].shape[-2:]
    out = {
        "tracking": np.zeros((K, 2), np.float32), "tracking_mask": np.zeros(K, np.float32),
        "tracking_hp": np.zeros((K, 16), np.float32), "tracking_hp_mask": np.zeros((K, 16), np.float32),
    }
    prev_by_id = {o.object_id: o for o in prev.objects}
    cur_objs = [o for o in cur.objects if np.all(np.isfinite(o.keypoints_2d))]
    if not cur_objs:
        return out
    cur_c = np.array([(o.keypoints_2d[1:].min(0) + o.keypoints_2d[1:].max(0)) / 2 / stride for o in cur_objs])
    for k in np.flatnonzero(targets["mask"] > 0):
        ind = int(targets["ind"][k])
        c = np.array([ind % w, ind // w], np.float64) + targets["reg"][k]
        j = int(np.argmin(np.linalg.norm(cur_c - c, axis=1)))
        obj = cur_objs[j]
        po = prev_by_id.get(obj.object_id)
        if po is None or not np.all(np.isfinite(po.keypoints_2d)):
            continue
        pc = (po.keypoints_2d[1:].min(0) + po.keypoints_2d[1:].max(0)) / 2 / stride
        out["tracking"][k] = pc - c
        out["tracking_mask"][k] = 1
        if targets["sym"][k] == 0:
            cc, pcn = obj.keypoints_2d[1:] / stride, po.keypoints_2d[1:] / stride
            out["tracking_hp"][k] = (pcn - cc).reshape(-1)
            vis = lambda q: (q[:, 0] >= 0) & (q[:, 0] < w) & (q[:, 1] >= 0) & (q[:, 1] < h)  # noqa: E731
            out["tracking_hp_mask"][k] = np.repeat(vis(cc) & vis(pcn), 2)
    return out


class TrackingDataset(Dataset):
    """(video, frame) → {"image", "prev_image" (3, H, W), "prior_kp" (P, 9, 2), "prior_keep"
    (P, 9), **estimator targets, **tracking targets}; cues are rendered batched in the step.

    ``train=False``: letterbox only, fixed gap ``gap_min``, priors still simulated (seeded by index).
    """

    def __init__(self, videos: Sequence[Sequence[Sample]], cfg: TrackExperimentConfig, train: bool = True) -> None:
        self.videos = videos
        self.cfg = cfg
        self.train = train
        self.augment = Augmenter(cfg.data, tuple(cfg.model.input_size), train=train)
        self.items = [(v, t) for v, frames in enumerate(videos) for t in range(1, len(frames))]
        if not self.items:
            raise ValueError("train-track: no video with at least 2 frames in the data")

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, i: int) -> dict[str, torch.Tensor]:
        v, t = self.items[i]
        frames = self.videos[v]
        tc = self.cfg.track
        if self.train:
            seed = int(torch.randint(0, 2**31 - 1, (1,)).item())
        else:
            seed = i
        rng = np.random.default_rng([seed, i])
        k = int(rng.integers(tc.gap_min, tc.gap_max + 1)) if self.train else tc.gap_min
        prev_raw = frames[max(0, t - k)]
        aug_seed = int(rng.integers(0, 2**31 - 1))
        cur = self.augment(frames[t], np.random.default_rng(aug_seed))
        prev = self.augment(prev_raw, np.random.default_rng(aug_seed))
        targets = build_targets(cur, self.cfg)  # type: ignore[arg-type]  (uses .data/.model)
        targets.update(tracking_targets(cur, prev, targets))
        gt = [o.keypoints_2d for o in prev.objects if np.all(np.isfinite(o.keypoints_2d))]
        pri = simulate_priors(np.array(gt).reshape(-1, 9, 2), self.cfg.priors, rng)
        P = MAX_PRIORS
        kp = np.zeros((P, 9, 2), np.float32)
        keep = np.zeros((P, 9), bool)
        m = min(P, len(pri.keypoints))
        kp[:m], keep[:m] = pri.keypoints[:m], pri.keep[:m]
        out = {key: torch.from_numpy(val) for key, val in targets.items()}
        mean, std = self.cfg.model.mean, self.cfg.model.std
        out["image"] = image_to_tensor(cur.image, mean, std)
        out["prev_image"] = image_to_tensor(prev.image, mean, std)
        out["prior_kp"] = torch.from_numpy(kp)
        out["prior_keep"] = torch.from_numpy(keep)
        return out


def batch_cues(batch: dict, cfg: CueConfig, size: tuple[int, int]) -> torch.Tensor:
    """Render the cue tensor (B, C, H, W) of a collated batch."""
    return render_prior_cues(batch["prior_kp"], batch["prior_keep"], size, cfg, batch.get("prev_image"))


def estimator_priors(estimator: torch.nn.Module, prev_image: torch.Tensor, threshold: float,
                     groups=None, max_priors: int = MAX_PRIORS) -> tuple[torch.Tensor, torch.Tensor]:
    """Priors from the single-frame estimator's detections on ``prev_image (B, 3, H, W)``.

    Returns ``prior_kp (B, max_priors, 9, 2)`` (network-input pixels: output px × 4; the centre
    keypoint = mean of the 8 displacement corners) and ``prior_keep (B, max_priors, 9)``.
    """
    from catpose.config import DecodeConfig
    from catpose.inference.decode import decode

    with torch.no_grad():
        dets = decode(estimator(prev_image), DecodeConfig(hm_threshold=threshold), groups)
    b = prev_image.shape[0]
    kp = torch.zeros(b, max_priors, 9, 2)
    keep = torch.zeros(b, max_priors, 9, dtype=torch.bool)
    for i, d in enumerate(dets):
        n = min(len(d), max_priors)
        if n == 0:
            continue
        corners = torch.as_tensor(np.asarray(d.keypoints_disp[:n]), dtype=torch.float32) * 4.0
        kp[i, :n, 1:] = corners
        kp[i, :n, 0] = corners.mean(dim=1)
        keep[i, :n] = True
    return kp, keep


# ------------------------------------------------------------------------------------ losses
def gaussian_nll(err: torch.Tensor, logvar: torch.Tensor, mask: torch.Tensor, clamp: float = 10.0) -> torch.Tensor:
    """Masked mean of ``½(err²·exp(−v) + v)`` with ``v = clamp(logvar, ±clamp)`` (err detached).

    Minimised, for fixed errors, at ``v = log(err²)`` (the NLL of a zero-mean Gaussian).
    """
    v = logvar.float().clamp(-clamp, clamp)
    e2 = err.detach().float() ** 2
    mask = mask.expand_as(v).float()
    nll = 0.5 * (e2 * torch.exp(-v) + v)
    return (nll * mask).sum() / (mask.sum() + 1e-4)


def heatmap_corner_points(hm_hp: torch.Tensor, hp_offset: torch.Tensor | None, gt: torch.Tensor,
                          window: int) -> torch.Tensor:
    """The heatmap corner nearest each true corner: (B, K, 8, 2) output px.

    For corner j of object k, the cell of highest ``hm_hp[:, j]`` within ``window`` cells of the
    true corner ``gt (B, K, 8, 2)`` (output px), plus ``hp_offset`` there (0 if absent).
    """
    B, C, h, w = hm_hp.shape
    K = gt.shape[1]
    cells = torch.floor(gt).long()
    d = torch.arange(-window, window + 1, device=gt.device)
    dy, dx = torch.meshgrid(d, d, indexing="ij")
    P = dx.numel()
    xs = (cells[..., 0, None] + dx.reshape(-1)).clamp(0, w - 1)  # (B, K, 8, P)
    ys = (cells[..., 1, None] + dy.reshape(-1)).clamp(0, h - 1)
    flat = (ys * w + xs).permute(0, 2, 1, 3).reshape(B, C, K * P)
    vals = hm_hp.flatten(2).gather(2, flat).reshape(B, C, K, P)
    best = vals.argmax(dim=-1, keepdim=True)
    bi = flat.reshape(B, C, K, P).gather(-1, best).squeeze(-1)  # (B, 8, K)
    pts = torch.stack([bi % w, bi // w], dim=-1).float()
    if hp_offset is not None:
        off = hp_offset.flatten(2).gather(2, bi.reshape(B, 1, C * K).expand(B, 2, C * K))
        pts = pts + off.reshape(B, 2, C, K).permute(0, 2, 3, 1)
    return pts.permute(0, 2, 1, 3)


def track_loss(out: dict, t: dict, weights: LossWeights, tc: TrackTrainConfig) -> tuple[torch.Tensor, dict[str, float]]:
    """The estimator's loss plus the tracking and NLL terms (module docstring); (total, terms)."""
    if "hps_v" in t:
        t, _ = select_variants(out, t, weights)
        t = {k: v for k, v in t.items() if not k.endswith("_v")}
    total, terms = centerpose_loss(out, t, weights)
    extra: dict[str, torch.Tensor] = {}
    if "tracking" in out:
        m = t["tracking_mask"].unsqueeze(-1)
        err = (gather_feat(out["tracking"], t["ind"]).float() - t["tracking"]).abs() * m
        extra["tracking"] = tc.tracking * err.sum() / (2 * m.sum() + 1e-4)
    if "tracking_hp" in out:
        m = t["tracking_hp_mask"]
        err = (gather_feat(out["tracking_hp"], t["ind"]).float() - t["tracking_hp"]).abs() * m
        extra["tracking_hp"] = tc.tracking_hp * err.sum() / (m.sum() + 1e-4)
    cmask = t["mask"].unsqueeze(-1)
    if "hps_logvar" in out and "hps" in out:
        err = gather_feat(out["hps"], t["ind"]) - t["hps"]
        lv = gather_feat(out["hps_logvar"], t["ind"])
        extra["nll_hps"] = tc.nll * gaussian_nll(err, lv, t["hps_mask"] * cmask, tc.logvar_clamp)
    if "hm_hp_logvar" in out and "hm_hp" in out:
        B, K = t["ind"].shape
        w = out["hm_hp"].shape[-1]
        ci = torch.stack([t["ind"] % w, t["ind"] // w], dim=-1).float()  # (B, K, 2)
        gt = ci[:, :, None, :] + t["hps"].reshape(B, K, 8, 2)
        with torch.no_grad():
            pts = heatmap_corner_points(out["hm_hp"].float(), out.get("hp_offset"), gt, tc.nll_window)
        err = (pts - gt).reshape(B, K, 16)
        lv = gather_feat(out["hm_hp_logvar"], t["ind"])
        extra["nll_hm_hp"] = tc.nll * gaussian_nll(err, lv, t["hps_mask"] * cmask, tc.logvar_clamp)
    if "scale_logvar" in out and "scale" in out:
        err = gather_feat(out["scale"], t["ind"]) - t["scale"]
        lv = gather_feat(out["scale_logvar"], t["ind"])
        extra["nll_scale"] = tc.nll * gaussian_nll(err, lv, cmask, tc.logvar_clamp)
    for k, v in extra.items():
        total = total + v
        terms[k] = float(v.detach())
    return total, terms


# ------------------------------------------------------------------------------------ training
def build_network(cfg: TrackExperimentConfig) -> CueNet:
    """The cue network of ``cfg``, warm-started from ``tracknet.init_from`` when set."""
    net = CueNet(dataclasses.replace(cfg.model, pretrained=cfg.model.pretrained and not cfg.tracknet.init_from),
                 cfg.tracknet)
    if cfg.tracknet.init_from:
        rep = warm_start(net, cfg.tracknet.init_from)
        log.info("warm start from %s: %d tensors loaded, %d new (cue branch, transformer, tracking heads)",
                 cfg.tracknet.init_from, len(rep.loaded), len(rep.skipped))
    return net


def _is_warm(name: str, net: CueNet) -> bool:
    parts = name.split(".")
    return parts[0] in ("backbone", "neck") or (parts[0] == "heads" and parts[1] in net.estimator_heads)


def make_track_optimizer(cfg: TrackExperimentConfig, net: CueNet) -> torch.optim.Optimizer:
    """AdamW/Adam/SGD with the warm-started parts at ``track.rgb_lr_mult × train.lr``."""
    t = cfg.train
    mult = cfg.track.rgb_lr_mult if cfg.tracknet.init_from else 1.0
    groups: dict[tuple[bool, bool], list] = {}
    for name, p in net.named_parameters():
        if p.requires_grad:
            groups.setdefault((_is_warm(name, net), p.ndim <= 1), []).append(p)
    pg = [{"params": ps, "lr_mult": mult if warm else 1.0, "lr": t.lr * (mult if warm else 1.0),
           "weight_decay": 0.0 if nd else t.weight_decay} for (warm, nd), ps in groups.items()]
    if t.optimizer == "adam":
        return torch.optim.Adam(pg, lr=t.lr)
    if t.optimizer == "adamw":
        return torch.optim.AdamW(pg, lr=t.lr)
    return torch.optim.SGD(pg, lr=t.lr, momentum=0.9, nesterov=True)


def lr_at(cfg: TrackExperimentConfig, step: int, train_time_s: float) -> float:
    """Learning-rate factor: linear warmup × cosine over ``max_steps`` or the time budget (else constant)."""
    t = cfg.train
    f = min(1.0, (step + 1) / t.warmup_steps) if t.warmup_steps > 0 else 1.0
    if t.schedule == "cosine":
        if t.max_steps > 0:
            p = step / t.max_steps
        elif t.time_budget_min > 0:
            p = train_time_s / (60.0 * t.time_budget_min)
        else:
            p = 0.0
        p = min(max(p, 0.0), 1.0)
        f *= 0.01 + 0.99 * 0.5 * (1.0 + math.cos(math.pi * p))
    return f


def _batch_to(batch: dict, device: torch.device) -> dict:
    return {k: v.to(device, non_blocking=True) for k, v in batch.items()}


@dataclass
class TrackTrainResult:
    run_dir: Path
    steps: int
    train_time_s: float
    last_loss: float
    val_loss: float | None


def _save(path: Path, net: CueNet, cfg: TrackExperimentConfig, **state) -> Path:
    from catpose.models.checkpoint import save_checkpoint

    return save_checkpoint(path, net, cfg, kind=CUE_CHECKPOINT_KIND, **state)  # type: ignore[arg-type]


def validation_loss(net: CueNet, cfg: TrackExperimentConfig, dataset: TrackingDataset, device,
                    max_items: int = 64) -> float:
    """Mean :func:`track_loss` over up to ``max_items`` fixed validation items (eval mode)."""
    net.eval()
    idx = np.linspace(0, len(dataset) - 1, min(max_items, len(dataset))).round().astype(int)
    size = (cfg.model.input_size[1], cfg.model.input_size[0])
    losses = []
    with torch.no_grad():
        for start in range(0, len(idx), cfg.train.batch_size):
            items = [dataset[int(i)] for i in idx[start:start + cfg.train.batch_size]]
            batch = _batch_to(torch.utils.data.default_collate(items), device)
            out = net(batch["image"], batch_cues(batch, cfg.tracknet.cues, size))
            loss, _ = track_loss(out, batch, cfg.train.loss_weights, cfg.track)
            losses.append(float(loss) * len(items))
    net.train()
    return sum(losses) / max(len(idx), 1)


@dataclass
class _LoopState:
    net: CueNet
    opt: torch.optim.Optimizer
    step: int = 0
    epoch: int = 0
    train_time_s: float = 0.0
    loss: float = float("nan")
    stop: bool = False
    estimator: torch.nn.Module | None = None
    groups: tuple[int, ...] | None = None

    def saved(self) -> dict:
        return {"step": self.step, "epoch": self.epoch, "train_time_s": self.train_time_s, "loss": self.loss}


def _done(s: _LoopState, t: TrainConfig) -> bool:
    return bool(s.stop or (t.max_steps and s.step >= t.max_steps)
                or (t.time_budget_min > 0 and s.train_time_s >= 60 * t.time_budget_min) or s.epoch >= t.epochs)


def _step(s: _LoopState, cfg: TrackExperimentConfig, batch: dict, device, size) -> dict[str, float]:
    t = cfg.train
    t0 = time.monotonic()
    batch = _batch_to(batch, device)
    f = lr_at(cfg, s.step, s.train_time_s)
    for g in s.opt.param_groups:
        g["lr"] = t.lr * g.get("lr_mult", 1.0) * f
    if s.estimator is not None:
        use = torch.rand(batch["image"].shape[0]) < cfg.track.estimator_share
        if use.any():
            kp, keep = estimator_priors(s.estimator, batch["prev_image"][use.to(device)],
                                        cfg.track.estimator_threshold, s.groups, batch["prior_kp"].shape[1])
            batch["prior_kp"][use.to(device)] = kp.to(device)
            batch["prior_keep"][use.to(device)] = keep.to(device)
    out = s.net(batch["image"], batch_cues(batch, cfg.tracknet.cues, size))
    loss, terms = track_loss(out, batch, t.loss_weights, cfg.track)
    if not torch.isfinite(loss):
        raise FloatingPointError(f"train-track: non-finite loss at step {s.step}: {terms}")
    s.opt.zero_grad(set_to_none=True)
    loss.backward()
    if t.grad_clip > 0:
        torch.nn.utils.clip_grad_norm_(s.net.parameters(), t.grad_clip)
    s.opt.step()
    s.step += 1
    s.train_time_s += time.monotonic() - t0
    lv = float(loss.detach())
    s.loss = lv if math.isnan(s.loss) else 0.9 * s.loss + 0.1 * lv
    return {"step": s.step, "epoch": s.epoch, "train_time_min": s.train_time_s / 60, "lr": t.lr * f,
            "loss": lv, **terms}


def _setup(cfg: TrackExperimentConfig, resume: bool, device) -> tuple[_LoopState, TrackingDataset, TrackingDataset | None]:
    run_dir = cfg.run_dir
    run_dir.mkdir(parents=True, exist_ok=True)
    if not resume and (run_dir / LAST).exists():
        raise ValueError(f"{run_dir / LAST} exists: pass --resume to continue it, or choose another name=")
    if resume and not (run_dir / LAST).exists():
        raise FileNotFoundError(f"--resume: no checkpoint {run_dir / LAST}")
    if not cfg.data.train:
        raise ValueError("train-track: data.train is empty (SequenceExample shards or folders expected)")
    from catpose.config import save_config

    save_config(cfg, run_dir / "config.yaml")  # type: ignore[arg-type]
    dataset = TrackingDataset(load_videos(cfg.data.train), cfg, train=True)
    if len(dataset) < cfg.train.batch_size:
        raise ValueError(f"train-track: only {len(dataset)} training items for batch size {cfg.train.batch_size}")
    val_ds = TrackingDataset(load_videos(cfg.data.val, cfg.track.val_videos), cfg, train=False) if cfg.data.val else None
    net = build_network(cfg).to(device)
    state = _LoopState(net, make_track_optimizer(cfg, net))
    if cfg.track.estimator_share > 0:
        if not cfg.tracknet.init_from:
            raise ValueError("track.estimator_share > 0 needs tracknet.init_from (the single-frame estimator)")
        from catpose.inference.model_info import ModelInfo
        from catpose.models.checkpoint import load_checkpoint

        est, est_cfg, _ = load_checkpoint(cfg.tracknet.init_from)
        state.estimator = est.eval().to(device)
        state.groups = ModelInfo.from_config(est_cfg).channel_groups
    if resume:
        from catpose.engine.training_state import load_training_state

        def rebuild():  # the run's network and optimiser, for a training state of an older layout
            old = build_network(cfg)
            return old, make_track_optimizer(cfg, old)

        st = load_training_state(run_dir / LAST, net, state.opt, None, map_location=device, rebuild=rebuild)
        state.step, state.epoch = int(st.get("step", 0)), int(st.get("epoch", 0))
        state.train_time_s = float(st.get("train_time_s", 0.0))
        log.info("resumed %s at step %d (%.1f min)", run_dir / LAST, state.step, state.train_time_s / 60)
    return state, dataset, val_ds


def _progress_bar(cfg: TrackExperimentConfig, initial_min: float, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    total = cfg.train.time_budget_min if cfg.train.time_budget_min > 0 else None
    fmt = "{l_bar}{bar}| {n:.1f}/{total:.0f} min [{elapsed}{postfix}]" if total else None
    return tqdm(total=total, initial=initial_min, unit="min", desc="train-track", mininterval=5.0, bar_format=fmt)


def train_track(cfg: TrackExperimentConfig, resume: bool = False, progress: bool = True) -> TrackTrainResult:
    """Train the cue network of ``cfg`` (see the module docstring); returns the run's summary.

    Stops at ``train.max_steps`` (0 = unlimited), ``train.time_budget_min`` (training time) or
    ``train.epochs``, whichever first; SIGTERM stops after the current step with a checkpoint.
    """
    from catpose.engine.logs import CsvLog

    t = cfg.train
    if t.num_threads:
        torch.set_num_threads(t.num_threads)
    torch.manual_seed(t.seed)
    device = torch.device("cuda" if torch.cuda.is_available() else "cpu")
    run_dir = cfg.run_dir
    s, dataset, val_ds = _setup(cfg, resume, device)
    loader = DataLoader(dataset, batch_size=t.batch_size, shuffle=True, num_workers=cfg.data.workers,
                        drop_last=True, persistent_workers=cfg.data.workers > 0,
                        worker_init_fn=worker_ignores_sigterm if cfg.data.workers > 0 else None)
    size = (cfg.model.input_size[1], cfg.model.input_size[0])
    csv_log = CsvLog(run_dir / "train_log.csv")

    def on_signal(signum, frame):
        s.stop = True

    old = signal.signal(signal.SIGTERM, on_signal) if _main_thread() else None
    bar = _progress_bar(cfg, s.train_time_s / 60, progress)
    last_ckpt = time.monotonic()
    s.net.train()
    try:
        while not _done(s, t):
            for batch in loader:
                row = _step(s, cfg, batch, device, size)
                if s.step % max(t.log_every, 1) == 0:
                    csv_log.write(row)
                if bar is not None:
                    bar.n = s.train_time_s / 60 if bar.total else s.step
                    bar.set_postfix(step=s.step, loss=f"{s.loss:.3f}", refresh=False)
                    bar.update(0)
                if time.monotonic() - last_ckpt > 60 * t.checkpoint_every_min:
                    _save(run_dir / LAST, s.net, cfg, optimizer=s.opt.state_dict(), **s.saved())
                    last_ckpt = time.monotonic()
                if _done(s, t):
                    break
            else:
                s.epoch += 1
    finally:
        if bar is not None:
            bar.close()
        if old is not None:
            signal.signal(signal.SIGTERM, old)
    _save(run_dir / LAST, s.net, cfg, optimizer=s.opt.state_dict(), **s.saved())
    val = validation_loss(s.net, cfg, val_ds, device) if val_ds is not None else None
    _save(run_dir / FINAL, s.net, cfg, val_loss=val, **s.saved())
    log.info("train-track: %d steps in %.1f min; loss %.4f; val loss %s → %s", s.step, s.train_time_s / 60,
             s.loss, "n/a" if val is None else f"{val:.4f}", run_dir / FINAL)
    return TrackTrainResult(run_dir, s.step, s.train_time_s, s.loss, val)


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()
