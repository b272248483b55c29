"""The training loop runs, logs, checkpoints and resumes; the CLI wires it."""

from __future__ import annotations

import csv
import dataclasses

import pytest
import torch

from catpose.cli import main
from catpose.config import config_from_dict, save_config
from catpose.engine.optim import lr_factor
from catpose.engine.train import train
from catpose.models import load_checkpoint

torch.set_num_threads(2)


def _cfg(tmp_path, **train_opts):
    return config_from_dict({
        "name": "t",
        "data": {"workers": 0},
        "model": {"categories": ["cup", "shoe"], "backbone": "resnet18", "max_stride": 16,
                  "deform": False, "head_conv": 32, "gru": True, "input_size": [64, 96]},
        "train": {"batch_size": 4, "max_steps": 3, "optimizer": "adamw", "lr": 1e-3,
                  "schedule": "cosine", "run_root": str(tmp_path), "log_every": 1,
                  "tensorboard": False, **train_opts},
        "eval": {"every_min": 0},
    })  # fmt: skip


def test_train_resume_and_outputs(painted, tmp_path):
    frames = painted(8, size=(72, 96))
    cfg = _cfg(tmp_path, snapshot_min=[0.0, 1000.0])
    r = train(cfg, train_frames=frames, val_frames=frames[:2])
    run = tmp_path / "t"
    assert [p.name for p in run.glob("snap_*.pt")] == ["snap_000min.pt"]  # 1000 min not reached
    snap_mtime = (run / "snap_000min.pt").stat().st_mtime_ns
    assert "optimizer" not in torch.load(run / "snap_000min.pt", weights_only=True)
    assert r.steps == 3 and (run / "last.pt").exists() and (run / "config.yaml").exists()
    assert (run / "model.pt").exists() and "optimizer" not in torch.load(run / "model.pt", weights_only=True)
    assert (run / "best.pt").exists() or "ap_iou50" in r.metrics
    rows = list(csv.DictReader((run / "train_log.csv").open()))
    assert [int(x["step"]) for x in rows] == [1, 2, 3] and float(rows[0]["loss"]) > 0
    assert "hps" in rows[0] and "img_per_s" in rows[0]
    val = list(csv.DictReader((run / "val_log.csv").open()))
    assert val and "ap_iou50" in val[-1]
    model, cfg2, extra = load_checkpoint(run / "last.pt")
    assert cfg2 == cfg and extra["step"] == 3 and "optimizer" in extra
    with pytest.raises(ValueError, match="--resume"):
        train(cfg, train_frames=frames)
    more = _cfg(tmp_path, max_steps=5, snapshot_min=[0.0, 1000.0])
    r2 = train(more, resume=True, train_frames=frames)
    assert r2.steps == 5
    assert (run / "snap_000min.pt").stat().st_mtime_ns == snap_mtime  # kept, not rewritten
    rows = list(csv.DictReader((run / "train_log.csv").open()))
    assert [int(x["step"]) for x in rows] == [1, 2, 3, 4, 5]
    assert not list(run.glob("*.tmp"))


def test_lr_schedule_warmup_and_cosine(tmp_path):
    from types import SimpleNamespace

    cfg = _cfg(tmp_path, max_steps=100, warmup_steps=10)
    assert lr_factor(cfg, SimpleNamespace(step=0, epoch=0, train_time_s=0, steps_per_epoch=10)) == pytest.approx(0.1)
    assert lr_factor(cfg, SimpleNamespace(step=50, epoch=0, train_time_s=0, steps_per_epoch=10)) == pytest.approx(0.505)
    assert lr_factor(cfg, SimpleNamespace(step=100, epoch=0, train_time_s=0, steps_per_epoch=10)) == pytest.approx(0.01)
    step_cfg = config_from_dict({"train": {"schedule": "step", "lr_steps": [2, 4]}})
    assert lr_factor(step_cfg, SimpleNamespace(step=0, epoch=3, train_time_s=0, steps_per_epoch=1)) == pytest.approx(0.1)


