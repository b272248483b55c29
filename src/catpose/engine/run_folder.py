"""The run folder (``runs/<name>/``) and the process signals of a run.

:func:`prepare_run_dir` creates the folder and writes the resolved ``config.yaml`` (refusing to
overwrite a run without ``--resume``); :func:`graceful_sigterm` turns SIGTERM into "stop after this
step" (a checkpoint is then written); DataLoader workers leave SIGTERM to the main process.
"""

from __future__ import annotations

import contextlib
import logging
import signal
import threading
from collections.abc import Callable, Iterator
from pathlib import Path

from catpose.config import ExperimentConfig, save_config
from catpose.engine.distributed import DistInfo
from catpose.engine.training_state import LAST

log = logging.getLogger(__name__)


def prepare_run_dir(cfg: ExperimentConfig, info: DistInfo, resume: bool) -> Path:
    run_dir = cfg.run_dir
    if info.is_main:
        run_dir.mkdir(parents=True, exist_ok=True)
        if not resume and (run_dir / LAST).exists():
            raise ValueError(f"{run_dir / LAST} exists: pass --resume to continue it, or choose another name=")
        save_config(cfg, run_dir / "config.yaml")
    return run_dir


def worker_ignores_sigterm(_worker_id: int) -> None:
    """DataLoader workers leave SIGTERM to the main process: a ``kill`` of the whole process
    group (a scheduler, ``pkill -f``) then stops training gracefully after the current step
    instead of failing on a dead worker."""
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


@contextlib.contextmanager
def graceful_sigterm(on_stop: Callable[[], None]) -> Iterator[None]:
    """Within the block, SIGTERM calls ``on_stop`` (finish the step, checkpoint, exit) instead of
    killing the process; the previous handler is restored after. A no-op off the main thread."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        log.warning("SIGTERM: stopping after this step (checkpoint will be written)")
        on_stop()

    old = signal.getsignal(signal.SIGTERM)
    signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)
