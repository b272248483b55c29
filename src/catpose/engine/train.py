"""The training loop: a plain loop with a few hooks, resumable, logged to CSV/TensorBoard.

``train(cfg, resume=False)`` writes ``runs/<name>/``::

    config.yaml      the resolved config
    train_log.csv    step, epoch, train_min, wall_min, images, lr, img_per_s, loss and its terms
    val_log.csv      validation AP (3D IoU ≥ 0.5 etc.) at every validation
    last.pt          full training state (atomic; every ``checkpoint_every_min`` and at the end)
    best.pt          weights only, best ``eval.metric`` so far (float16 if ``train.save_half``)
    model.pt         weights only, the final model (float16 if ``train.save_half``)
    snap_NNNmin.pt   weights only, at each ``train.snapshot_min`` minute of training time
    tb/              TensorBoard events (if tensorboard is installed and enabled)

Time is counted as *training time* (validation and checkpointing excluded), saved in the
checkpoint, so the time budget, the cosine schedule and the validation interval survive a
kill + ``--resume``; at most the last checkpoint interval is lost.
"""

from __future__ import annotations

import csv
import logging
import math
import signal
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import torch
from torch.utils.data import DataLoader

from catpose.config import ExperimentConfig, save_config
from catpose.engine.checkpoint import BEST, FINAL, LAST, load_training_state, save_training_state
from catpose.engine.datasets import TrainingDataset, load_frames
from catpose.engine.distributed import DistInfo, all_reduce_mean, init_distributed, shutdown
from catpose.engine.losses import centerpose_loss
from catpose.models import build_model
from catpose.models.checkpoint import _unwrap, save_checkpoint

log = logging.getLogger(__name__)


@dataclass
class LoopState:
    """Mutable state of one run (what hooks see)."""

    cfg: ExperimentConfig
    model: torch.nn.Module
    optimizer: torch.optim.Optimizer
    scaler: Any
    device: torch.device
    dist: DistInfo
    run_dir: Path
    steps_per_epoch: int
    step: int = 0
    epoch: int = 0
    images: int = 0
    train_time_s: float = 0.0
    wall_time_s: float = 0.0
    best_metric: float = -math.inf
    last_metrics: dict = field(default_factory=dict)
    stop: bool = False

    def snapshot(self) -> dict:
        return {
            "step": self.step, "epoch": self.epoch, "images": self.images,
            "train_time_s": self.train_time_s, "wall_time_s": self.wall_time_s,
            "best_metric": self.best_metric, "metrics": dict(self.last_metrics),
        }  # fmt: skip


class Hook(Protocol):
    def after_step(self, state: LoopState) -> None: ...
    def after_epoch(self, state: LoopState) -> None: ...


# ------------------------------------------------------------------------------------------
# Logging


