"""Validation during training: the model scored on validation frames as inference scores it.

The predictor decodes with the config's ``decode`` section and
:func:`catpose.evaluation.scoring.predict_and_score` runs the same predict → record → score loop
as ``catpose val`` and ``catpose demo``.
"""

from __future__ import annotations

import math

import torch

from catpose.config import ExperimentConfig
from catpose.structures import SYMMETRIC_CATEGORIES


def evaluate_model(model: torch.nn.Module, cfg: ExperimentConfig, frames, device) -> dict[str, float]:
    """Predict every frame and score with the Objectron evaluator.

    Returns ``ap_iou50`` (mean over categories), ``ap_iou50_<cat>``, ``ap_2d`` (2D error AP,
    CenterPose thresholds), ``ap_azimuth``, ``fp_neg`` (false positives per negative frame, mean
    over the categories that have negative frames) and ``fp_neg_<cat>``, ``num_frames`` and
    ``mean_dets``.
    """
    from catpose.evaluation.evaluator import ObjectronEvaluator
    from catpose.evaluation.scoring import predict_and_score
    from catpose.inference.predictor import Predictor

    predictor = Predictor(model, cfg, device=device)  # decodes with cfg.decode, as inference does
    run = predict_and_score(predictor, frames, ObjectronEvaluator(symmetric=SYMMETRIC_CATEGORIES))
    n_det = run.num_detections
    res = run.result
    ap = res.ap("iou3d")
    out = {"ap_iou50": float(ap.get("mean", math.nan))}
    for c in cfg.model.output_categories:
        if c in ap:
            out[f"ap_iou50_{c}"] = float(ap[c])
    for key, metric in (("ap_2d", "error_2d"), ("ap_azimuth", "azimuth")):
        try:
            out[key] = float(res.ap(metric).get("mean", math.nan))
        except (KeyError, ValueError):
            pass
    per_cat = {f.category: f.per_negative_frame for f in res.false_positives
               if f.category in cfg.model.output_categories and not math.isnan(f.per_negative_frame)}
    for c, v in per_cat.items():
        out[f"fp_neg_{c}"] = float(v)
    if per_cat:
        out["fp_neg"] = float(sum(per_cat.values()) / len(per_cat))
    out["num_frames"] = float(len(frames))
    out["mean_dets"] = n_det / max(len(frames), 1)
    return out
