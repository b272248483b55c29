"""Typed evaluation results: per-prediction errors, per-category curves, and their aggregation.

:func:`aggregate` turns per-frame errors (what :class:`~catpose.evaluation.ObjectronEvaluator`
computes, and what ``per_frame.jsonl`` stores) into an :class:`EvalResult`, so a run can be
re-scored from its per-frame file without recomputing any IoU.

Besides the Objectron metrics it counts **false positives** (which the Objectron protocol
ignores): per category c, on *negative frames* (ground-truth frames without any object of c) every
prediction of c with ``score >= fp_threshold`` is a false positive; on *positive frames* (the
frames evaluated for c) a prediction is a false positive when it is not a one-to-one true
positive at the 3D IoU headline threshold (0.5). See :class:`FalsePositives`.
"""

from __future__ import annotations

import logging
import math
import numbers
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np

from catpose.evaluation.ap import first_hits, official_ap, official_recall, ranked_ap
from catpose.structures import CATEGORIES, SYMMETRIC_CATEGORIES

log = logging.getLogger(__name__)

Variant = Literal["ranked", "official"]
VARIANTS: tuple[Variant, ...] = ("ranked", "official")

#: Metric names, in report order.
METRICS = ("iou3d", "error_2d", "azimuth", "elevation", "add", "adds")
#: Metrics thresholded relative to the ground-truth diagonal.
_RELATIVE = ("add", "adds")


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
        return v / self.diagonal if metric in _RELATIVE else v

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
        counted: indices (into the ground-truth frame's ``objects``) of the instances that
            count; a hit on a matched instance not listed is ignored by the ranked AP. None
            (per-frame files written before it was recorded): the matched instances count, at
            most ``num_instances`` of them (the lowest indices; a warning says when it matters).
        symmetric: indices of this category's instances evaluated as rotationally symmetric
            (as the ground truth says). None: unknown (the ``symmetric`` categories of
            :func:`aggregate` decide the table's marking).
    """

    sequence_id: str
    frame_id: int
    category: str
    num_instances: int
    predictions: tuple[PredictionErrors, ...] = ()
    counted: tuple[int, ...] | None = None
    symmetric: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "predictions", tuple(self.predictions))
        for name in ("counted", "symmetric"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, tuple(int(i) for i in v))
        if self.counted is not None and len(self.counted) != self.num_instances:
            raise ValueError(
                f"frame ({self.sequence_id!r}, {self.frame_id}) {self.category}: "
                f"{len(self.counted)} counted indices for num_instances {self.num_instances}"
            )

    def to_json(self) -> dict:
        out: dict[str, Any] = {
            "sequence_id": self.sequence_id,
            "frame_id": self.frame_id,
            "category": self.category,
            "num_instances": self.num_instances,
        }
        if self.counted is not None:
            out["counted"] = list(self.counted)
        if self.symmetric is not None:
            out["symmetric"] = list(self.symmetric)
        out["predictions"] = [p.to_json() for p in self.predictions]
        return out

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> FrameEvaluation:
        preds = tuple(PredictionErrors.from_json(p) for p in d.get("predictions", []))
        return cls(
            d["sequence_id"],
            int(d["frame_id"]),
            d["category"],
            int(d["num_instances"]),
            preds,
            d.get("counted"),
            d.get("symmetric"),
        )


@dataclass(frozen=True)
class FrameCensus:
    """Which categories one ground-truth frame shows, and its predictions of the others.

    One per ground-truth frame (in evaluation order); what the false positives on negative
    frames are counted from.

    Attributes:
        sequence_id, frame_id: the frame.
        present: categories with at least one ground-truth object in the frame (counted or not).
        negative_scores: category → scores of the frame's predictions of that category, for
            each predicted category not in ``present`` (the frame is negative for it).
    """

    sequence_id: str
    frame_id: int
    present: tuple[str, ...] = ()
    negative_scores: Mapping[str, tuple[float, ...]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "present", tuple(sorted(set(self.present))))
        neg = {str(c): tuple(float(x) for x in v) for c, v in self.negative_scores.items()}
        clash = sorted(set(neg) & set(self.present))
        if clash:
            raise ValueError(
                f"frame ({self.sequence_id!r}, {self.frame_id}): categories {clash} are present, "
                "so their predictions are not on a negative frame"
            )
        object.__setattr__(self, "negative_scores", neg)

    def to_json(self) -> dict:
        return {
            "kind": "frame",
            "sequence_id": self.sequence_id,
            "frame_id": self.frame_id,
            "present": list(self.present),
            "negative_scores": {c: list(v) for c, v in sorted(self.negative_scores.items())},
        }

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> FrameCensus:
        return cls(
            d["sequence_id"],
            int(d["frame_id"]),
            tuple(d.get("present", ())),
            dict(d.get("negative_scores", {})),
        )


@dataclass(frozen=True)
class FalsePositives:
    """False positives of one category at a score threshold (what the Objectron protocol ignores).

    Attributes:
        category: the category.
        score_threshold: predictions with ``score >= score_threshold`` are counted (None: all,
            i.e. whatever the predictor emitted at its own threshold).
        num_negative_frames: ground-truth frames without any object of the category.
        num_fp_negative: predictions of the category on those frames.
        num_positive_frames: frames evaluated for the category (≥ 1 counted instance).
        num_fp_positive: predictions on those frames that are not a one-to-one true positive at
            the 3D IoU headline threshold (duplicates, misses, unmatched; a hit on an instance
            that does not count is neither).
    """

    category: str
    score_threshold: float | None
    num_negative_frames: int
    num_fp_negative: int
    num_positive_frames: int = 0
    num_fp_positive: int = 0

    @property
    def per_negative_frame(self) -> float:
        """False positives per negative frame (NaN without negative frames)."""
        n = self.num_negative_frames
        return self.num_fp_negative / n if n else math.nan

    @property
    def per_positive_frame(self) -> float:
        """False positives per positive frame (NaN without positive frames)."""
        n = self.num_positive_frames
        return self.num_fp_positive / n if n else math.nan

    def to_json(self) -> dict:
        def clean(x: float) -> float | None:
            return None if math.isnan(x) else x

        return {
            "score_threshold": self.score_threshold,
            "num_negative_frames": self.num_negative_frames,
            "num_fp_negative": self.num_fp_negative,
            "fp_per_negative_frame": clean(self.per_negative_frame),
            "num_positive_frames": self.num_positive_frames,
            "num_fp_positive": self.num_fp_positive,
            "fp_per_positive_frame": clean(self.per_positive_frame),
        }


@dataclass(frozen=True)
class Curve:
    """AP per threshold of one metric, both variants: (T,) arrays.

    ``official_recall`` is the official accumulation's final recall per threshold; it exceeds 1
    when several predictions hit one instance (the official code has no one-to-one rule).
    """

    thresholds: np.ndarray
    official: np.ndarray
    ranked: np.ndarray
    official_recall: np.ndarray | None = None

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
        num_duplicates: matched predictions whose instance an earlier-ranked prediction already
            matched (false positives for the ranked AP; hits for the official one).
        num_symmetric_instances: counted instances evaluated as symmetric (``symmetric`` is
            True when that is all of them).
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
    num_duplicates: int = 0
    num_symmetric_instances: int = 0

    @property
    def label(self) -> str:
        """Table label: ``cup*`` all instances symmetric, ``cup(*)`` some of them, else ``cup``."""
        if self.symmetric:
            return self.category + "*"
        return self.category + ("(*)" if self.num_symmetric_instances else "")

    def official_recall(self, metric: str = "iou3d", index: int | None = None) -> float:
        """Final recall of the official AP at threshold ``index`` (headline by default)."""
        curve = self.curves[metric]
        if curve.official_recall is None:
            return math.nan
        if index is None:
            index = default_metric_specs()[metric].headline_index
        return float(curve.official_recall[index])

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
        false_positives: per category (evaluated ones, then categories only predicted or
            without a counted instance), false positives per negative and positive frame.
        census: per ground-truth frame, categories present and negative predictions' scores
            (for ``per_frame.jsonl``; empty when re-scored from a file without it).
    """

    categories: tuple[CategoryResult, ...]
    specs: dict[str, MetricSpec]
    settings: dict[str, Any] = field(default_factory=dict)
    frames: tuple[FrameEvaluation, ...] = ()
    false_positives: tuple[FalsePositives, ...] = ()
    census: tuple[FrameCensus, ...] = ()

    def fp_rate(self, where: Literal["negative", "positive"] = "negative") -> dict[str, float]:
        """Category → false positives per negative (or positive) frame, plus ``"mean"``.

        The mean is over the categories with at least one such frame.
        """
        if where not in ("negative", "positive"):
            raise ValueError(f"where: expected 'negative' or 'positive', got {where!r}")
        out = {
            f.category: f.per_negative_frame if where == "negative" else f.per_positive_frame
            for f in self.false_positives
        }
        vals = [v for v in out.values() if not math.isnan(v)]
        out["mean"] = float(np.mean(vals)) if vals else math.nan
        return out

    def recall_over_one(
        self, metrics: Iterable[str] = ("iou3d", "azimuth", "elevation")
    ) -> dict[str, dict[str, float]]:
        """Where the official recall exceeds 1 at a metric's headline threshold (the table's
        AP rows by default): category → metric → that recall."""
        out: dict[str, dict[str, float]] = {}
        for c in self.categories:
            for m in metrics:
                if m not in c.curves or m not in self.specs:
                    continue
                r = c.official_recall(m, self.specs[m].headline_index)
                if r > 1.0 + 1e-12:
                    out.setdefault(c.category, {})[m] = r
        return out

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
                    "num_symmetric_instances": c.num_symmetric_instances,
                    "num_frames": c.num_frames,
                    "num_instances": c.num_instances,
                    "num_instances_official": c.num_instances_official,
                    "num_predictions": c.num_predictions,
                    "num_matched": c.num_matched,
                    "num_duplicates": c.num_duplicates,
                    "official_recall": {
                        m: clean(cv.official_recall)
                        for m, cv in c.curves.items()
                        if cv.official_recall is not None
                    },
                    "means": {k: (None if math.isnan(v) else v) for k, v in c.means.items()},
                    "ap": {m: {v: clean(cv.ap(v)) for v in VARIANTS} for m, cv in c.curves.items()},
                }
                for c in self.categories
            },
            "false_positives": {f.category: f.to_json() for f in self.false_positives}
            | {
                "mean": {
                    "fp_per_negative_frame": _none_if_nan(self.fp_rate("negative")["mean"]),
                    "fp_per_positive_frame": _none_if_nan(self.fp_rate("positive")["mean"]),
                }
            },
            "official_recall_over_1": self.recall_over_one(),
        }


