"""Error budget: which part of the predicted box costs the AP (oracle substitution).

Every prediction matched to a ground-truth instance (the evaluator's own rule: nearest
projected corners, :func:`~catpose.evaluation.matching.match_predictions`) is first given its
metric scale exactly as the evaluator would (:func:`~catpose.evaluation.evaluator.rescale_factor`),
then one or more parts of its 3D box are replaced by the ground truth's, and the file is scored
again by the same evaluator. The 2D keypoints are left alone, so matching, 2D error and the
ranking by score do not change; only the 3D metrics do. Unmatched predictions are kept as they
are (they stay false positives).

Parts (box ``R · (s ⊙ unit) + t`` fitted as Objectron does, :func:`~catpose.geometry.box.fit_box_parameters`;
applied in this order):

- ``rotation``: ``R`` ← the ground truth's.
- ``shape``: the proportions of ``s`` ← the ground truth's, at the prediction's volume
  (``s ← s_gt · (Π s / Π s_gt)^(1/3)``): what a perfect relative-dimensions head would give.
- ``size``: the volume ← the ground truth's, proportions kept, about the box's own centre.
- ``center``: ``t`` ← the ground truth's (size kept).
- ``depth``: the whole box scaled about the camera centre so its centre is as far away as the
  ground truth's (the image of the box does not change): a perfect metric-scale cue, the one
  thing a monocular pose cannot know.

An oracle is a ``+``-joined set of parts (``rotation+shape``); ``all`` = rotation + shape + size
+ center, which is the ground-truth box itself (3D IoU 1 for every matched prediction).

Example:
    >>> rows = error_budget(gt_frames, pred_frames, ["rotation", "shape", "depth"])
    >>> print(format_budget(rows))
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import replace

import numpy as np

from catpose.evaluation.evaluator import (
    ObjectronEvaluator,
    Rescale,
    _normalised,
    evaluate_records,
    rescale_factor,
)
from catpose.evaluation.formats import FrameRecord, ObjectRecord
from catpose.evaluation.matching import VISIBILITY_THRESHOLD, match_predictions
from catpose.evaluation.results import EvalResult, category_order
from catpose.geometry.box import Box

#: The parts an oracle can replace, in the order they are applied.
ORACLE_PARTS: tuple[str, ...] = ("rotation", "shape", "size", "center", "depth")

#: The oracles ``catpose eval --budget`` scores by default.
DEFAULT_ORACLES: tuple[str, ...] = (
    "rotation",
    "shape",
    "size",
    "center",
    "depth",
    "rotation+shape",
    "rotation+shape+depth",
    "all",
)


def parse_oracle(name: str) -> tuple[str, ...]:
    """The parts of an oracle name (``"rotation+shape"``; ``"all"``), in application order.

    Raises:
        ValueError: an unknown part (the message lists the known ones).
    """
    text = name.strip()
    if text == "all":
        return ("rotation", "shape", "size", "center")
    parts = [p.strip() for p in text.split("+") if p.strip()]
    unknown = [p for p in parts if p not in ORACLE_PARTS]
    if not parts or unknown:
        raise ValueError(
            f"oracle {name!r}: expected parts from {list(ORACLE_PARTS)} joined by '+', or 'all'"
            + (f"; unknown: {unknown}" if unknown else "")
        )
    return tuple(p for p in ORACLE_PARTS if p in parts)


def substitute(pred_3d: np.ndarray, gt_3d: np.ndarray, parts: Iterable[str]) -> np.ndarray:
    """A (9, 3) predicted box with ``parts`` taken from the ground-truth box (both metric, same frame).

    Args:
        pred_3d: (9, 3) predicted keypoints (metric: already rescaled).
        gt_3d: (9, 3) ground-truth keypoints.
        parts: names from :data:`ORACLE_PARTS` (applied in that order whatever the given order).

    Returns:
        (9, 3) keypoints of the substituted box.

    Example:
        >>> g = Box(np.eye(3), np.array([0.0, 0.0, -2.0]), np.array([0.2, 0.3, 0.1])).keypoints
        >>> p = Box(np.eye(3), np.array([0.1, 0.0, -2.5]), np.array([0.3, 0.3, 0.3])).keypoints
        >>> bool(np.allclose(substitute(p, g, ["rotation", "shape", "size", "center"]), g))
        True
    """
    wanted = set(parts)
    p, g = Box.from_keypoints(pred_3d), Box.from_keypoints(gt_3d)
    R, t, s = p.rotation, p.translation, p.scale
    if "rotation" in wanted:
        R = g.rotation
    if "shape" in wanted:
        s = g.scale * np.cbrt(np.prod(s) / np.prod(g.scale))
    if "size" in wanted:
        s = s * np.cbrt(np.prod(g.scale) / np.prod(s))
    if "center" in wanted:
        t = g.translation
    if "depth" in wanted:
        k = np.linalg.norm(g.translation) / max(float(np.linalg.norm(t)), 1e-12)
        t, s = t * k, s * k
    return Box(R, t, s).keypoints


def oracle_frames(
    gt: Sequence[FrameRecord],
    pred: Sequence[FrameRecord],
    parts: Iterable[str],
    rescale: Rescale = "auto",
    visibility_threshold: float = VISIBILITY_THRESHOLD,
) -> list[FrameRecord]:
    """``pred`` with every matched prediction's box substituted (:func:`substitute`).

    Substituted predictions are metric (``scale_source="ground_truth"``), so the evaluator
    does not rescale them again; the others are returned unchanged.
    """
    parts = tuple(parts)
    by_key = {g.key: g for g in gt}
    out = []
    for frame in pred:
        g = by_key.get(frame.key)
        if g is None or g.camera is None or not frame.objects:
            out.append(frame)
            continue
        objects = list(frame.objects)
        for k, gtobj in matched_objects(g, frame, visibility_threshold):
            objects[k] = _substituted(objects[k], gtobj, g, parts, rescale)
        out.append(replace(frame, objects=tuple(objects)))
    return out


def matched_objects(
    gt: FrameRecord, pred: FrameRecord, visibility_threshold: float = VISIBILITY_THRESHOLD
) -> list[tuple[int, ObjectRecord]]:
    """(index into ``pred.objects``, ground-truth object) of every matched prediction of one frame.

    The evaluator's rule per category (:func:`~catpose.evaluation.matching.match_predictions`:
    nearest projected corners, no one-to-one constraint). ``gt`` must have a camera.
    """
    out = []
    for cat in sorted({o.category for o in pred.objects}):
        gts = [o for o in gt.objects if o.category == cat]
        ks = [k for k, o in enumerate(pred.objects) if o.category == cat]
        if not gts:
            continue
        g2 = np.stack([_normalised(o.keypoints_2d, gt.camera) for o in gts])
        p2 = np.stack([_normalised(pred.objects[k].keypoints_2d, gt.camera) for k in ks])
        vis = np.array([o.visibility for o in gts])
        for k, m in zip(ks, match_predictions(p2, g2, vis, visibility_threshold), strict=True):
            if m >= 0:
                out.append((k, gts[m]))
    return out


def _substituted(
    p: ObjectRecord, gtobj: ObjectRecord, gt: FrameRecord, parts: tuple[str, ...], rescale: Rescale
) -> ObjectRecord:
    metric = p.keypoints_3d * rescale_factor(p, gtobj, gt, rescale)
    box = substitute(metric, gtobj.keypoints_3d, parts)
    return replace(p, keypoints_3d=box, scale=None, scale_source="ground_truth")


def error_budget(
    gt: Sequence[FrameRecord],
    pred: Sequence[FrameRecord],
    oracles: Iterable[str] = DEFAULT_ORACLES,
    evaluator: ObjectronEvaluator | None = None,
    as_predicted: EvalResult | None = None,
) -> list[tuple[str, EvalResult]]:
    """Score ``pred`` as it is and under each oracle; [("as predicted", result), (oracle, result), ...].

    Args:
        gt, pred: ground-truth and prediction frames.
        oracles: oracle names (:func:`parse_oracle`), validated before any scoring.
        evaluator: the evaluator (its settings: rescale, symmetric categories, angles) used for
            every row; default :class:`ObjectronEvaluator()`.
        as_predicted: ``pred`` already scored by that evaluator (not scored again), or None.
    """
    ev = evaluator or ObjectronEvaluator()
    named = [(name, parse_oracle(name)) for name in oracles]
    gt, pred = list(gt), list(pred)
    rows = [("as predicted", as_predicted or evaluate_records(gt, pred, ev))]
    for name, parts in named:
        frames = oracle_frames(gt, pred, parts, ev.settings.rescale, ev.settings.visibility_threshold)
        rows.append((name, evaluate_records(gt, frames, ev)))
    return rows


def format_budget(
    rows: Sequence[tuple[str, EvalResult]], metric: str = "iou3d", variant: str = "ranked"
) -> str:
    """Markdown table: one row per oracle, AP (the headline threshold of ``metric``) per category."""
    cats = category_order({c.category for _, r in rows for c in r.categories})
    head = f"| oracle (AP @ {metric} headline, {variant}) | " + " | ".join(cats) + " | Mean | mean value, matched |"
    lines = [head, "|---|" + "---:|" * (len(cats) + 2)]
    for name, r in rows:
        ap = r.ap(metric, variant)
        cells = [f"{ap[c]:.4f}" if c in ap else "–" for c in cats]
        cells += [f"{ap['mean']:.4f}", f"{r.mean(metric)['mean']:.4f}"]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
