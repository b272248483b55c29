"""`catpose demo`'s estimator part on a tiny random-init checkpoint (the bundled one is tested
by `make demo`)."""

from __future__ import annotations

import json

import torch

from catpose.cli.demo import run_estimator_demo


def test_estimator_demo_writes_overlays_predictions_and_report(tmp_path, capsys):
    from catpose.config import config_from_dict
    from catpose.models.centerpose import build_model
    from catpose.models.checkpoint import save_checkpoint

    torch.manual_seed(0)
    torch.set_num_threads(1)
    cfg = config_from_dict({"model": {
        "backbone": "mobilenetv3_small_100", "neck": "fpn", "deform": False, "neck_channels": 16,
        "head_conv": 16, "gru": False, "input_size": [64, 96], "categories": ["cup", "shoe"],
    }})
    weights = tmp_path / "tiny.pt"
    save_checkpoint(weights, build_model(cfg.model).eval(), cfg, step=0)
    out = tmp_path / "demo"
    assert run_estimator_demo(out, videos_per_category=1, frames=2, weights=weights) == 0
    assert len(list((out / "overlays").glob("*.png"))) == 4
    assert (out / "contact_sheet.png").is_file() and (out / "metrics.json").is_file()
    gt = [json.loads(line) for line in (out / "gt.jsonl").read_text().splitlines()]
    assert {o["category"] for g in gt for o in g["objects"]} == {"cup", "shoe"}
    assert "AP @ 0.5 3D IoU" in capsys.readouterr().out


def test_estimator_demo_without_weights_is_skipped(tmp_path, capsys):
    assert run_estimator_demo(tmp_path, weights=tmp_path / "missing.pt") == 0
    assert "skipping the estimator demo" in capsys.readouterr().out