def _none_if_nan(x: float) -> float | None:
    return None if math.isnan(x) else x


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


def _instance_ids(frames: list[FrameEvaluation]) -> tuple[np.ndarray, np.ndarray]:
    """Per prediction of ``frames``: a unique id of its matched instance (-1: none) and
    whether that instance counts (True where the frame does not record which count)."""
    ids, counted = [], []
    for k, f in enumerate(frames):
        listed = None if f.counted is None else set(f.counted)
        if listed is None:
            # not recorded (older per-frame files): at most num_instances matched instances
            # can count; if more were matched, which do is unknown — take the first ones
            matched = sorted({p.gt_index for p in f.predictions if p.matched})
            if len(matched) > f.num_instances:
                log.warning(
                    "frame (%r, %d) %s: %d matched instances but %d counted, and the per-frame "
                    "record does not say which count; taking the first %d",
                    f.sequence_id,
                    f.frame_id,
                    f.category,
                    len(matched),
                    f.num_instances,
                    f.num_instances,
                )
                listed = set(matched[: f.num_instances])
        for p in f.predictions:
            ids.append((k, p.gt_index) if p.matched else None)
            counted.append(listed is None or p.gt_index in listed)
    keys = sorted({i for i in ids if i is not None})
    index = {key: n for n, key in enumerate(keys)}
    inst = np.array([-1 if i is None else index[i] for i in ids], dtype=np.int64)
    return inst, np.array(counted, dtype=bool)