def test_cli_train_errors_and_print(tmp_path, capsys):
    cfg = _cfg(tmp_path)
    save_config(cfg, tmp_path / "c.yaml")
    assert main(["train", "--config", str(tmp_path / "c.yaml"), "--print-config"]) == 0
    assert '"backbone": "resnet18"' in capsys.readouterr().out
    assert main(["train", "--config", str(tmp_path / "c.yaml"), "model.hedas=[hm]"]) == 2
    assert "did you mean 'heads'" in capsys.readouterr().err
    assert main(["train", "--config", str(tmp_path / "c.yaml"), "data.train=[/nonexistent/x]"]) == 2
    assert "not found" in capsys.readouterr().err


def test_sigterm_to_the_process_group_stops_gracefully(tmp_path):
    """A kill of the whole group (DataLoader worker included) finishes the step and checkpoints."""
    from catpose.config import config_to_dict
    from catpose.data.fixtures import make_fixture_samples
    from catpose.data.objectron_records import write_example_shard
    from tests.procs import sigterm_group_after

    write_example_shard(tmp_path / "train.tfrecord", make_fixture_samples(8, 1, size=(72, 96)))
    cfg = _cfg(tmp_path, max_steps=100000, num_threads=1, checkpoint_every_min=0)
    d = config_to_dict(cfg)
    d["data"].update(train=[str(tmp_path / "train.tfrecord")], workers=1)
    cfg = config_from_dict(d)
    save_config(cfg, tmp_path / "c.yaml")
    rc, err = sigterm_group_after(["train", "--config", str(tmp_path / "c.yaml")], tmp_path / "t" / "train_log.csv")
    assert rc == 0, err
    _, _, extra = load_checkpoint(tmp_path / "t" / "last.pt")
    assert extra["step"] >= 2


def test_snapshot_minutes_behind_a_resume_are_dropped():
    from catpose.engine.hooks import SnapshotHook

    assert SnapshotHook([30, 15, 60]).pending == [15.0, 30.0, 60.0]
    assert SnapshotHook([15, 30, 60], start_s=17 * 60).pending == [30.0, 60.0]


def test_init_from_copies_matching_tensors_and_refuses_another_backbone(painted, tmp_path):
    from catpose.engine.train import init_model_from
    from catpose.models import build_model
    from catpose.models.checkpoint import save_checkpoint

    cfg = _cfg(tmp_path)
    src = build_model(cfg.model)
    save_checkpoint(tmp_path / "src.pt", src, cfg)
    three = _cfg(tmp_path, init_from=str(tmp_path / "src.pt"))
    three = dataclasses.replace(three, model=dataclasses.replace(three.model, categories=("cup", "shoe", "bottle")))
    dst = build_model(three.model)
    before = {k: v.clone() for k, v in dst.state_dict().items()}
    loaded, skipped = init_model_from(dst, str(tmp_path / "src.pt"))
    s, d = src.state_dict(), dst.state_dict()
    assert all(torch.equal(d[k], s[k]) for k in loaded) and any(k.startswith("backbone.") for k in loaded)
    # the centre heatmap's last layer has 3 channels here, 2 in the checkpoint: kept as initialised
    assert skipped and all(k.startswith("heads.hm.") for k in skipped)
    assert all(torch.equal(d[k], before[k]) for k in skipped)
    deeper = build_model(dataclasses.replace(cfg.model, max_stride=32))
    with pytest.raises(ValueError, match=r"train.init_from: .*src.pt: backbone tensor .* missing"):
        init_model_from(deeper, str(tmp_path / "src.pt"))
    with pytest.raises(ValueError, match="train.init_from: .*no such file"):
        init_model_from(dst, str(tmp_path / "nope.pt"))
    # a run warm-started from it trains and records where it started in its config
    frames = painted(4, size=(72, 96))
    r = train(dataclasses.replace(three, name="warm", train=dataclasses.replace(three.train, max_steps=1)),
              train_frames=frames)
    _, saved, _ = load_checkpoint(r.run_dir / "last.pt")
    assert r.steps == 1 and saved.train.init_from == str(tmp_path / "src.pt")


