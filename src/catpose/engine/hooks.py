"""The loop's hooks: periodic ``last.pt``, learning-speed snapshots, validation with ``best.pt``.

Each hook has ``after_step(state)`` and ``after_epoch(state)`` (:class:`catpose.engine.state.Hook`).
"""

from __future__ import annotations

import logging
import math
import time
from pathlib import Path

from catpose.engine.logs import CsvLog, TensorBoard
from catpose.engine.state import LoopState
from catpose.engine.training_state import BEST, LAST, save_training_state
from catpose.engine.validation import evaluate_model
from catpose.models.checkpoint import save_checkpoint

log = logging.getLogger(__name__)


class CheckpointHook:
    """Writes ``last.pt`` every ``checkpoint_every_min`` minutes of wall time (main rank)."""

    def __init__(self, every_min: float) -> None:
        self.every_s = 60.0 * every_min
        self.last = time.monotonic()

    def save(self, s: LoopState) -> None:
        if s.dist.is_main:
            extra = {"ema": s.ema.state_dict()} if s.ema is not None else {}
            save_training_state(s.run_dir, LAST, s.model, s.cfg, s.optimizer, s.scaler, **s.snapshot(),
                                **extra)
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
    earlier minute's name. With ``train.ema_decay`` set the snapshot holds the moving average
    and ``snap_NNNmin_raw.pt`` the trained weights of the same step.
    """

    def __init__(self, minutes, start_s: float = 0.0) -> None:
        self.pending = sorted(float(m) for m in minutes if 60.0 * float(m) >= start_s)

    @staticmethod
    def path(run_dir: Path, minute: float, raw: bool = False) -> Path:
        return run_dir / f"snap_{minute:03.0f}min{'_raw' if raw else ''}.pt"

    def after_step(self, s: LoopState) -> None:
        while self.pending and s.train_time_s >= 60.0 * self.pending[0]:
            m = self.pending.pop(0)
            target = self.path(s.run_dir, m)
            if s.dist.is_main and not target.exists():
                if s.ema is not None:
                    save_checkpoint(self.path(s.run_dir, m, raw=True), s.model, s.cfg,
                                    half=s.cfg.train.save_half, **s.snapshot())
                save_checkpoint(target, s.deployed_model(), s.cfg, half=s.cfg.train.save_half,
                                **s.snapshot())
                log.info("snapshot %s at %.1f train min", target.name, s.train_time_s / 60)

    def after_epoch(self, s: LoopState) -> None:
        pass


class ValidationHook:
    """AP at 3D IoU ≥ 0.5 on validation frames with the project's predictor and evaluator.

    Runs every ``eval.every_min`` minutes of training time and/or every ``eval.every_epochs``
    epochs; skipped with a warning if ``catpose.inference`` / ``catpose.evaluation`` are not
    importable. Writes ``val_log.csv`` and ``best.pt`` (highest ``eval.metric``). Scores the
    moving average when ``train.ema_decay`` is set (:meth:`LoopState.deployed_model`).
    """

    def __init__(self, frames, csv_log: CsvLog, tb: TensorBoard) -> None:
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
            metrics = evaluate_model(s.deployed_model(), s.cfg, self.frames, s.device)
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
            save_checkpoint(s.run_dir / BEST, s.deployed_model(), s.cfg, half=s.cfg.train.save_half,
                            **s.snapshot())  # weights only
        return metrics