def _symmetric_instances(frames: list[FrameEvaluation], listed: bool) -> int:
    """Counted instances evaluated as symmetric (unrecorded frames: all if ``listed``)."""
    n = 0
    for f in frames:
        if f.symmetric is None:
            n += f.num_instances if listed else 0
        elif f.counted is None:
            n += min(len(f.symmetric), f.num_instances)
        else:
            n += len(set(f.symmetric) & set(f.counted))
    return n


def _category_result(
    name: str, frames: list[FrameEvaluation], specs: Mapping[str, MetricSpec], symmetric: bool
) -> tuple[CategoryResult, np.ndarray]:
    """The category's result, and (P,) whether each prediction is a one-to-one true positive
    (or an ignored hit) at the 3D IoU headline threshold (all False without an IoU spec)."""
    preds = [p for f in frames for p in f.predictions]
    matched = np.array([p.matched for p in preds], dtype=bool)
    # Ranked: every prediction of every evaluated frame; unmatched ones rank last (score 0,
    # as CenterPose does) and miss at every threshold. One-to-one: an instance is taken by the
    # first (most confident) prediction that hits it; later hits on it are false positives.
    scores = np.array([p.score if p.matched else 0.0 for p in preds], dtype=np.float64)
    inst, counted = _instance_ids(frames)
    order = np.argsort(-scores, kind="stable")
    n_inst = sum(f.num_instances for f in frames)
    # Official: per image, matched predictions only; frames without a match are skipped.
    kept = [f for f in frames if any(p.matched for p in f.predictions)]
    n_inst_off = sum(f.num_instances for f in kept)
    diagonal = np.fromiter((p.diagonal for p in preds), np.float64, len(preds))
    sizes = np.array([len(f.predictions) for f in frames], dtype=np.int64)
    starts = (np.cumsum(sizes) - sizes)[sizes > 0]
    curves, means = {}, {}
    took = np.zeros(len(preds), dtype=bool)
    for m, spec in specs.items():
        raw = np.fromiter((getattr(p, m) for p in preds), np.float64, len(preds))
        vals = raw / diagonal if m in _RELATIVE else raw  # as PredictionErrors.value
        hits = (
            _hits(vals, matched, spec) if len(preds) else np.zeros((0, len(spec.thresholds)), bool)
        )
        t = len(spec.thresholds)
        if starts.size:  # per frame with predictions (contiguous rows): hits, matched
            per_h = np.add.reduceat(hits.astype(np.int64), starts, axis=0)
            per_m = np.add.reduceat(matched.astype(np.int64), starts)
            keep = per_m > 0  # frames with a matched prediction, in frame order
            rows_h, rows_m = per_h[keep], per_m[keep, None] - per_h[keep]
        else:
            rows_h = rows_m = np.zeros((0, t), dtype=np.int64)
        off = official_ap(rows_h, rows_m, n_inst_off)
        if n_inst_off == 0:
            off = np.zeros(t)  # no matched prediction at all: nothing found
        ranked = ranked_ap(hits, scores, n_inst, inst, counted)
        curves[m] = Curve(spec.thresholds, off, ranked, official_recall(rows_h, n_inst_off))
        raw = raw[matched]
        means[m] = float(np.mean(raw)) if raw.size else math.nan
        if m == "iou3d" and len(preds):
            col = hits[order][:, [spec.headline_index]]
            took[order] = first_hits(col, inst[order])[:, 0]
    result = CategoryResult(
        name,
        symmetric and n_inst > 0,
        len(frames),
        n_inst,
        n_inst_off,
        len(preds),
        int(matched.sum()),
        curves,
        means,
        num_duplicates=int(matched.sum()) - len(set(inst[matched].tolist())),
        num_symmetric_instances=0,
    )
    return result, took