def test_a_time_budget_bar_stays_within_its_total():
    """The last step of a time budget ends past it; the bar must not overshoot (tqdm warns)."""
    import types
    import warnings

    from catpose.engine.distributed import DistInfo
    from catpose.engine.logs import StepLogger

    cfg = config_from_dict({"train": {"time_budget_min": 1.0, "max_steps": 0, "log_every": 1000}})
    state = types.SimpleNamespace(cfg=cfg, train_time_s=0.0, step=0, images=0, epoch=0, wall_time_s=0.0,
                                  dist=DistInfo(), device=torch.device("cpu"))
    logger = StepLogger(state, None, types.SimpleNamespace(scalars=lambda *a: None), 10)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for _ in range(3):
            logger.record(2, 25.0, 1.0, {}, 1e-3, 0.0)  # 75 s of a 60-s budget
        logger.bar.refresh()
    assert logger.bar.n == pytest.approx(1.0) and state.train_time_s == pytest.approx(75.0)
    logger.close()


def test_trainable_refits_one_head_and_leaves_the_rest_exactly(painted, tmp_path):
    """``train.trainable: [heads.scale]`` changes the scale head's weights only: every other
    tensor, BatchNorm running statistics included, is bit-identical after training; the relative
    scale loss trains too; a name the model lacks is refused with its parts."""
    from catpose.engine.partial import restrict_training
    from catpose.models import build_model
    from catpose.models.checkpoint import save_checkpoint

    cfg = _cfg(tmp_path)
    save_checkpoint(tmp_path / "src.pt", build_model(cfg.model), cfg)
    start = load_checkpoint(tmp_path / "src.pt")[0].state_dict()
    frames = painted(8, size=(72, 96))
    for loss in ("l1", "relative"):
        run = _cfg(tmp_path, init_from=str(tmp_path / "src.pt"), trainable=["heads.scale"], scale_loss=loss)
        r = train(dataclasses.replace(run, name=f"refit_{loss}"), train_frames=frames)
        after = load_checkpoint(r.run_dir / "last.pt")[0].state_dict()
        changed = {k for k in start if not torch.equal(start[k], after[k])}
        assert changed and all(k.startswith("heads.scale.") for k in changed), sorted(changed)[:5]
        assert any("running_mean" in k for k in start)  # there were BatchNorm statistics to keep
    with pytest.raises(ValueError, match=r"train.trainable: the model has no parameters under \['heads.depth'\]; its parts: .*heads.scale"):
        restrict_training(build_model(cfg.model), ["heads.depth"])
    # train() refuses it before reading any frame (this config has no data.train: were the check
    # after loading, the error would be about the data)
    with pytest.raises(ValueError, match=r"train.trainable: .*heads.depth"):
        train(_cfg(tmp_path, trainable=["heads.depth"]))
    with pytest.raises(ValueError, match="train.scale_loss: expected l1 or relative"):
        _cfg(tmp_path, scale_loss="log")


def test_frames_held_encoded_train_the_same_weights(painted, tmp_path):
    """``data.frames: encoded`` (records in memory, decoded per read) trains bit-identical weights
    to ``decoded`` from the same shards and seed."""
    from catpose.data import write_example_shard

    shard = tmp_path / "cup_train-00000-of-00001"
    write_example_shard(shard, painted(8, size=(72, 96)), image_format="png")
    weights = {}
    for hold in ("decoded", "encoded"):
        cfg = _cfg(tmp_path, max_steps=2)
        cfg = dataclasses.replace(cfg, name=f"hold_{hold}",
                                  data=dataclasses.replace(cfg.data, train=(str(shard),), frames=hold))
        weights[hold] = load_checkpoint(train(cfg).run_dir / "model.pt")[0].state_dict()
    assert all(torch.equal(weights["decoded"][k], v) for k, v in weights["encoded"].items())
