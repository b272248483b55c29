"""Typed evaluation results: per-prediction errors, per-category curves, and their aggregation.

:func:`aggregate` turns per-frame errors (what :class:`~catpose.evaluation.ObjectronEvaluator`
computes, and what ``per_frame.jsonl`` stores) into an :class:`EvalResult`, so a run can be
re-scored from its per-frame file without recomputing any IoU.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from catpose.evaluation.ap import official_ap, ranked_ap
from catpose.structures import CATEGORIES, SYMMETRIC_CATEGORIES

Variant = Literal["ranked", "official"]
VARIANTS: tuple[Variant, ...] = ("ranked", "official")

#: Metric names, in report order.
METRICS = ("iou3d", "error_2d", "azimuth", "elevation", "add", "adds")


@dataclass(frozen=True)
class MetricSpec:
    """How one metric is thresholded.

    Attributes:
        name: metric key (``"iou3d"``).
        label: human label with units.
        thresholds: (T,) thresholds.
        higher_is_better: hit if ``value >= thr`` (True) or ``value <= thr`` (False).
        headline_index: index of the quoted threshold (AP@0.5 IoU = 10).
    """

    name: str
    label: str
    thresholds: np.ndarray
    higher_is_better: bool
    headline_index: int = 10

    @property
    def headline_threshold(self) -> float:
        return float(self.thresholds[self.headline_index])


def default_metric_specs() -> dict[str, MetricSpec]:
    """The project's thresholds (21 each; the quoted point is index 10).

    - 3D IoU: linspace(0, 1, 21) (official); AP@0.5 = index 10.
    - 2D error (normalised image coordinates): linspace(0, 0.1, 21) — CenterPose's variant;
      the official linspace(0, 20, 21) makes every matched prediction a hit.
    - azimuth: linspace(0, 30, 21) degrees, AP@15° = index 10.
    - elevation: linspace(0, 20, 21) degrees, AP@10° = index 10.
    - ADD / ADD-S: relative to the ground-truth box diagonal ``|scale|``: error/diagonal
      thresholds linspace(0, 0.2, 21), AP@0.1·diagonal = index 10 (BOP's usual 10 % of the
      object diameter; CenterPose used absolute linspace(0, 1 m, 21)).
    """
    lin = np.linspace
    return {
        "iou3d": MetricSpec("iou3d", "3D IoU", lin(0.0, 1.0, 21), True),
        "error_2d": MetricSpec("error_2d", "2D error (normalised)", lin(0.0, 0.1, 21), False),
        "azimuth": MetricSpec("azimuth", "azimuth error (deg)", lin(0.0, 30.0, 21), False),
        "elevation": MetricSpec("elevation", "elevation error (deg)", lin(0.0, 20.0, 21), False),
        "add": MetricSpec("add", "ADD / diagonal", lin(0.0, 0.2, 21), False),
        "adds": MetricSpec("adds", "ADD-S / diagonal", lin(0.0, 0.2, 21), False),
    }


@dataclass(frozen=True)
class PredictionErrors:
    """Errors of one prediction against its matched instance (NaN when unmatched).

    Attributes:
        score: confidence.
        gt_index: index of the matched object in the ground-truth frame's ``objects``; -1 if
            unmatched (nearest instance below the visibility threshold).
        iou3d: 3D IoU after rescaling (best over rotations for symmetric objects).
        error_2d: mean corner distance in normalised image coordinates.
        azimuth, elevation: viewpoint errors in degrees.
        add, adds: ADD / ADD-S over the 9 keypoints, metres.
        diagonal: ground-truth box diagonal ``|scale|``, metres (ADD thresholds are relative).
        scale_factor: factor the predicted box was scaled by before the 3D metrics.
    """

    score: float
    gt_index: int = -1
    iou3d: float = math.nan
    error_2d: float = math.nan
    azimuth: float = math.nan
    elevation: float = math.nan
    add: float = math.nan
    adds: float = math.nan
    diagonal: float = math.nan
    scale_factor: float = math.nan

    @property
    def matched(self) -> bool:
        return self.gt_index >= 0

    def value(self, metric: str) -> float:
        """The value compared with the thresholds (ADD/ADD-S relative to the diagonal)."""
        v = getattr(self, metric)
        return v / self.diagonal if metric in ("add", "adds") else v

    def to_json(self) -> dict:
        return {
            k: (None if isinstance(v, float) and math.isnan(v) else v)
            for k, v in self.__dict__.items()
        }

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> PredictionErrors:
        kw = {
            k: (math.nan if d.get(k) is None else d[k]) for k in cls.__dataclass_fields__ if k in d
        }
        kw["gt_index"] = int(d.get("gt_index", -1))
        return cls(**kw)


@dataclass(frozen=True)
class FrameEvaluation:
    """The errors of one evaluated (frame, category).

    Attributes:
        sequence_id, frame_id: the frame.
        category: the category evaluated.
        num_instances: instances that count (visibility, centre-inside, in-front rules).
        predictions: one entry per prediction of that category, in file order.
    """

    sequence_id: str
    frame_id: int
    category: str
    num_instances: int
    predictions: tuple[PredictionErrors, ...] = ()

    def to_json(self) -> dict:
        return {
            "sequence_id": self.sequence_id,
            "frame_id": self.frame_id,
            "category": self.category,
            "num_instances": self.num_instances,
            "predictions": [p.to_json() for p in self.predictions],
        }

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> FrameEvaluation:
        preds = tuple(PredictionErrors.from_json(p) for p in d.get("predictions", []))
        return cls(
            d["sequence_id"], int(d["frame_id"]), d["category"], int(d["num_instances"]), preds
        )


@dataclass(frozen=True)
class Curve:
    """AP per threshold of one metric, both variants: (T,) arrays."""

    thresholds: np.ndarray
    official: np.ndarray
    ranked: np.ndarray

    def ap(self, variant: Variant) -> np.ndarray:
        if variant not in VARIANTS:
            raise ValueError(f"AP variant: expected one of {list(VARIANTS)}, got {variant!r}")
        return self.ranked if variant == "ranked" else self.official


@dataclass(frozen=True)
class CategoryResult:
    """Everything measured for one category.

    Attributes:
        num_frames: evaluated frames (≥ 1 counted instance).
        num_instances: counted instances of those frames (the ranked AP's denominator).
        num_instances_official: instances of the frames with ≥ 1 matched prediction only (the
            official code skips the other frames entirely, instances included).
        num_predictions, num_matched: predictions in evaluated frames, and how many matched.
        curves: metric name → :class:`Curve`.
        means: metric name → mean over matched predictions (NaN if none).
    """

    category: str
    symmetric: bool
    num_frames: int
    num_instances: int
    num_instances_official: int
    num_predictions: int
    num_matched: int
    curves: dict[str, Curve]
    means: dict[str, float]

    def ap(
        self,
        metric: str,
        variant: Variant = "ranked",
        index: int | None = None,
        specs: Mapping[str, MetricSpec] | None = None,
    ) -> float:
        """AP of ``metric`` at threshold ``index`` (default: the metric's headline index)."""
        if index is None:
            index = (specs or default_metric_specs())[metric].headline_index
        return float(self.curves[metric].ap(variant)[index])


@dataclass(frozen=True)
class EvalResult:
    """The result of an evaluation.

    Attributes:
        categories: per-category results (Objectron category order, then others A–Z).
        specs: the thresholds used.
        settings: evaluator settings (rescale mode, symmetric categories, ...), JSON-able.
        frames: per-frame errors (for ``per_frame.jsonl`` and re-scoring).
    """

    categories: tuple[CategoryResult, ...]
    specs: dict[str, MetricSpec]
    settings: dict[str, Any] = field(default_factory=dict)
    frames: tuple[FrameEvaluation, ...] = ()

    def __getitem__(self, category: str) -> CategoryResult:
        for c in self.categories:
            if c.category == category:
                return c
        raise KeyError(
            f"no results for category {category!r}; have {[c.category for c in self.categories]}"
        )

    def ap(
        self, metric: str, variant: Variant = "ranked", index: int | None = None
    ) -> dict[str, float]:
        """Category → AP, plus ``"mean"`` (mean over categories with instances)."""
        out = {c.category: c.ap(metric, variant, index, self.specs) for c in self.categories}
        vals = [v for v in out.values() if not math.isnan(v)]
        out["mean"] = float(np.mean(vals)) if vals else math.nan
        return out

    def mean(self, metric: str) -> dict[str, float]:
        """Category → mean of ``metric`` over matched predictions, plus ``"mean"``."""
        out = {c.category: c.means[metric] for c in self.categories}
        vals = [v for v in out.values() if not math.isnan(v)]
        out["mean"] = float(np.mean(vals)) if vals else math.nan
        return out

    def headline(self, variant: Variant = "ranked") -> dict[str, dict[str, float]]:
        """The seed table's four rows: category/mean → value."""
        return {
            "ap_iou3d_0.5": self.ap("iou3d", variant),
            "mean_error_2d": self.mean("error_2d"),
            "ap_azimuth_15": self.ap("azimuth", variant),
            "ap_elevation_10": self.ap("elevation", variant),
        }

    def to_json(self) -> dict:
        """Everything except the per-frame errors: settings, thresholds, both curves, means."""

        def clean(x):
            return [None if math.isnan(v) else float(v) for v in np.asarray(x, dtype=float)]

        return {
            "settings": self.settings,
            "thresholds": {k: s.thresholds.tolist() for k, s in self.specs.items()},
            "headline_index": {k: s.headline_index for k, s in self.specs.items()},
            "headline": {
                v: {
                    k: {c: (None if math.isnan(x) else x) for c, x in row.items()}
                    for k, row in self.headline(v).items()
                }
                for v in VARIANTS
            },
            "categories": {
                c.category: {
                    "symmetric": c.symmetric,
                    "num_frames": c.num_frames,
                    "num_instances": c.num_instances,
                    "num_instances_official": c.num_instances_official,
                    "num_predictions": c.num_predictions,
                    "num_matched": c.num_matched,
                    "means": {k: (None if math.isnan(v) else v) for k, v in c.means.items()},
                    "ap": {m: {v: clean(cv.ap(v)) for v in VARIANTS} for m, cv in c.curves.items()},
                }
                for c in self.categories
            },
        }


def _hits(values: np.ndarray, matched: np.ndarray, spec: MetricSpec) -> np.ndarray:
    """(P, T) hits: matched and value >= thr (or <= thr). Ties are hits; unmatched never hit."""
    v = values[:, None]
    with np.errstate(invalid="ignore"):
        ok = v >= spec.thresholds[None] if spec.higher_is_better else v <= spec.thresholds[None]
    return ok & matched[:, None]


def category_order(names: Iterable[str]) -> list[str]:
    """Objectron categories in their canonical order, then any others alphabetically."""
    names = set(names)
    return [c for c in CATEGORIES if c in names] + sorted(names - set(CATEGORIES))


def _category_result(
    name: str, frames: list[FrameEvaluation], specs: Mapping[str, MetricSpec], symmetric: bool
) -> CategoryResult:
    preds = [p for f in frames for p in f.predictions]
    matched = np.array([p.matched for p in preds], dtype=bool)
    # Ranked: every prediction of every evaluated frame; unmatched ones rank last (score 0,
    # as CenterPose does) and miss at every threshold.
    scores = np.array([p.score if p.matched else 0.0 for p in preds], dtype=np.float64)
    n_inst = sum(f.num_instances for f in frames)
    # Official: per image, matched predictions only; frames without a match are skipped.
    kept = [f for f in frames if any(p.matched for p in f.predictions)]
    n_inst_off = sum(f.num_instances for f in kept)
    curves, means = {}, {}
    for m, spec in specs.items():
        vals = np.array([p.value(m) for p in preds], dtype=np.float64)
        hits = (
            _hits(vals, matched, spec) if len(preds) else np.zeros((0, len(spec.thresholds)), bool)
        )
        rows_h, rows_m = [], []
        start = 0
        for f in frames:
            n = len(f.predictions)
            h, mt = hits[start : start + n], matched[start : start + n]
            start += n
            if mt.any():
                rows_h.append(h.sum(axis=0))
                rows_m.append(mt.sum() - h.sum(axis=0))
        t = len(spec.thresholds)
        off = official_ap(np.reshape(rows_h, (-1, t)), np.reshape(rows_m, (-1, t)), n_inst_off)
        if n_inst_off == 0:
            off = np.zeros(t)  # no matched prediction at all: nothing found
        curves[m] = Curve(spec.thresholds, off, ranked_ap(hits, scores, n_inst))
        raw = np.array([getattr(p, m) for p in preds], dtype=np.float64)[matched]
        means[m] = float(np.mean(raw)) if raw.size else math.nan
    return CategoryResult(
        name,
        symmetric,
        len(frames),
        n_inst,
        n_inst_off,
        len(preds),
        int(matched.sum()),
        curves,
        means,
    )


def aggregate(
    frames: Iterable[FrameEvaluation],
    specs: Mapping[str, MetricSpec] | None = None,
    symmetric: Iterable[str] = SYMMETRIC_CATEGORIES,
    settings: Mapping[str, Any] | None = None,
) -> EvalResult:
    """Per-frame errors → per-category AP curves (both variants) and means.

    Frames are taken in the given order (which the official AP depends on).
    """
    frames = tuple(frames)
    specs = dict(specs or default_metric_specs())
    sym = set(symmetric)
    by_cat: dict[str, list[FrameEvaluation]] = {}
    for f in frames:
        if f.num_instances > 0:
            by_cat.setdefault(f.category, []).append(f)
    cats = tuple(_category_result(c, by_cat[c], specs, c in sym) for c in category_order(by_cat))
    return EvalResult(cats, specs, dict(settings or {}), frames)
