"""`catpose train` refuses, before anything is written, an unknown eval.metric and a --resume
whose model config differs from the run's (issue 11)."""

from __future__ import annotations

import pytest
import torch

from catpose.cli import main
from catpose.config import config_from_dict, eval_metric_names, save_config

MODEL = {"categories": ["cup", "mug", "shoe"], "backbone": "mobilenetv3_small_100", "neck": "fpn",
         "deform": False, "neck_channels": 16, "head_conv": 16, "gru": False, "input_size": [64, 96]}


def _cfg(tmp_path, **model):
    return config_from_dict({
        "name": "r", "data": {"workers": 0}, "model": {**MODEL, **model},
        "train": {"batch_size": 2, "max_steps": 1, "run_root": str(tmp_path), "tensorboard": False},
        "eval": {"every_min": 0},
    })


def test_unknown_eval_metric_is_refused_at_load_with_a_suggestion(tmp_path, capsys):
    save_config(_cfg(tmp_path), tmp_path / "c.yaml")
    rc = main(["train", "--config", str(tmp_path / "c.yaml"), "eval.metric=ap_iou5", "--print-config"])
    assert rc == 2
    err = capsys.readouterr().err
    assert "eval.metric: unknown metric 'ap_iou5'; did you mean 'ap_iou50'?" in err
    assert "ap_iou50_cup, ap_iou50_shoe" in err and "ap_iou50_mug" not in err  # reported categories
    assert main(["train", "--config", str(tmp_path / "c.yaml"), "eval.metric=ap_iou50_shoe",
                 "--print-config"]) == 0


def test_eval_metric_names_are_what_validation_reports(painted_like):
    from catpose.engine.validation import evaluate_model
    from catpose.models.centerpose import build_model

    cfg = _cfg(painted_like.tmp)
    torch.manual_seed(0)
    metrics = evaluate_model(build_model(cfg.model).eval(), cfg, painted_like.frames, torch.device("cpu"))
    assert set(eval_metric_names(cfg.model)) <= set(metrics)


@pytest.fixture
def painted_like(tmp_path):
    from types import SimpleNamespace

    from catpose.data.fixtures import make_fixture_samples

    frames = make_fixture_samples(2, 2, seed=0, size=(64, 96), categories=["cup", "shoe"])
    assert {o.category for f in frames for o in f.objects} == {"cup", "shoe"}
    return SimpleNamespace(tmp=tmp_path, frames=frames)


def test_resume_with_another_architecture_touches_nothing(tmp_path, capsys):
    from catpose.models.centerpose import build_model
    from catpose.models.checkpoint import save_checkpoint

    run = tmp_path / "r"
    run.mkdir()
    cfg = _cfg(tmp_path)
    save_config(cfg, run / "config.yaml")
    save_checkpoint(run / "last.pt", build_model(cfg.model), cfg, step=1)
    before = {p.name: p.read_bytes() for p in run.iterdir()}
    changed = _cfg(tmp_path, backbone="resnet18", head_conv=32)
    save_config(changed, tmp_path / "changed.yaml")
    assert main(["train", "--config", str(tmp_path / "changed.yaml"), "--resume"]) == 2
    err = capsys.readouterr().err
    assert "model.backbone: run has 'mobilenetv3_small_100', config has 'resnet18'" in err
    assert "model.head_conv: run has 16, config has 32" in err and len(err.strip().splitlines()) == 1
    assert {p.name: p.read_bytes() for p in run.iterdir()} == before  # config.yaml not rewritten


def test_resume_without_a_checkpoint_touches_nothing(tmp_path, capsys):
    save_config(_cfg(tmp_path), tmp_path / "c.yaml")
    assert main(["train", "--config", str(tmp_path / "c.yaml"), "--resume"]) == 2
    assert "--resume: no checkpoint" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_validation_reports_false_positives_per_negative_frame(tmp_path):
    from catpose.data.fixtures import make_fixture_samples
    from catpose.engine.validation import evaluate_model
    from catpose.models.centerpose import build_model

    cfg = _cfg(tmp_path)
    cups = make_fixture_samples(1, 2, seed=1, size=(64, 96), categories=["cup"])
    shoes = make_fixture_samples(1, 3, seed=2, size=(64, 96), categories=["shoe"])
    torch.manual_seed(0)
    m = evaluate_model(build_model(cfg.model).eval(), cfg, cups + shoes, torch.device("cpu"))
    per_cat = {k[len("fp_neg_"):]: v for k, v in m.items() if k.startswith("fp_neg_")}
    assert set(per_cat) == {"cup", "shoe"}  # each has frames without it (the mug channel reports as cup)
    assert all(v >= 0 for v in per_cat.values())
    assert m["fp_neg"] == pytest.approx(sum(per_cat.values()) / 2)
