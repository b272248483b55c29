"""Training logs: ``train_log.csv`` / ``val_log.csv`` rows, TensorBoard scalars, the progress bar.

:class:`StepLogger` does the per-step bookkeeping of the loop (counters, a CSV/TensorBoard row
every ``train.log_every`` steps, the tqdm bar with ETA).
"""

from __future__ import annotations

import csv
import logging
import math
import time
from pathlib import Path

from catpose.engine.distributed import all_reduce_mean
from catpose.engine.state import LoopState

log = logging.getLogger(__name__)


class CsvLog:
    """Append rows to a CSV whose header is fixed by the first row written (or the file)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.fields: list[str] | None = None
        if path.exists() and path.stat().st_size > 0:
            with path.open() as f:
                self.fields = next(csv.reader(f), None)

    def drop_after_step(self, step: int) -> int:
        """Remove the rows whose ``step`` is beyond ``step`` (a resumed run writes them again);
        the file is rewritten atomically. Returns how many rows were dropped."""
        if self.fields is None or "step" not in self.fields:
            return 0
        with self.path.open(newline="") as f:
            rows = list(csv.DictReader(f))
        keep = [r for r in rows if not _after(r.get("step"), step)]
        if len(keep) == len(rows):
            return 0
        tmp = self.path.with_name(f".{self.path.name}.tmp")
        with tmp.open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=self.fields, extrasaction="ignore")
            w.writeheader()
            w.writerows(keep)
        tmp.replace(self.path)
        log.info("%s: dropped %d rows after step %d (written again by the resumed run)",
                 self.path.name, len(rows) - len(keep), step)
        return len(rows) - len(keep)

    def write(self, row: dict) -> None:
        new = self.fields is None
        if new:
            self.fields = list(row)
        with self.path.open("a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=self.fields, extrasaction="ignore")
            if new:
                w.writeheader()
            w.writerow({k: _fmt(row.get(k, "")) for k in self.fields})


def _after(value: str | None, step: int) -> bool:
    try:
        return int(float(value)) > step
    except (TypeError, ValueError):
        return False


def _fmt(v):
    return f"{v:.6g}" if isinstance(v, float) else v


class TensorBoard:
    """Scalars to TensorBoard event files (a no-op when disabled or not installed)."""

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


class StepLogger:
    """Per-step bookkeeping: counters, CSV/TensorBoard rows every ``log_every``, tqdm bar."""

    def __init__(self, state: LoopState, csv_log: CsvLog | None, tb: TensorBoard, steps_per_epoch: int):
        t = state.cfg.train
        self.state, self.csv, self.tb = state, csv_log, tb
        self.by_time = t.time_budget_min > 0 and t.max_steps <= 0
        if self.by_time:  # progress in training minutes of the budget
            self.bar = progress_bar(t.time_budget_min, state.train_time_s / 60, state.dist.is_main, "min")
        else:
            total = t.max_steps if t.max_steps > 0 else t.epochs * steps_per_epoch
            self.bar = progress_bar(total, state.step, state.dist.is_main, "step")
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
            # the last step of a time budget ends past it: keep the bar within its total (tqdm
            # warns "clamping frac to range [0, 1]" otherwise)
            self.bar.update(max(0.0, min(dt / 60.0, self.bar.total - self.bar.n)) if self.by_time else 1)
            self.bar.set_postfix({"loss": f"{self.loss:.3f}", "ep": s.epoch, "step": s.step}, refresh=False)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def progress_bar(total: float, initial: float, enabled: bool, unit: str):
    """A tqdm bar in steps or in training minutes (``unit="min"``), or None when not ``enabled``."""
    if not enabled:
        return None
    from tqdm import tqdm

    fmt = "{l_bar}{bar}| {n:.1f}/{total:.0f} min [{elapsed}<{remaining}{postfix}]" if unit == "min" else None
    return tqdm(total=total, initial=initial, desc="train", unit=unit, dynamic_ncols=True,
                mininterval=5.0, bar_format=fmt)
