"""False positives per negative / positive frame (what the Objectron protocol ignores), by hand."""

from __future__ import annotations

import csv
import json
import math

import pytest

from catpose.cli import main
from catpose.evaluation import ObjectronEvaluator, evaluate_records, write_jsonl
from catpose.evaluation.formats import ObjectRecord


def _scene(helpers):
    """Five GT frames and their predictions (see the comments), plus a frame GT does not have."""
    shoe = helpers.make_object("shoe", t_cv=(-0.12, 0.05, 1.1))
    cup = helpers.make_object("cup", t_cv=(0.15, 0.06, 1.2), dims=(0.09, 0.1, 0.09))
    hidden = ObjectRecord("shoe", shoe.keypoints_2d, shoe.keypoints_3d, shoe.scale, 0.05)

    def p(obj, score, category=None):
        pred = helpers.as_prediction(obj, score)
        if category is None:
            return pred
        return ObjectRecord(
            category,
            pred.keypoints_2d,
            pred.keypoints_3d,
            pred.scale,
            score=score,
            scale_source="none",
        )

    gts = [
        helpers.frame([shoe], fid=0),
        helpers.frame([cup], fid=1),
        helpers.frame([shoe, cup], fid=2),
        helpers.frame([], fid=3),  # an empty frame: negative for everything
        helpers.frame([hidden], fid=4),  # a shoe that does not count: not negative for shoe
    ]
    preds = [
        helpers.frame([p(shoe, 0.9), p(cup, 0.8), p(cup, 0.2, "laptop")], fid=0),
        helpers.frame([p(cup, 0.9), p(shoe, 0.3)], fid=1),
        helpers.frame([p(shoe, 0.9), p(shoe, 0.6), p(cup, 0.95)], fid=2),  # a duplicate shoe
        helpers.frame([p(cup, 0.5), p(shoe, 0.1)], fid=3),
        helpers.frame([p(shoe, 0.7), p(cup, 0.4)], fid=4),
        helpers.frame([p(cup, 0.9)], fid=9),  # no ground truth: ignored
    ]
    return gts, preds


def test_false_positives_hand_computed(helpers):
    gts, preds = _scene(helpers)
    res = evaluate_records(gts, preds, ObjectronEvaluator(rescale="none"))
    fp = {f.category: f for f in res.false_positives}
    assert list(fp) == ["cup", "laptop", "shoe"]  # Objectron order
    # shoe: negative frames 1, 3 (frame 4 has a shoe, uncounted) with shoes 0.3, 0.1
    assert (fp["shoe"].num_negative_frames, fp["shoe"].num_fp_negative) == (2, 2)
    # cup: negative frames 0, 3, 4 with cups 0.8, 0.5, 0.4
    assert (fp["cup"].num_negative_frames, fp["cup"].num_fp_negative) == (3, 3)
    # laptop: predicted only; every GT frame is negative; one laptop
    assert (fp["laptop"].num_negative_frames, fp["laptop"].num_fp_negative) == (5, 1)
    rate = res.fp_rate("negative")
    assert rate == pytest.approx({"shoe": 1.0, "cup": 1.0, "laptop": 0.2, "mean": 2.2 / 3})
    # positive frames: shoe evaluated on 0 and 2; the duplicate on 2 is its only FP
    assert (fp["shoe"].num_positive_frames, fp["shoe"].num_fp_positive) == (2, 1)
    assert (fp["cup"].num_positive_frames, fp["cup"].num_fp_positive) == (2, 0)
    pos = res.fp_rate("positive")
    assert pos["shoe"] == 0.5 and pos["cup"] == 0.0 and math.isnan(pos["laptop"])
    assert pos["mean"] == pytest.approx(0.25)
    # the AP ignores all of it: both categories are perfect apart from the duplicate
    assert res["cup"].ap("iou3d") == pytest.approx(1.0)
    assert res["shoe"].ap("iou3d") == pytest.approx(1.0)  # TP, TP, then the duplicate

    # at a score threshold of 0.45: shoe none (0.3, 0.1), cup 0.8 and 0.5, laptop none
    res = evaluate_records(gts, preds, ObjectronEvaluator(rescale="none", fp_threshold=0.45))
    rate = res.fp_rate("negative")
    assert rate == pytest.approx({"shoe": 0.0, "cup": 2 / 3, "laptop": 0.0, "mean": 2 / 9})
    assert res.fp_rate("positive")["shoe"] == 0.5  # the duplicate scores 0.6
    res = evaluate_records(gts, preds, ObjectronEvaluator(rescale="none", fp_threshold=0.65))
    assert res.fp_rate("positive")["shoe"] == 0.0