def _false_positives(
    categories: Iterable[str],
    by_cat: Mapping[str, list[FrameEvaluation]],
    took: Mapping[str, np.ndarray],
    census: tuple[FrameCensus, ...],
    threshold: float | None,
) -> tuple[FalsePositives, ...]:
    """False positives per category on negative frames (from ``census``) and positive frames."""
    thr = -math.inf if threshold is None else float(threshold)
    out = []
    for c in categories:
        negative = [f for f in census if c not in f.present]
        n_fp_neg = sum(
            int(np.sum(np.asarray(f.negative_scores.get(c, ())) >= thr)) for f in negative
        )
        frames = by_cat.get(c, [])
        scores = np.array([p.score for f in frames for p in f.predictions], dtype=np.float64)
        took_c = took.get(c, np.zeros(len(scores), dtype=bool))
        n_fp_pos = int(np.sum((scores >= thr) & ~took_c))
        out.append(FalsePositives(c, threshold, len(negative), n_fp_neg, len(frames), n_fp_pos))
    return tuple(out)


def above_score(
    frames: Iterable[FrameEvaluation],
    census: Iterable[FrameCensus],
    min_score: float,
    per_category: Mapping[str, float] | None = None,
) -> tuple[tuple[FrameEvaluation, ...], tuple[FrameCensus, ...]]:
    """The per-frame errors and census without the predictions scored below ``min_score``
    (below ``per_category[c]`` for a category ``c`` it names: a decode.yaml's ``class_threshold``).

    Each prediction keeps its errors against the instance it was matched to, and the ranked AP
    matches in confidence order, so :func:`aggregate` of the result is exactly the evaluation
    of the predictions with ``score >= min_score`` — a predictor run at that detection
    threshold — without evaluating again (how a threshold is chosen on a validation split).

    >>> f = FrameEvaluation("s", 0, "cup", 1, (PredictionErrors(0.9, 0, 0.7), PredictionErrors(0.2)))
    >>> c = FrameCensus("s", 0, ("cup",), {"shoe": (0.4, 0.6)})
    >>> fs, cs = above_score([f], [c], 0.5)
    >>> len(fs[0].predictions), cs[0].negative_scores["shoe"]
    (1, (0.6,))
    >>> fs, cs = above_score([f], [c], 0.5, per_category={"cup": 0.1, "shoe": 0.7})
    >>> len(fs[0].predictions), cs[0].negative_scores
    (2, {})
    """
    per_category = dict(per_category or {})
    for name, t in (("min_score", min_score), *((f"per_category[{k!r}]", v) for k, v in per_category.items())):
        if not isinstance(t, numbers.Real) or not math.isfinite(t):  # numpy scalars too, as before
            raise ValueError(f"{name}: expected a finite number, got {t!r}")

    def at(cat: str) -> float:
        return per_category.get(cat, min_score)

    fs = tuple(
        replace(f, predictions=tuple(p for p in f.predictions if p.score >= at(f.category)))
        for f in frames
    )
    cs = tuple(
        replace(
            c,
            negative_scores={
                k: kept for k, v in c.negative_scores.items()
                if (kept := tuple(x for x in v if x >= at(k)))
            },
        )
        for c in census
    )
    return fs, cs


