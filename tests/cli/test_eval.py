"""``catpose eval`` and ``catpose demo`` smoke tests on the bundled example."""

from __future__ import annotations

import csv
import json

import pytest

from catpose.cli import main
from catpose.cli.demo import run_demo
from catpose.evaluation.examples import EXAMPLE_GT, EXAMPLE_PRED


def test_eval_cli_writes_report(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["eval", "--gt", str(EXAMPLE_GT), "--pred", str(EXAMPLE_PRED), "--out", str(out)])
    assert rc == 0
    text = capsys.readouterr().out
    assert "| Metric (ranked AP) | bottle* | chair | cup* | shoe | Mean |" in text
    assert "AP @ 0.5 3D IoU" in text and "official AP @ 0.5 3D IoU:" in text
    for name in ("metrics.md", "metrics.csv", "metrics.json", "per_frame.jsonl", "ap_curves.png"):
        assert (out / name).stat().st_size > 0, name
    data = json.loads((out / "metrics.json").read_text())
    assert set(data["categories"]) == {"bottle", "chair", "cup", "shoe"}
    curve = data["categories"]["shoe"]["ap"]["iou3d"]
    assert len(curve["ranked"]) == 21 and len(curve["official"]) == 21
    assert data["headline"]["ranked"]["ap_iou3d_0.5"]["shoe"] == pytest.approx(curve["ranked"][10])
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert [r["category"] for r in rows] == ["bottle", "chair", "cup", "shoe", "mean"]
    assert (out / "ap_curves.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    # re-scoring the per-frame file gives the same table
    rc = main(["eval", "--rescore", str(out / "per_frame.jsonl")])
    assert rc == 0
    again = capsys.readouterr().out
    assert again.splitlines()[:6] == text.splitlines()[:6]
    # ... and states the evaluated run's settings (from the metrics.json beside the file)
    assert "rescale: auto" in text and "rescale: auto" in again and "rescale: ?" not in again
    (out / "metrics.json").write_text("not json")
    assert main(["eval", "--rescore", str(out / "per_frame.jsonl")]) == 0
    assert "rescale: ?" in capsys.readouterr().out  # unknown, said so, not guessed

    # the official variant as the table's variant
    assert (
        main(["eval", "--gt", str(EXAMPLE_GT), "--pred", str(EXAMPLE_PRED), "--ap", "official"])
        == 0
    )
    assert "| Metric (official AP) |" in capsys.readouterr().out


def test_eval_cli_error_budget(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["eval", "--gt", str(EXAMPLE_GT), "--pred", str(EXAMPLE_PRED)]
    assert main([*args, "--budget", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    table = text.split("error budget")[1]
    assert "| oracle (AP @ iou3d headline, ranked) | bottle | chair | cup | shoe | Mean |" in table
    rows = {line.split("|")[1].strip(): line for line in table.splitlines() if line.startswith("| ")}
    assert {"as predicted", "rotation", "depth", "rotation+shape", "all"} <= set(rows)
    assert rows["all"].rstrip().endswith("| 1.0000 |")  # every matched box is the ground truth's
    assert (out / "budget.md").read_text().startswith("| oracle")
    assert main([*args, "--budget", "rotation,shape+depth"]) == 0
    rows = [ln for ln in capsys.readouterr().out.split("error budget")[1].splitlines() if ln.startswith("| ")]
    assert [r.split("|")[1].strip() for r in rows[1:]] == ["as predicted", "rotation", "shape+depth"]
    assert main([*args, "--budget", "rotation,scale"]) == 2
    assert "--budget: oracle 'scale'" in capsys.readouterr().err
    assert main([*args, "--budget", "--min-score", "0.5"]) == 2
    assert main(["eval", "--rescore", str(out / "per_frame.jsonl"), "--budget"]) == 2
    assert "per-frame file has no boxes" in capsys.readouterr().err


def test_eval_cli_bad_input_exits_2(tmp_path, capsys):
    bad = tmp_path / "pred.jsonl"
    bad.write_text('{"sequence_id": "a", "frame_id": 0, "objects": [{"category": "cup"}]}\n')
    assert main(["eval", "--gt", str(EXAMPLE_GT), "--pred", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:1: field 'objects[0].keypoints_2d': missing" in err
    assert main(["eval", "--gt", str(tmp_path / "missing.jsonl"), "--pred", str(bad)]) == 2
    assert "missing.jsonl" in capsys.readouterr().err
    assert main(["eval", "--gt", str(EXAMPLE_GT)]) == 2


def test_demo_runs(tmp_path, capsys):
    assert run_demo(tmp_path / "demo", estimator=False) == 0
    out = capsys.readouterr().out
    assert "Mean" in out and "AP @ 10° elevation" in out
    assert (tmp_path / "demo" / "evaluator" / "metrics.json").is_file()