def test_eval_cli_reports_false_positives_and_rescore_keeps_them(helpers, tmp_path, capsys):
    gts, preds = _scene(helpers)
    write_jsonl(tmp_path / "gt.jsonl", gts)
    write_jsonl(tmp_path / "pred.jsonl", preds)
    out = tmp_path / "run"
    args = ["eval", "--gt", str(tmp_path / "gt.jsonl"), "--pred", str(tmp_path / "pred.jsonl")]
    assert main(args + ["--rescale", "none", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "| Metric (ranked AP) | cup* | shoe | laptop | Mean |" in text
    assert "| FP / negative frame ↓ | 1.0000 | 1.0000 | 0.2000 | 0.7333 |" in text
    assert "| FP / positive frame ↓ | 0.0000 | 0.5000 | - | 0.2500 |" in text
    assert "false positives/negative frames: cup 3/3, laptop 1/5, shoe 2/2" in text
    data = json.loads((out / "metrics.json").read_text())
    assert data["false_positives"]["laptop"]["fp_per_negative_frame"] == pytest.approx(0.2)
    assert data["false_positives"]["mean"]["fp_per_negative_frame"] == pytest.approx(2.2 / 3)
    rows = {r["category"]: r for r in csv.DictReader((out / "metrics.csv").open())}
    assert list(rows) == ["cup", "shoe", "laptop", "mean"]
    assert rows["shoe"]["num_fp_negative"] == "2" and rows["shoe"]["num_negative_frames"] == "2"
    assert rows["laptop"]["fp_per_negative_frame"] == "0.2000"
    assert rows["mean"]["fp_per_negative_frame"] == "0.7333"
    assert "FP / negative frame" in (out / "metrics.md").read_text()

    # re-scoring the per-frame file: same table; another --fp-threshold changes only the FPs
    assert main(["eval", "--rescore", str(out / "per_frame.jsonl")]) == 0
    assert capsys.readouterr().out.splitlines()[:9] == text.splitlines()[:9]
    assert main(["eval", "--rescore", str(out / "per_frame.jsonl"), "--fp-threshold", "0.45"]) == 0
    again = capsys.readouterr().out
    assert "| FP / negative frame ↓ (score ≥ 0.45) | 0.6667 | 0.0000 | 0.0000 | 0.2222 |" in again
    assert again.splitlines()[2] == text.splitlines()[2]  # AP row unchanged


@pytest.mark.parametrize("thr", [0.0, 0.35, 0.45, 0.85, 2.0])
def test_above_score_equals_evaluating_the_kept_predictions(helpers, thr):
    from dataclasses import replace

    from catpose.evaluation import above_score, aggregate

    gts, preds = _scene(helpers)
    ev = ObjectronEvaluator(rescale="none")
    full = evaluate_records(gts, preds, ev)
    kept = [replace(f, objects=tuple(o for o in f.objects if o.score >= thr)) for f in preds]
    direct = evaluate_records(gts, kept, ev)
    frames, census = above_score(full.frames, full.census, thr)
    via = aggregate(frames, full.specs, census=census, fp_threshold=thr)
    for metric in ("iou3d", "error_2d", "azimuth"):
        assert via.ap(metric) == pytest.approx(direct.ap(metric), nan_ok=True)
    a, b = via.fp_rate("negative"), direct.fp_rate("negative")
    assert {k: v for k, v in a.items() if v == v} == pytest.approx({k: v for k, v in b.items() if v == v})
    assert via.fp_rate("positive") == pytest.approx(direct.fp_rate("positive"), nan_ok=True)


def test_eval_cli_min_score_table(helpers, tmp_path, capsys):
    gts, preds = _scene(helpers)
    write_jsonl(tmp_path / "gt.jsonl", gts)
    write_jsonl(tmp_path / "pred.jsonl", preds)
    args = ["eval", "--gt", str(tmp_path / "gt.jsonl"), "--pred", str(tmp_path / "pred.jsonl"),
            "--rescale", "none"]
    assert main(args + ["--min-score", "0", "--min-score", "0.45"]) == 0
    text = capsys.readouterr().out
    assert "| min score | mean AP @ 0.5 3D IoU |" in text
    rows = [r for r in text.splitlines() if r.startswith("| 0 |") or r.startswith("| 0.45 |")]
    assert len(rows) == 4  # the mean table, then the per-category table
    assert "| min score | cup | shoe |" in text
    # per category AP / FP per negative frame: a category's own threshold would give the same
    assert rows[2:] == ["| 0 | 1.000 / 1.000 | 1.000 / 1.000 |", "| 0.45 | 1.000 / 0.667 | 1.000 / 0.000 |"]
    assert rows[0].split("|")[4].strip() == "0.7333"  # every prediction: as without the flag
    # cups 0.5 / shoes 0.3, 0.1 gone: cup 2/3, shoe 0/2; the laptop (only ever predicted, at 0.2)
    # is no longer predicted at all, so it leaves the table, as in a run at that threshold
    assert rows[1].split("|")[4].strip() == "0.3333"
    assert "| FP / negative frame ↓ (score ≥ 0.45) |" in text  # the table is the last threshold's
    assert main(args + ["--min-score", "nan"]) == 2
    assert "--min-score: expected a finite number" in capsys.readouterr().err
