"""The moving average of the weights: its arithmetic, and a run that keeps, resumes and saves it."""

from __future__ import annotations

import csv

import pytest
import torch

from catpose.engine.ema import ModelEMA
from catpose.engine.logs import CsvLog
from catpose.engine.train import train
from catpose.models import load_checkpoint
from tests.engine.test_train import _cfg

torch.set_num_threads(2)


def test_ema_follows_the_weights_with_warmup_and_copies_integer_buffers():
    net = torch.nn.Sequential(torch.nn.Linear(3, 2), torch.nn.BatchNorm1d(2))
    ema = ModelEMA(net, decay=0.5)
    start = net[0].weight.detach().clone()
    assert not any(p.requires_grad for p in ema.module.parameters()) and not ema.module.training
    with torch.no_grad():
        net[0].weight.add_(1.0)
    net[1].num_batches_tracked.fill_(7)
    assert ema.current_decay() == pytest.approx(0.1)  # warm-up: (1 + 0) / (10 + 0)
    ema.update(net)
    torch.testing.assert_close(ema.module[0].weight, start + 0.9)
    assert int(ema.module[1].num_batches_tracked) == 7
    for _ in range(30):
        ema.update(net)
    assert ema.current_decay() == 0.5  # the warm-up has reached the configured decay
    torch.testing.assert_close(ema.module[0].weight, start + 1.0)
    other = ModelEMA(net, decay=0.5)
    other.load_state_dict(ema.state_dict())
    assert other.updates == 31
    torch.testing.assert_close(other.module[0].weight, ema.module[0].weight)
    with pytest.raises(ValueError, match="train.ema_decay"):
        ModelEMA(net, decay=1.0)


def test_ema_decay_is_validated():
    with pytest.raises(ValueError, match="ema_decay"):
        _cfg("/tmp", ema_decay=1.5)


def test_run_with_ema_saves_average_and_raw_weights_and_resumes_the_average(painted, tmp_path):
    frames = painted(8, size=(72, 96))
    cfg = _cfg(tmp_path, ema_decay=0.9, snapshot_min=[0.0])
    train(cfg, train_frames=frames, val_frames=frames[:2])
    run = tmp_path / "t"
    _, _, last = load_checkpoint(run / "last.pt")
    assert last["ema"]["updates"] == 3
    avg, raw = (torch.load(run / n, weights_only=True)["model"] for n in ("model.pt", "model_raw.pt"))
    trained = torch.load(run / "last.pt", weights_only=True)["model"]
    key = next(k for k, v in trained.items() if v.is_floating_point() and v.ndim > 1)
    assert torch.equal(raw[key], trained[key]) and not torch.equal(avg[key], raw[key])
    assert torch.equal(avg[key], last["ema"]["weights"][key])
    assert (run / "snap_000min.pt").exists() and (run / "snap_000min_raw.pt").exists()
    assert (run / "best.pt").exists()
    more = _cfg(tmp_path, ema_decay=0.9, max_steps=5, snapshot_min=[0.0])
    train(more, resume=True, train_frames=frames)
    _, _, last = load_checkpoint(run / "last.pt")
    assert last["ema"]["updates"] == 5  # the average went on from where it was


def test_resume_drops_log_rows_after_the_checkpoint(tmp_path):
    path = tmp_path / "train_log.csv"
    log = CsvLog(path)
    for step in (10, 20, 30, 40):
        log.write({"step": step, "loss": 1.0 / step})
    assert CsvLog(path).drop_after_step(20) == 2
    rows = list(csv.DictReader(path.open()))
    assert [int(r["step"]) for r in rows] == [10, 20] and list(rows[0]) == ["step", "loss"]
    assert CsvLog(path).drop_after_step(20) == 0 and CsvLog(tmp_path / "none.csv").drop_after_step(1) == 0
    assert not list(tmp_path.glob(".*.tmp"))
