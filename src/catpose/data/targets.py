"""CenterPose training targets for one (already letterboxed / augmented) sample.

The target arrays match the head table (:data:`catpose.heads.HEADS`): one array per head, of the
head's channels, plus the masks and indices the losses gather with.

Coordinates are output-map pixels (network input pixels / ``model.output_stride``), continuous (pixel-corner model:
the integer cell ``(x, y)`` covers ``[x, x+1) × [y, y+1)``). Per object (at most K =
``data.max_objects``, objects of categories outside ``model.categories`` are ignored):

- centre ``c`` = centre of the 2D box of the 8 projected corners (clamped into the map when it
  lies outside but more than 4 corners are visible; otherwise such an object is dropped);
  integer centre ``ci = floor(c)``;
- ``reg = c − ci``; ``wh`` = box (w, h); ``hps = corner − ci`` (16 = [dx1, dy1, ..., dx8, dy8]);
  ``hp_offset = corner − floor(corner)`` (float corners: never truncated); ``scale`` = dims/sy;
- a corner is supervised (``hps_mask``, ``hp_mask``) only if it lies inside the map;
- Gaussians of radius ``gaussian_radius((h, w), 0.7)`` (σ = (2r+1)/6, element-wise max) at
  ``ci`` in ``hm[cat]`` and at ``floor(corner)`` in ``hm_hp[j]``.

Returned arrays (float32 unless noted; h, w = output map size, C = categories, K objects)::

    hm (C, h, w)        hm_hp (8, h, w)
    ind (K,) int64 = ci_y * w + ci_x        mask (K,)      cat (K,) int64
    reg (K, 2)          wh (K, 2)            scale (K, 3)
    hps (K, 16)         hps_mask (K, 16)
    hp_ind (K, 8) int64 hp_offset (K, 8, 2)  hp_mask (K, 8)
    sym (K,)            1 where the object has rotated variants

Symmetric objects (:func:`num_variants` V > 1): the corner-dependent targets are also given
for V ground truths rotated about the object's own y axis by ``2π v / n`` (n = 12 for bottle /
cup — ``data.symmetry_variants`` —, 4 for chairs with ``data.chair_symmetry``, 2 for books and
cereal boxes with ``data.box_symmetry``; variant ``v``
uses angle ``2π (v mod n) / n``), with the variant as a new **leading** axis, the same ``v``
applied to every symmetric object of the image (non-symmetric objects repeat variant 0). With
``data.independent_variants`` V is the product of the active groups' folds and each group turns
by its own digit of ``v`` (:func:`variant_turn`), so objects of different groups in one image
are not tied to one turn; with ``data.box_objects`` N > 1 the box group's digit has one bit per
box object (2^N variants on its axis), so two books of one image are not tied either::

    hps_v (V, K, 16)  hps_mask_v (V, K, 16)  hp_ind_v (V, K, 8) int64
    hp_offset_v (V, K, 8, 2)  hp_mask_v (V, K, 8)  hm_hp_v (V, 8, h, w) float16 (exact peaks 1)

Variant 0 is the annotation itself (equal to the unsuffixed arrays). The centre, ``wh``,
``reg``, ``hm`` and ``scale`` are those of variant 0. The ``*_v`` keys exist only when V > 1.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from catpose.config import ExperimentConfig
from catpose.geometry.box import Box
from catpose.geometry.se3 import rotation_y
from catpose.heads import HEADS, NUM_CORNERS
from catpose.structures import SYMMETRIC_CATEGORIES, ObjectAnnotation, Sample, annotation_class

#: Box-shaped categories made 2-fold symmetric about y by ``data.box_symmetry``.
BOX_CATEGORIES = ("book", "cereal_box")


def gaussian_radius(size: tuple[float, float], min_overlap: float = 0.7) -> float:
    """CenterNet's radius: the smallest of three quadratic roots for boxes of (h, w) ``size``
    whose corners shifted by r still overlap the true box with IoU ≥ ``min_overlap``."""
    h, w = float(size[0]), float(size[1])
    b1 = h + w
    c1 = w * h * (1 - min_overlap) / (1 + min_overlap)
    r1 = (b1 + math.sqrt(max(b1 * b1 - 4 * c1, 0.0))) / 2
    a2, b2, c2 = 4.0, 2 * (h + w), (1 - min_overlap) * w * h
    r2 = (b2 + math.sqrt(max(b2 * b2 - 4 * a2 * c2, 0.0))) / 2
    a3, b3, c3 = 4 * min_overlap, -2 * min_overlap * (h + w), (min_overlap - 1) * w * h
    r3 = (b3 + math.sqrt(max(b3 * b3 - 4 * a3 * c3, 0.0))) / 2
    return min(r1, r2, r3)


@functools.lru_cache(maxsize=256)
def gaussian_kernel(radius: int) -> np.ndarray:
    """(2r+1, 2r+1) float64 Gaussian, σ = (2r+1)/6, peak 1 at the centre, values below machine
    epsilon × peak set to 0. Cached per radius and read-only (training draws hundreds per frame)."""
    r = int(radius)
    sigma = (2 * r + 1) / 6.0
    ys, xs = np.ogrid[-r : r + 1, -r : r + 1]
    g = np.exp(-(xs * xs + ys * ys) / (2 * sigma * sigma))
    g[g < np.finfo(g.dtype).eps * g.max()] = 0
    g.setflags(write=False)
    return g


def draw_gaussian(heatmap: np.ndarray, center: tuple[int, int], radius: int) -> None:
    """Element-wise max of ``heatmap`` (h, w) with a Gaussian of diameter 2r+1, σ = (2r+1)/6,
    peak 1 at the integer ``center`` (x, y) (:func:`gaussian_kernel`). In place."""
    r = int(radius)
    g = gaussian_kernel(r)
    x, y = int(center[0]), int(center[1])
    h, w = heatmap.shape
    left, right = min(x, r), min(w - x, r + 1)
    top, bottom = min(y, r), min(h - y, r + 1)
    if right <= 0 or bottom <= 0 or left < 0 or top < 0:
        return
    patch = heatmap[y - top : y + bottom, x - left : x + right]
    np.maximum(patch, g[r - top : r + bottom, r - left : r + right], out=patch)


def _object_group(obj: ObjectAnnotation, cfg: ExperimentConfig) -> str | None:
    """The symmetry group of ``obj`` used for training ("round", "chair", "box"; None = none)."""
    if obj.mug:
        return None
    if obj.symmetric or obj.category in SYMMETRIC_CATEGORIES:
        return "round"
    if obj.category == "chair" and cfg.data.chair_symmetry:
        return "chair"
    if obj.category in BOX_CATEGORIES and cfg.data.box_symmetry:
        return "box"
    return None


def symmetry_groups(cfg: ExperimentConfig) -> dict[str, int]:
    """The active symmetry groups of the experiment, in variant-axis order: name → n-fold.

    "round" (bottles, cups: ``data.symmetry_variants``), "chair" (4, ``data.chair_symmetry``),
    "box" (books, cereal boxes: 2, ``data.box_symmetry``; 2^N with ``data.box_objects`` N: one
    bit per box object); a group is active when the option is on, n > 1 and one of its
    categories is trained.
    """
    cats = cfg.model.categories
    groups: dict[str, int] = {}
    if cfg.data.symmetry_variants > 1 and any(c in SYMMETRIC_CATEGORIES for c in cats):
        groups["round"] = cfg.data.symmetry_variants
    if cfg.data.chair_symmetry and "chair" in cats:
        groups["chair"] = 4
    if cfg.data.box_symmetry and any(c in BOX_CATEGORIES for c in cats):
        groups["box"] = 2 ** int(cfg.data.box_objects)
    return groups


def num_variants(cfg: ExperimentConfig) -> int:
    """V, the number of ground-truth variants per image for this experiment: the largest fold
    of the active groups (coupled layout) or their product (``data.independent_variants``)."""
    folds = list(symmetry_groups(cfg).values())
    if not folds:
        return 1
    return math.prod(folds) if cfg.data.independent_variants else max(folds)


def variant_turn(obj: ObjectAnnotation, v: int, cfg: ExperimentConfig, rank: int = 0) -> float:
    """The angle (rad, about the object's own y) of ``obj`` in variant ``v`` of its image.

    Coupled layout: ``2π (v mod n) / n`` for every symmetric object (so a cup and a cereal box
    of one image share the index). Independent layout (``data.independent_variants``): ``v`` is
    a mixed-radix number with one digit per active group (:func:`symmetry_groups` order, first
    group fastest), and the object turns by its own group's digit — every combination of turns
    of the image's objects of different groups is one of the V variants. With
    ``data.box_objects`` N > 1 the box group's digit has N bits and the box object of ``rank``
    r (0-based, among the image's box-group objects) turns by 180° times bit min(r, N − 1).
    """
    return _turn(_object_group(obj, cfg), v, symmetry_groups(cfg), cfg.data.independent_variants, rank)


def _turn(group: str | None, v: int, groups: dict[str, int], independent: bool, rank: int = 0) -> float:
    """:func:`variant_turn` from the object's group, the experiment's active groups and the
    object's rank among its image's box-group objects."""
    if group not in groups:
        return 0.0
    n = groups[group]
    stride = 1
    if independent:
        for name, fold in groups.items():
            if name == group:
                break
            stride *= fold
    digit = (v // stride) % n
    if group == "box":  # n = 2^N (data.box_objects N): bit min(rank, N - 1) turns the object by 180°
        return math.pi * ((digit >> min(rank, n.bit_length() - 2)) & 1)
    return 2 * math.pi * digit / n


def _corners_px(obj: ObjectAnnotation, sample: Sample, angle: float, stride: int) -> np.ndarray | None:
    """(8, 2) corners in output px for the object rotated by ``angle`` about its y axis."""
    if angle == 0.0:
        kp = obj.keypoints_2d[1:]
    else:
        box = Box(obj.rotation_cv @ rotation_y(angle), obj.translation_cv, obj.scale)
        pts = box.keypoints[1:]
        if np.any(pts[:, 2] <= 1e-6):
            return None
        kp = sample.camera.project(pts)
    return np.asarray(kp, dtype=np.float64) / stride


def to_half_keep_peaks(a: np.ndarray) -> np.ndarray:
    """float32 → float16 where only the exact peaks are 1 (the focal loss's positives)."""
    h = a.astype(np.float16)
    h[(a < 1) & (h == 1)] = np.float16(1 - 2**-11)
    return h


def _corner_variants(vt: dict[str, np.ndarray], k: int, obj: ObjectAnnotation, sample: Sample,
                     corners: np.ndarray, ci: np.ndarray, radius: int, group: str | None,
                     groups: dict[str, int], cfg: ExperimentConfig,
                     common: np.ndarray | None, rank: int = 0) -> np.ndarray | None:
    """Fill object ``k``'s corner targets of every variant in ``vt`` (the ``*_v`` arrays) and draw
    its corner Gaussians; returns ``common``, the (8, h, w) map of the Gaussians all V variants
    share (created on first use), which :func:`build_targets` merges into each variant."""
    V, h, w = vt["hm_hp_v"].shape[0], vt["hm_hp_v"].shape[2], vt["hm_hp_v"].shape[3]
    stride = cfg.model.output_stride
    # Variants with the same turn share every corner target; an object whose turn is the same
    # in all V variants (non-symmetric) draws its corner Gaussians once, into ``common``.
    by_angle: dict[float, list[int]] = {}
    for v in range(V):
        by_angle.setdefault(_turn(group, v, groups, cfg.data.independent_variants, rank), []).append(v)
    for angle, vs in by_angle.items():
        kp = corners
        if angle != 0.0:
            turned = _corners_px(obj, sample, angle, stride)
            kp = corners if turned is None else turned
        vis = (kp[:, 0] >= 0) & (kp[:, 0] < w) & (kp[:, 1] >= 0) & (kp[:, 1] < h)
        fl = np.floor(kp)
        off = kp - fl
        off[~vis] = 0
        vt["hps_v"][vs, k] = (kp - ci).reshape(-1)
        vt["hps_mask_v"][vs, k] = np.repeat(vis, 2)
        vt["hp_offset_v"][vs, k] = off
        if len(vs) == V:
            if common is None:
                common = np.zeros(vt["hm_hp_v"].shape[1:], np.float32)
            maps = [common]
        else:
            maps = [vt["hm_hp_v"][v] for v in vs]
        for j in np.flatnonzero(vis):
            x, y = int(fl[j, 0]), int(fl[j, 1])
            vt["hp_ind_v"][vs, k, j] = y * w + x
            vt["hp_mask_v"][vs, k, j] = 1
            for m in maps:
                draw_gaussian(m[j], (x, y), radius)
    return common


def build_targets(sample: Sample, cfg: ExperimentConfig) -> dict[str, np.ndarray]:
    """Targets for ``sample`` whose image is the network input (see module docstring)."""
    W, H = cfg.model.input_size
    if sample.camera.size != (W, H):
        raise ValueError(
            f"build_targets: sample image is {sample.camera.size}, expected the network input "
            f"size {(W, H)} (apply the Augmenter first)"
        )
    stride = cfg.model.output_stride
    w, h = cfg.model.output_size
    cats = list(cfg.model.categories)
    K = cfg.data.max_objects
    V = num_variants(cfg)
    groups = symmetry_groups(cfg)
    t = {
        "hm": np.zeros((len(cats), h, w), np.float32),
        "ind": np.zeros(K, np.int64),
        "mask": np.zeros(K, np.float32),
        "cat": np.zeros(K, np.int64),
        "reg": np.zeros((K, HEADS["reg"].channels), np.float32),
        "wh": np.zeros((K, HEADS["wh"].channels), np.float32),
        "scale": np.zeros((K, HEADS["scale"].channels), np.float32),
        "sym": np.zeros(K, np.float32),
    }
    n, d_hps, d_off = NUM_CORNERS, HEADS["hps"].channels, HEADS["hp_offset"].channels
    vt = {
        "hm_hp_v": np.zeros((V, HEADS["hm_hp"].channels, h, w), np.float32),
        "hps_v": np.zeros((V, K, d_hps), np.float32),
        "hps_mask_v": np.zeros((V, K, d_hps), np.float32),
        "hp_ind_v": np.zeros((V, K, n), np.int64),
        "hp_offset_v": np.zeros((V, K, n, d_off), np.float32),
        "hp_mask_v": np.zeros((V, K, n), np.float32),
    }
    common: np.ndarray | None = None  # (8, h, w) corner Gaussians that every variant has
    k = 0
    boxes = 0  # box-group objects given targets so far: the next one's rank (data.box_objects)
    for obj in sample.objects:
        if k >= K:
            break
        cls = annotation_class(obj.category, obj.mug, cats)
        if cls is None or np.any(obj.keypoints_3d_cv[1:, 2] <= 1e-6):
            continue
        corners = obj.keypoints_2d[1:] / stride
        if not np.all(np.isfinite(corners)):
            continue
        inside = (corners[:, 0] >= 0) & (corners[:, 0] < w) & (corners[:, 1] >= 0) & (corners[:, 1] < h)
        lo, hi = corners.min(axis=0), corners.max(axis=0)
        c = (lo + hi) / 2
        if not (0 <= c[0] < w and 0 <= c[1] < h):
            if inside.sum() <= 4:
                continue
            c = np.clip(c, 0, [w - 1e-3, h - 1e-3])
        bw, bh = hi - lo
        if bw <= 0 or bh <= 0:
            continue
        radius = max(0, int(gaussian_radius((math.ceil(bh), math.ceil(bw)))))
        ci = np.floor(c).astype(np.int64)
        draw_gaussian(t["hm"][cats.index(cls)], (ci[0], ci[1]), radius)
        t["ind"][k] = ci[1] * w + ci[0]
        t["mask"][k] = 1
        t["cat"][k] = cats.index(cls)
        t["reg"][k] = c - ci
        t["wh"][k] = (bw, bh)
        t["scale"][k] = obj.scale / obj.scale[1]
        group = _object_group(obj, cfg)
        t["sym"][k] = float(V > 1 and group in groups)
        common = _corner_variants(vt, k, obj, sample, corners, ci, radius, group, groups, cfg, common, boxes)
        boxes += group == "box"
        k += 1
    if common is not None:
        np.maximum(vt["hm_hp_v"], common[None], out=vt["hm_hp_v"])
    for key, arr in vt.items():
        t[key[:-2]] = arr[0]
    if V > 1:
        t.update(vt)
        t["hm_hp_v"] = to_half_keep_peaks(vt["hm_hp_v"])
    return t
