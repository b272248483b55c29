"""`catpose val`: a checkpoint scored on an Objectron-format shard, with an ablation table."""

from __future__ import annotations

import json
import os

import pytest
import torch

from catpose.cli import main


@pytest.fixture(scope="module")
def tiny_ckpt(tmp_path_factory):
    from catpose.config import config_from_dict
    from catpose.models.centerpose import build_model
    from catpose.models.checkpoint import save_checkpoint

    torch.manual_seed(0)
    torch.set_num_threads(1)
    cfg = config_from_dict({"model": {
        "backbone": "mobilenetv3_small_100", "neck": "fpn", "deform": False, "neck_channels": 16,
        "head_conv": 16, "gru": False, "input_size": [64, 96], "categories": ["cup", "shoe"],
    }})
    model = build_model(cfg.model).eval()
    path = tmp_path_factory.mktemp("ckpt") / "tiny.pt"
    save_checkpoint(path, model, cfg, step=0)
    return path


def test_val_writes_reports_and_ablation(tiny_ckpt, cup_shoe_shard, tmp_path, capsys):
    out = tmp_path / "val"
    rc = main(["val", "--weights", str(tiny_ckpt), "--data", str(cup_shoe_shard), "--out", str(out),
               "--strategy", "displacement,heatmap", "--dims", "predicted,lifting",
               "--threshold", "0.0"])
    assert rc == 0
    gt = (out / "gt.jsonl").read_text().splitlines()
    assert len(gt) == 4 and len(json.loads(gt[0])["objects"]) == 2
    for name in ("displacement", "heatmap", "displacement+lifting", "heatmap+lifting"):
        preds = [json.loads(line) for line in (out / f"pred_{name}.jsonl").read_text().splitlines()]
        assert len(preds) == 4
        if "lifting" not in name:  # random weights: lifting may find no valid box
            assert sum(len(p["objects"]) for p in preds) > 0  # threshold 0 → detections
        assert (out / name / "metrics.json").is_file()
    table = (out / "ablation.md").read_text()
    assert "| heatmap+lifting |" in table and "| cup | shoe | Mean |" in table
    assert "AP @ 0.5 3D IoU" in capsys.readouterr().out


def test_val_bad_arguments(tiny_ckpt, cup_shoe_shard, tmp_path, capsys):
    assert main(["val", "--weights", str(tiny_ckpt), "--data", str(cup_shoe_shard), "--out", str(tmp_path),
                 "--strategy", "nearest"]) == 2
    assert "unknown 'nearest'" in capsys.readouterr().err
    assert main(["val", "--weights", str(tiny_ckpt), "--data", str(tmp_path / "nope"),
                 "--out", str(tmp_path)]) == 2
    assert "no such file or folder" in capsys.readouterr().err
    assert main(["val", "--weights", str(tmp_path / "missing.pt"), "--data", str(cup_shoe_shard),
                 "--out", str(tmp_path)]) == 2


def test_val_decode_overrides(tiny_ckpt, cup_shoe_shard, tmp_path, capsys):
    args = ["val", "--weights", str(tiny_ckpt), "--data", str(cup_shoe_shard)]
    assert main([*args, "--out", str(tmp_path / "a"), "--decode", "cross_category_nms=true",
                 "--decode", "hm_threshold=0.2"]) == 0
    capsys.readouterr()
    assert main([*args, "--out", str(tmp_path / "b"), "--decode", "cross_nms=true"]) == 2
    assert "did you mean 'cross_category_nms'" in capsys.readouterr().err
    assert main([*args, "--out", str(tmp_path / "c"), "--decode", "cross_category_nms"]) == 2
    assert "expected KEY=VALUE" in capsys.readouterr().err
    assert main([*args, "--out", str(tmp_path / "d"), "--decode", "corner_spread={bike: [1"]) == 2
    assert "--decode 'corner_spread={bike: [1': not a YAML value" in capsys.readouterr().err
    assert not any((tmp_path / n).exists() for n in "bcd")


def test_val_threads_option(tiny_ckpt, cup_shoe_shard, tmp_path, capsys, monkeypatch):
    """--threads sets PyTorch's and onnxruntime's thread counts; a negative count is refused."""
    before = torch.get_num_threads()
    monkeypatch.delenv("CATPOSE_ORT_THREADS", raising=False)
    try:
        rc = main(["val", "--weights", str(tiny_ckpt), "--data", str(cup_shoe_shard), "--out",
                   str(tmp_path / "a"), "--threads", "1", "--max-frames", "2"])
        assert rc == 0 and torch.get_num_threads() == 1
        assert os.environ["CATPOSE_ORT_THREADS"] == "1"
        capsys.readouterr()
        rc = main(["val", "--weights", str(tiny_ckpt), "--data", str(cup_shoe_shard), "--out",
                   str(tmp_path / "b"), "--threads", "-2"])
        assert rc == 2
        assert "--threads: expected 0 (the default) or a positive number, got -2" in capsys.readouterr().err
        assert not (tmp_path / "b" / "gt.jsonl").exists()
    finally:
        torch.set_num_threads(before)