class CsvLog:
    """Append rows to a CSV whose header is fixed by the first row written (or the file)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.fields: list[str] | None = None
        if path.exists() and path.stat().st_size > 0:
            with path.open() as f:
                self.fields = next(csv.reader(f), None)

    def write(self, row: dict) -> None:
        new = self.fields is None
        if new:
            self.fields = list(row)
        with self.path.open("a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=self.fields, extrasaction="ignore")
            if new:
                w.writeheader()
            w.writerow({k: _fmt(row.get(k, "")) for k in self.fields})


def _fmt(v):
    return f"{v:.6g}" if isinstance(v, float) else v


class _TensorBoard:
    def __init__(self, path: Path, enabled: bool) -> None:
        self.writer = None
        if enabled:
            try:
                from torch.utils.tensorboard import SummaryWriter

                self.writer = SummaryWriter(str(path))
            except Exception as exc:  # tensorboard missing or broken
                log.warning("TensorBoard disabled (%s)", exc)

    def scalars(self, prefix: str, values: dict, step: int) -> None:
        if self.writer is None:
            return
        for k, v in values.items():
            if isinstance(v, (int, float)) and math.isfinite(v):
                self.writer.add_scalar(f"{prefix}/{k}", v, step)
        self.writer.flush()

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()


# ------------------------------------------------------------------------------------------
# Optimisation


def make_optimizer(cfg: ExperimentConfig, model: torch.nn.Module) -> torch.optim.Optimizer:
    t = cfg.train
    decay, no_decay = [], []
    for p in model.parameters():
        if p.requires_grad:
            (no_decay if p.ndim <= 1 else decay).append(p)
    groups = [{"params": decay, "weight_decay": t.weight_decay}, {"params": no_decay, "weight_decay": 0.0}]
    if t.optimizer == "adam":
        return torch.optim.Adam(groups, lr=t.lr)
    if t.optimizer == "adamw":
        return torch.optim.AdamW(groups, lr=t.lr)
    return torch.optim.SGD(groups, lr=t.lr, momentum=0.9, nesterov=True)


def lr_factor(cfg: ExperimentConfig, state: LoopState) -> float:
    """Learning-rate multiplier for the current step (warmup × schedule)."""
    t = cfg.train
    f = 1.0
    if t.warmup_steps > 0:
        f *= min(1.0, (state.step + 1) / t.warmup_steps)
    if t.schedule == "step":
        f *= 0.1 ** sum(state.epoch >= e for e in t.lr_steps)
    elif t.schedule == "cosine":
        if t.max_steps > 0:
            p = state.step / t.max_steps
        elif t.time_budget_min > 0:
            p = state.train_time_s / (60.0 * t.time_budget_min)
        else:
            p = (state.step / max(state.steps_per_epoch, 1)) / max(t.epochs, 1)
        p = min(max(p, 0.0), 1.0)
        f *= 0.01 + 0.99 * 0.5 * (1.0 + math.cos(math.pi * p))
    return f


def _to_device(batch: dict, device: torch.device, channels_last: bool) -> dict:
    out = {k: v.to(device, non_blocking=True) for k, v in batch.items()}
    if channels_last:
        out["image"] = out["image"].contiguous(memory_format=torch.channels_last)
    return out


# ------------------------------------------------------------------------------------------
# Hooks


class CheckpointHook:
    """Writes ``last.pt`` every ``checkpoint_every_min`` minutes of wall time (main rank)."""

    def __init__(self, every_min: float) -> None:
        self.every_s = 60.0 * every_min
        self.last = time.monotonic()

    def save(self, s: LoopState) -> None:
        if s.dist.is_main:
            save_training_state(s.run_dir, LAST, s.model, s.cfg, s.optimizer, s.scaler, **s.snapshot())
        self.last = time.monotonic()

    def after_step(self, s: LoopState) -> None:
        if self.every_s > 0 and time.monotonic() - self.last >= self.every_s:
            self.save(s)

    def after_epoch(self, s: LoopState) -> None:
        pass


class SnapshotHook:
    """Weights-only ``snap_NNNmin.pt`` when training time first reaches each of ``minutes``.

    For learning-speed tables: the snapshots are scored afterwards on a held-out split, so model
    selection (``best.pt``, on ``data.val``) never sees the test frames. Snapshots already on
    disk are not rewritten after a resume, and minutes already behind ``start_s`` (the training
    time a resumed run starts from) are dropped, so a snapshot is never taken late under an
    earlier minute's name.
    """

    def __init__(self, minutes, start_s: float = 0.0) -> None:
        self.pending = sorted(float(m) for m in minutes if 60.0 * float(m) >= start_s)

    @staticmethod
    def path(run_dir: Path, minute: float) -> Path:
        return run_dir / f"snap_{minute:03.0f}min.pt"

    def after_step(self, s: LoopState) -> None:
        while self.pending and s.train_time_s >= 60.0 * self.pending[0]:
            m = self.pending.pop(0)
            target = self.path(s.run_dir, m)
            if s.dist.is_main and not target.exists():
                save_checkpoint(target, s.model, s.cfg, half=s.cfg.train.save_half, **s.snapshot())
                log.info("snapshot %s at %.1f train min", target.name, s.train_time_s / 60)

    def after_epoch(self, s: LoopState) -> None:
        pass


class ValidationHook:
    """AP at 3D IoU ≥ 0.5 on validation frames with the project's predictor and evaluator.

    Runs every ``eval.every_min`` minutes of training time and/or every ``eval.every_epochs``
    epochs; skipped with a warning if ``catpose.inference`` / ``catpose.evaluation`` are not
    importable. Writes ``val_log.csv`` and ``best.pt`` (highest ``eval.metric``).
    """

    def __init__(self, frames, csv_log: CsvLog, tb: _TensorBoard) -> None:
        self.frames = frames
        self.csv = csv_log
        self.tb = tb
        self.next_at_s: float | None = None
        self.disabled = False
        self.last_step = -1

    def _due_time(self, s: LoopState) -> bool:
        every = 60.0 * s.cfg.eval.every_min
        if every <= 0:
            return False
        if self.next_at_s is None:
            self.next_at_s = (math.floor(s.train_time_s / every) + 1) * every
        if s.train_time_s >= self.next_at_s:
            self.next_at_s += every
            return True
        return False

    def after_step(self, s: LoopState) -> None:
        if self._due_time(s):
            self.run(s)

    def after_epoch(self, s: LoopState) -> None:
        e = s.cfg.eval.every_epochs
        if e > 0 and s.epoch % e == 0:
            self.run(s)

    def run(self, s: LoopState) -> dict | None:
        if self.disabled or not self.frames or not s.dist.is_main:
            return None
        self.last_step = s.step
        try:
            metrics = evaluate_model(_unwrap(s.model), s.cfg, self.frames, s.device)
        except ImportError as exc:
            log.warning("validation skipped: %s", exc)
            self.disabled = True
            return None
        finally:
            s.model.train()
        row = {"step": s.step, "epoch": s.epoch, "train_min": s.train_time_s / 60,
               "wall_min": s.wall_time_s / 60, "images": s.images, **metrics}
        self.csv.write(row)
        self.tb.scalars("val", metrics, s.step)
        s.last_metrics = metrics
        value = metrics.get(s.cfg.eval.metric, math.nan)
        log.info("validation at step %d (%.1f train min): %s", s.step, s.train_time_s / 60,
                 ", ".join(f"{k}={v:.4g}" for k, v in metrics.items() if isinstance(v, float)))
        if math.isfinite(value) and value > s.best_metric:
            s.best_metric = value
            save_checkpoint(s.run_dir / BEST, s.model, s.cfg, half=s.cfg.train.save_half,
                            **s.snapshot())  # weights only
        return metrics


def evaluate_model(model: torch.nn.Module, cfg: ExperimentConfig, frames, device) -> dict[str, float]:
    """Predict every frame and score with the Objectron evaluator.

    Returns ``ap_iou50`` (mean over categories), ``ap_iou50_<cat>``, ``ap_2d`` (2D error AP,
    CenterPose thresholds), ``ap_azimuth``, ``num_frames`` and ``mean_dets``.
    """
    from catpose.evaluation import formats
    from catpose.evaluation.evaluator import ObjectronEvaluator
    from catpose.inference.predictor import Predictor

    predictor = Predictor(model, cfg, device=device)
    ev = ObjectronEvaluator(symmetric=_symmetric_categories(cfg))
    ev.reset()
    n_det = 0
    for sample in frames:
        poses = predictor.predict(sample.image, sample.camera, plane=sample.plane)
        n_det += len(poses)
        ev.process(formats.frame_record_from_sample(sample), formats.frame_record_from_poses(sample, poses))
    res = ev.evaluate()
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
    out["num_frames"] = float(len(frames))
    out["mean_dets"] = n_det / max(len(frames), 1)
    return out


def _symmetric_categories(cfg: ExperimentConfig) -> tuple[str, ...]:
    from catpose.structures import SYMMETRIC_CATEGORIES

    return tuple(sorted(SYMMETRIC_CATEGORIES))


# ------------------------------------------------------------------------------------------
# The loop


@dataclass(frozen=True)
class TrainResult:
    run_dir: Path
    steps: int
    epochs: int
    train_time_s: float
    images_per_s: float
    final_loss: float
    metrics: dict


def _setup_device(cfg: ExperimentConfig, info: DistInfo) -> torch.device:
    if torch.cuda.is_available():
        return torch.device("cuda", info.local_rank)
    return torch.device("cpu")


@dataclass(frozen=True)
class _Precision:
    amp: bool
    dtype: torch.dtype
    channels_last: bool


#: Model keys that may change on ``--resume`` (they do not change the network or its weights).
_RESUMABLE_MODEL_KEYS = ("pretrained",)


def check_resume(cfg: ExperimentConfig, path: Path) -> None:
    """Refuse ``--resume`` of ``path`` (``run_dir/last.pt``) before anything is written when it
    is missing or was trained with another model config, naming each differing ``model.*`` key.

    Raises:
        FileNotFoundError: no checkpoint to resume.
        ValueError: the checkpoint's model config differs from ``cfg.model``.
    """
    from catpose.config import config_from_dict, config_to_dict
    from catpose.models.checkpoint import read_checkpoint

    if not path.is_file():
        raise FileNotFoundError(f"--resume: no checkpoint {path} (train without --resume to start "
                                f"this run)")
    saved = read_checkpoint(path).get("config", {}).get("model", {})
    try:  # defaults filled in for keys added since the run was started
        saved = config_to_dict(config_from_dict({"model": saved}).model)
    except ValueError:
        pass
    current = config_to_dict(cfg.model)
    diff = [k for k in sorted(set(saved) | set(current))
            if k not in _RESUMABLE_MODEL_KEYS and saved.get(k) != current.get(k)]
    if diff:
        changes = "; ".join(f"model.{k}: run has {saved.get(k)!r}, config has {current.get(k)!r}"
                            for k in diff)
        raise ValueError(f"--resume {path}: the model config differs from the run's ({changes}); "
                         f"resume with the run's model settings or start a new run with name=...")


def _prepare_run_dir(cfg: ExperimentConfig, info: DistInfo, resume: bool) -> Path:
    run_dir = cfg.run_dir
    if info.is_main:
        run_dir.mkdir(parents=True, exist_ok=True)
        if not resume and (run_dir / LAST).exists():
            raise ValueError(f"{run_dir / LAST} exists: pass --resume to continue it, or choose another name=")
        save_config(cfg, run_dir / "config.yaml")
    return run_dir


def _worker_ignores_sigterm(_worker_id: int) -> None:
    """DataLoader workers leave SIGTERM to the main process: a ``kill`` of the whole process
    group (a scheduler, ``pkill -f``) then stops training gracefully after the current step
    instead of failing on a dead worker."""
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


def _make_loader(cfg: ExperimentConfig, frames, info: DistInfo, device: torch.device):
    t = cfg.train
    if len(frames) < t.batch_size:
        raise ValueError(f"only {len(frames)} training frames for batch size {t.batch_size}")
    dataset = TrainingDataset(frames, cfg, train=True)
    sampler = None
    if info.enabled:
        from torch.utils.data.distributed import DistributedSampler

        sampler = DistributedSampler(dataset, info.world_size, info.rank, shuffle=True, seed=t.seed)
    loader = DataLoader(
        dataset, batch_size=t.batch_size, shuffle=sampler is None, sampler=sampler,
        num_workers=cfg.data.workers, drop_last=True, pin_memory=device.type == "cuda",
        persistent_workers=cfg.data.workers > 0,
        worker_init_fn=_worker_ignores_sigterm if cfg.data.workers > 0 else None,
    )  # fmt: skip
    return loader, sampler


def _restore(state: LoopState, path: Path) -> None:
    if not path.exists():
        raise FileNotFoundError(f"--resume: no checkpoint {path}")
    saved = load_training_state(path, state.model, state.optimizer, state.scaler, map_location=state.device)
    for k in ("step", "epoch", "images", "train_time_s", "wall_time_s", "best_metric"):
        setattr(state, k, saved.get(k, getattr(state, k)))
    state.last_metrics = saved.get("metrics") or {}
    log.info("resumed %s at step %d, epoch %d, %.1f training minutes", path, state.step,
             state.epoch, state.train_time_s / 60)


def _train_step(state: LoopState, batch: dict, prec: _Precision) -> tuple[float, dict, float]:
    """One optimisation step; returns (loss, loss terms, lr)."""
    cfg, t = state.cfg, state.cfg.train
    lr = t.lr * lr_factor(cfg, state)
    for g in state.optimizer.param_groups:
        g["lr"] = lr
    batch = _to_device(batch, state.device, prec.channels_last)
    with torch.autocast(state.device.type, dtype=prec.dtype, enabled=prec.amp):
        out = state.model(batch["image"])
    loss, terms = centerpose_loss(out, batch, t.loss_weights)
    state.optimizer.zero_grad(set_to_none=True)
    state.scaler.scale(loss).backward()
    if t.grad_clip > 0:
        state.scaler.unscale_(state.optimizer)
        torch.nn.utils.clip_grad_norm_(state.model.parameters(), t.grad_clip)
    state.scaler.step(state.optimizer)
    state.scaler.update()
    value = float(loss.detach())
    if not math.isfinite(value):
        raise FloatingPointError(f"loss is {value} at step {state.step}: {terms}")
    return value, terms, lr


def _stop_reached(state: LoopState) -> bool:
    """Stop condition; under DDP the ranks agree (any rank's time budget or SIGTERM stops all)."""
    t = state.cfg.train
    stop = (
        state.stop or state.epoch >= t.epochs
        or (t.max_steps > 0 and state.step >= t.max_steps)
        or (t.time_budget_min > 0 and state.train_time_s >= 60.0 * t.time_budget_min)
    )  # fmt: skip
    if state.dist.enabled:
        stop = all_reduce_mean(float(stop), state.dist, state.device) > 0
    return stop


class _StepLogger:
    """Per-step bookkeeping: counters, CSV/TensorBoard rows every ``log_every``, tqdm bar."""

    def __init__(self, state: LoopState, csv_log: CsvLog | None, tb: _TensorBoard, steps_per_epoch: int):
        t = state.cfg.train
        self.state, self.csv, self.tb = state, csv_log, tb
        self.by_time = t.time_budget_min > 0 and t.max_steps <= 0
        if self.by_time:  # progress in training minutes of the budget
            self.bar = _progress(t.time_budget_min, state.train_time_s / 60, state.dist.is_main, "min")
        else:
            total = t.max_steps if t.max_steps > 0 else t.epochs * steps_per_epoch
            self.bar = _progress(total, state.step, state.dist.is_main, "step")
        self.window_imgs, self.window_t, self.loss = 0, 0.0, math.nan

    def record(self, n: int, dt: float, loss: float, terms: dict, lr: float, wall0: float) -> None:
        s, t = self.state, self.state.cfg.train
        s.step += 1
        s.images += n
        s.train_time_s += dt
        s.wall_time_s = time.monotonic() - wall0
        self.window_imgs += n
        self.window_t += dt
        self.loss = loss
        if s.step % t.log_every == 0 or s.step == 1:
            self.loss = all_reduce_mean(loss, s.dist, s.device)
            row = {"step": s.step, "epoch": s.epoch, "train_min": s.train_time_s / 60,
                   "wall_min": s.wall_time_s / 60, "images": s.images, "lr": lr,
                   "img_per_s": self.window_imgs / max(self.window_t, 1e-9), "loss": self.loss, **terms}
            if self.csv is not None:
                self.csv.write(row)
            self.tb.scalars("train", {k: v for k, v in row.items() if k != "step"}, s.step)
            self.window_imgs, self.window_t = 0, 0.0
        if self.bar is not None:
            self.bar.update(dt / 60.0 if self.by_time else 1)
            self.bar.set_postfix({"loss": f"{self.loss:.3f}", "ep": s.epoch, "step": s.step}, refresh=False)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _run_epochs(state: LoopState, loader, sampler, prec: _Precision, hooks: list[Hook],
                logger: _StepLogger, wall0: float) -> None:
    state.model.train()
    while not _stop_reached(state):
        if sampler is not None:
            sampler.set_epoch(state.epoch)
        t0 = time.monotonic()
        for batch in loader:  # step time includes waiting for data, excludes hooks
            loss, terms, lr = _train_step(state, batch, prec)
            n = batch["image"].shape[0] * state.dist.world_size
            logger.record(n, time.monotonic() - t0, loss, terms, lr, wall0)
            for h in hooks:
                h.after_step(state)
            if _stop_reached(state):
                return
            t0 = time.monotonic()
        state.epoch += 1
        for h in hooks:
            h.after_epoch(state)


def train(cfg: ExperimentConfig, resume: bool = False, hooks: list[Hook] | None = None,
          train_frames=None, val_frames=None) -> TrainResult:
    """Train ``cfg`` into ``cfg.run_dir`` (see module docstring).

    Args:
        resume: continue from ``run_dir/last.pt`` (weights, optimizer, step, time).
        hooks: extra hooks called after every step / epoch.
        train_frames / val_frames: frames to use instead of reading ``cfg.data.train/val``.
    """
    info = init_distributed()
    device = _setup_device(cfg, info)
    t = cfg.train
    if t.num_threads > 0:
        torch.set_num_threads(t.num_threads)
    torch.manual_seed(t.seed + info.rank)
    np.random.seed(t.seed + info.rank)
    if resume:  # before anything in the run folder is touched
        check_resume(cfg, cfg.run_dir / LAST)
    run_dir = _prepare_run_dir(cfg, info, resume)
    if train_frames is None:
        if not cfg.data.train:
            raise ValueError("data.train: no training data given (set data.train=[path, ...])")
        train_frames = load_frames(cfg.data.train)
    if val_frames is None and cfg.data.val and info.is_main:
        val_frames = load_frames(cfg.data.val, max_frames=cfg.data.val_max_frames)
    loader, sampler = _make_loader(cfg, train_frames, info, device)

    cuda = device.type == "cuda"
    prec = _Precision(
        amp=cuda and t.amp,
        dtype=torch.bfloat16 if cuda and torch.cuda.is_bf16_supported() else torch.float16,
        channels_last=cuda and t.channels_last,
    )
    model = build_model(cfg.model).to(device)
    if prec.channels_last:
        model = model.to(memory_format=torch.channels_last)
    optimizer = make_optimizer(cfg, model)
    scaler = torch.amp.GradScaler("cuda", enabled=prec.amp and prec.dtype == torch.float16)
    state = LoopState(cfg, model, optimizer, scaler, device, info, run_dir, len(loader))
    if resume:
        _restore(state, run_dir / LAST)
    if info.enabled:
        state.model = torch.nn.parallel.DistributedDataParallel(
            model, device_ids=[info.local_rank] if cuda else None
        )

    tb = _TensorBoard(run_dir / "tb", t.tensorboard and info.is_main)
    ckpt_hook = CheckpointHook(t.checkpoint_every_min)
    val_hook = ValidationHook(val_frames or [], CsvLog(run_dir / "val_log.csv"), tb)
    all_hooks: list[Hook] = [ckpt_hook, val_hook, SnapshotHook(t.snapshot_min, state.train_time_s),
                            *(hooks or [])]
    logger = _StepLogger(state, CsvLog(run_dir / "train_log.csv") if info.is_main else None, tb,
                         len(loader))
    log.info("training %s: %d frames, %d steps/epoch, batch %d, device %s, run folder %s",
             cfg.name, len(train_frames), len(loader), t.batch_size, device, run_dir)

    def on_sigterm(signum, frame):  # graceful stop: finish the step, checkpoint, exit
        log.warning("SIGTERM: stopping after this step (checkpoint will be written)")
        state.stop = True

    old_handler = signal.getsignal(signal.SIGTERM)
    if _main_thread():
        signal.signal(signal.SIGTERM, on_sigterm)
    wall0 = time.monotonic() - state.wall_time_s
    try:
        _run_epochs(state, loader, sampler, prec, all_hooks, logger, wall0)
        logger.close()
        if val_hook.last_step != state.step and not state.stop:
            val_hook.run(state)
    finally:
        logger.close()
        if _main_thread():
            signal.signal(signal.SIGTERM, old_handler)
        state.wall_time_s = time.monotonic() - wall0
        if info.is_main and state.step > 0:
            ckpt_hook.save(state)
            save_checkpoint(run_dir / FINAL, state.model, cfg, half=t.save_half, **state.snapshot())
        tb.close()
    shutdown(info)
    ips = state.images / max(state.train_time_s, 1e-9)
    log.info("done: %d steps, %.1f training min, %.2f img/s, checkpoint %s", state.step,
             state.train_time_s / 60, ips, run_dir / LAST)
    return TrainResult(run_dir, state.step, state.epoch, state.train_time_s, ips, logger.loss,
                       dict(state.last_metrics))


def _progress(total: float, initial: float, enabled: bool, unit: str):
    if not enabled:
        return None
    from tqdm import tqdm

    fmt = "{l_bar}{bar}| {n:.1f}/{total:.0f} min [{elapsed}<{remaining}{postfix}]" if unit == "min" else None
    return tqdm(total=total, initial=initial, desc="train", unit=unit, dynamic_ncols=True,
                mininterval=5.0, bar_format=fmt)


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()
