"""Objectron evaluation: file format, matching, AP (official and ranked), evaluator, reports.

Imports only :mod:`catpose.geometry` and :mod:`catpose.structures`.

Example:
    >>> from catpose.evaluation import ObjectronEvaluator, read_jsonl, evaluate_records
    >>> result = evaluate_records(read_jsonl("gt.jsonl"), read_jsonl("pred.jsonl", kind="pred"))
    >>> result.ap("iou3d", "ranked")["mean"]        # AP @ 0.5 3D IoU, mean over categories
"""

from catpose.evaluation.ap import first_hits, official_ap, official_recall, ranked_ap, voc_ap
from catpose.evaluation.bootstrap import BootstrapResult, mean_over_sets, paired_bootstrap
from catpose.evaluation.evaluator import (
    RESCALE_MODES,
    EvalSettings,
    ObjectronEvaluator,
    evaluate_records,
    symmetric_error_2d,
)
from catpose.evaluation.formats import (
    FieldError,
    FrameRecord,
    ObjectRecord,
    frame_record_from_poses,
    frame_record_from_sample,
    parse_lines,
    read_jsonl,
    write_jsonl,
)
from catpose.evaluation.matching import counted_instances, match_predictions
from catpose.evaluation.report import (
    format_table,
    read_per_frame,
    read_per_frame_file,
    summary_text,
    write_report,
)
from catpose.evaluation.results import (
    METRICS,
    VARIANTS,
    CategoryResult,
    Curve,
    EvalResult,
    FalsePositives,
    FrameCensus,
    FrameEvaluation,
    MetricSpec,
    PredictionErrors,
    above_score,
    aggregate,
    default_metric_specs,
)

__all__ = [
    "BootstrapResult",
    "METRICS",
    "RESCALE_MODES",
    "VARIANTS",
    "CategoryResult",
    "Curve",
    "EvalResult",
    "EvalSettings",
    "FalsePositives",
    "FieldError",
    "FrameCensus",
    "FrameEvaluation",
    "FrameRecord",
    "MetricSpec",
    "ObjectRecord",
    "ObjectronEvaluator",
    "PredictionErrors",
    "above_score",
    "aggregate",
    "counted_instances",
    "default_metric_specs",
    "evaluate_records",
    "first_hits",
    "format_table",
    "frame_record_from_poses",
    "frame_record_from_sample",
    "match_predictions",
    "official_ap",
    "official_recall",
    "parse_lines",
    "ranked_ap",
    "read_jsonl",
    "mean_over_sets",
    "paired_bootstrap",
    "read_per_frame",
    "read_per_frame_file",
    "summary_text",
    "symmetric_error_2d",
    "voc_ap",
    "write_jsonl",
    "write_report",
]
