"""The training loop: a plain loop with a few hooks, resumable, logged to CSV/TensorBoard.

The loop is here; its parts each have a file: the shared state and hook contract
(:mod:`~catpose.engine.state`), logs and progress (:mod:`~catpose.engine.logs`), optimiser and
schedule (:mod:`~catpose.engine.optim`), hooks (:mod:`~catpose.engine.hooks`), validation
(:mod:`~catpose.engine.validation`), the run folder and signals (:mod:`~catpose.engine.run_folder`),
checkpoints of the run (:mod:`~catpose.engine.training_state`) and the frames / batches
(:mod:`~catpose.engine.training_data`).

``train(cfg, resume=False)`` writes ``runs/<name>/``::

    config.yaml      the resolved config
    train_log.csv    step, epoch, train_min, wall_min, images, lr, img_per_s, loss and its terms
    val_log.csv      validation AP (3D IoU ≥ 0.5 etc.) at every validation
    last.pt          full training state (atomic; every ``checkpoint_every_min`` and at the end)
    best.pt          weights only, best ``eval.metric`` so far (float16 if ``train.save_half``)
    model.pt         weights only, the final model (float16 if ``train.save_half``)
    snap_NNNmin.pt   weights only, at each ``train.snapshot_min`` minute of training time
    model_raw.pt, snap_NNNmin_raw.pt
                     with ``train.ema_decay`` set: the trained weights, while the files above
                     hold their moving average (:mod:`~catpose.engine.ema`)
    tb/              TensorBoard events (if tensorboard is installed and enabled)

Time is counted as *training time* (validation and checkpointing excluded), saved in the
checkpoint, so the time budget, the cosine schedule and the validation interval survive a
kill + ``--resume``; at most the last checkpoint interval is lost (and the log rows of the
steps after it, which the resumed run writes again, are dropped).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import DataLoader

from catpose.config import ExperimentConfig
from catpose.engine.distributed import DistInfo, all_reduce_mean, init_distributed, shutdown
from catpose.engine.ema import ModelEMA
from catpose.engine.hooks import CheckpointHook, SnapshotHook, ValidationHook
from catpose.engine.logs import CsvLog, StepLogger, TensorBoard
from catpose.engine.losses import centerpose_loss
from catpose.engine.optim import lr_factor, make_optimizer
from catpose.engine.partial import check_trainable_config, restrict_training
from catpose.engine.run_folder import graceful_sigterm, prepare_run_dir, worker_ignores_sigterm
from catpose.engine.state import Hook, LoopState, TrainResult
from catpose.engine.training_data import TrainingDataset, load_frames
from catpose.engine.training_state import FINAL, LAST, RAW_FINAL, check_resume, load_training_state
from catpose.models import build_model
from catpose.models.checkpoint import save_checkpoint, unwrap_model

log = logging.getLogger(__name__)


def _to_device(batch: dict, device: torch.device, channels_last: bool) -> dict:
    out = {k: v.to(device, non_blocking=True) for k, v in batch.items()}
    if channels_last:
        out["image"] = out["image"].contiguous(memory_format=torch.channels_last)
    return out


def _setup_device(cfg: ExperimentConfig, info: DistInfo) -> torch.device:
    if torch.cuda.is_available():
        return torch.device("cuda", info.local_rank)
    return torch.device("cpu")


@dataclass(frozen=True)
class _Precision:
    amp: bool
    dtype: torch.dtype
    channels_last: bool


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
        worker_init_fn=worker_ignores_sigterm if cfg.data.workers > 0 else None,
    )  # fmt: skip
    return loader, sampler


def _restore(state: LoopState, path: Path) -> None:
    if not path.exists():
        raise FileNotFoundError(f"--resume: no checkpoint {path}")

    def rebuild():  # the run's network and optimiser, for a training state of an older layout
        net = build_model(dataclasses.replace(state.cfg.model, pretrained=False))
        return net, make_optimizer(state.cfg, net)

    saved = load_training_state(path, state.model, state.optimizer, state.scaler,
                                map_location=state.device, rebuild=rebuild)
    for k in ("step", "epoch", "images", "train_time_s", "wall_time_s", "best_metric"):
        setattr(state, k, saved.get(k, getattr(state, k)))
    state.last_metrics = saved.get("metrics") or {}
    if state.ema is not None:
        if saved.get("ema"):
            state.ema.load_state_dict(saved["ema"])
        else:  # a run started without train.ema_decay: the average starts here
            log.warning("--resume: %s holds no moving average; train.ema_decay starts one at step %d",
                        path, state.step)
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
    loss, terms = centerpose_loss(out, batch, t.loss_weights, t.scale_loss)
    state.optimizer.zero_grad(set_to_none=True)
    state.scaler.scale(loss).backward()
    if t.grad_clip > 0:
        state.scaler.unscale_(state.optimizer)
        torch.nn.utils.clip_grad_norm_(state.model.parameters(), t.grad_clip)
    state.scaler.step(state.optimizer)
    state.scaler.update()
    if state.ema is not None:
        state.ema.update(unwrap_model(state.model))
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


def _run_epochs(state: LoopState, loader, sampler, prec: _Precision, hooks: list[Hook],
                logger: StepLogger, wall0: float) -> None:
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


def _open_logs(state: LoopState, resume: bool) -> tuple[CsvLog, CsvLog]:
    """``train_log.csv`` and ``val_log.csv``; on ``--resume`` without the rows of steps after
    ``last.pt`` (this run writes them again)."""
    logs = CsvLog(state.run_dir / "train_log.csv"), CsvLog(state.run_dir / "val_log.csv")
    if resume and state.dist.is_main:
        for csv_log in logs:
            csv_log.drop_after_step(state.step)
    return logs


def _save_final(state: LoopState) -> None:
    """``model.pt`` (the moving average when ``train.ema_decay`` is set) and ``model_raw.pt``."""
    cfg = state.cfg
    save_checkpoint(state.run_dir / FINAL, state.deployed_model(), cfg, half=cfg.train.save_half,
                    **state.snapshot())
    if state.ema is not None:
        save_checkpoint(state.run_dir / RAW_FINAL, state.model, cfg, half=cfg.train.save_half,
                        **state.snapshot())


def init_model_from(model: torch.nn.Module, spec: str) -> tuple[list[str], list[str]]:
    """``train.init_from``: copy into ``model`` every tensor of checkpoint ``spec`` (a path or a
    bundled model name) whose name and shape match.

    Returns:
        (loaded, skipped) tensor names of ``model``.

    Raises:
        ValueError: not a readable catpose checkpoint, or one whose backbone does not fit
            ``model`` (names the file and the first tensor that differs).
    """
    from catpose.models.checkpoint import CheckpointError, read_checkpoint
    from catpose.zoo import resolve_weights

    try:
        path = resolve_weights(spec)
        src = read_checkpoint(path)["model"]
    except (CheckpointError, FileNotFoundError, ValueError) as exc:
        raise ValueError(f"train.init_from: {exc}") from None
    own = model.state_dict()
    loaded, skipped = [], []
    for name, value in own.items():
        if name in src and tuple(src[name].shape) == tuple(value.shape):
            own[name] = src[name].to(value.dtype)
            loaded.append(name)
        else:
            skipped.append(name)
    bad = [n for n in skipped if n.startswith("backbone.")]
    if bad:
        have = tuple(src[bad[0]].shape) if bad[0] in src else "missing"
        raise ValueError(
            f"train.init_from: {path}: backbone tensor {bad[0]!r} is {have} in the checkpoint but "
            f"{tuple(own[bad[0]].shape)} in this model (a different model.backbone / max_stride?)"
        )
    model.load_state_dict(own)
    log.info("warm start from %s: %d tensors loaded, %d kept their initialisation%s", path, len(loaded),
             len(skipped), f" ({', '.join(skipped[:4])}{', ...' if len(skipped) > 4 else ''})" if skipped else "")
    return loaded, skipped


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
    check_trainable_config(cfg)  # a bad train.trainable fails now, not after minutes of loading frames
    run_dir = prepare_run_dir(cfg, info, resume)
    if train_frames is None:
        if not cfg.data.train:
            raise ValueError("data.train: no training data given (set data.train=[path, ...])")
        train_frames = load_frames(cfg.data.train, hold=cfg.data.frames)
    if val_frames is None and cfg.data.val and info.is_main:
        val_frames = load_frames(cfg.data.val, max_frames=cfg.data.val_max_frames)
    loader, sampler = _make_loader(cfg, train_frames, info, device)

    cuda = device.type == "cuda"
    prec = _Precision(
        amp=cuda and t.amp,
        dtype=torch.bfloat16 if cuda and torch.cuda.is_bf16_supported() else torch.float16,
        channels_last=cuda and t.channels_last,
    )
    model = build_model(cfg.model)
    if t.init_from and not resume:
        init_model_from(model, t.init_from)
    model = model.to(device)
    if prec.channels_last:
        model = model.to(memory_format=torch.channels_last)
    if t.trainable:
        restrict_training(model, t.trainable)
    optimizer = make_optimizer(cfg, model)
    scaler = torch.amp.GradScaler("cuda", enabled=prec.amp and prec.dtype == torch.float16)
    state = LoopState(cfg, model, optimizer, scaler, device, info, run_dir, len(loader))
    if t.ema_decay > 0:
        state.ema = ModelEMA(model, t.ema_decay)
    if resume:
        _restore(state, run_dir / LAST)
    if info.enabled:
        state.model = torch.nn.parallel.DistributedDataParallel(
            model, device_ids=[info.local_rank] if cuda else None
        )

    tb = TensorBoard(run_dir / "tb", t.tensorboard and info.is_main)
    train_csv, val_csv = _open_logs(state, resume)
    ckpt_hook = CheckpointHook(t.checkpoint_every_min)
    val_hook = ValidationHook(val_frames or [], val_csv, tb)
    all_hooks: list[Hook] = [ckpt_hook, val_hook, SnapshotHook(t.snapshot_min, state.train_time_s),
                            *(hooks or [])]
    logger = StepLogger(state, train_csv if info.is_main else None, tb, len(loader))
    log.info("training %s: %d frames, %d steps/epoch, batch %d, device %s, run folder %s",
             cfg.name, len(train_frames), len(loader), t.batch_size, device, run_dir)

    def stop() -> None:  # graceful stop on SIGTERM: finish the step, checkpoint, exit
        state.stop = True

    wall0 = time.monotonic() - state.wall_time_s
    with graceful_sigterm(stop):
        try:
            _run_epochs(state, loader, sampler, prec, all_hooks, logger, wall0)
            logger.close()
            if val_hook.last_step != state.step and not state.stop:
                val_hook.run(state)
        finally:
            logger.close()
            state.wall_time_s = time.monotonic() - wall0
            if info.is_main and state.step > 0:
                ckpt_hook.save(state)
                _save_final(state)
            tb.close()
    shutdown(info)
    ips = state.images / max(state.train_time_s, 1e-9)
    log.info("done: %d steps, %.1f training min, %.2f img/s, checkpoint %s", state.step,
             state.train_time_s / 60, ips, run_dir / LAST)
    return TrainResult(run_dir, state.step, state.epoch, state.train_time_s, ips, logger.loss,
                       dict(state.last_metrics))