def aggregate(
    frames: Iterable[FrameEvaluation],
    specs: Mapping[str, MetricSpec] | None = None,
    symmetric: Iterable[str] = SYMMETRIC_CATEGORIES,
    settings: Mapping[str, Any] | None = None,
    census: Iterable[FrameCensus] = (),
    fp_threshold: float | None = None,
) -> EvalResult:
    """Per-frame errors → per-category AP curves (both variants), means and false positives.

    Frames are taken in the given order (which the official AP depends on).

    Args:
        frames: per (frame, category) errors.
        specs: metric thresholds (default :func:`default_metric_specs`).
        symmetric: categories marked symmetric in the table for frames that do not record
            which instances were evaluated as symmetric (per-frame files of older versions).
        settings: recorded in the result.
        census: one :class:`FrameCensus` per ground-truth frame (for the false positives on
            negative frames; without it those are NaN).
        fp_threshold: count false positives with ``score >= fp_threshold`` (None: all).
    """
    if fp_threshold is not None and not math.isfinite(fp_threshold):
        raise ValueError(f"fp_threshold: expected a finite number, got {fp_threshold}")
    frames = tuple(frames)
    census = tuple(census)
    specs = dict(specs or default_metric_specs())
    sym = set(symmetric)
    by_cat: dict[str, list[FrameEvaluation]] = {}
    for f in frames:
        if f.num_instances > 0:
            by_cat.setdefault(f.category, []).append(f)
    cats, took = [], {}
    for c in category_order(by_cat):
        res, took[c] = _category_result(c, by_cat[c], specs, c in sym)
        n_sym = _symmetric_instances(by_cat[c], c in sym)
        cats.append(
            replace(res, symmetric=n_sym == res.num_instances > 0, num_symmetric_instances=n_sym)
        )
    fp_cats = set(by_cat)
    for f in census:
        fp_cats |= set(f.present) | set(f.negative_scores)
    fps = _false_positives(category_order(fp_cats), by_cat, took, census, fp_threshold)
    settings = dict(settings or {})
    settings.setdefault("fp_threshold", fp_threshold)
    return EvalResult(tuple(cats), specs, settings, frames, fps, census)
