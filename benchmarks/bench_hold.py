"""Memory and speed of the three ways to hold training frames (``data.frames``).

For each of ``decoded``, ``encoded`` and ``disk`` (:func:`catpose.engine.training_data.load_frames`),
in a fresh process each: the time to collect the frames, the memory they add (growth of the
process's resident set once they are held, and of its peak while collecting), and the rate of random access — ``frames[i]`` alone, and a
training item (augmentation and targets included, :class:`~catpose.engine.training_data.TrainingDataset`)
— on one thread. Data: ``--data`` (any Example shards, e.g. ``data/synth9p_a/train``) or, by
default, ``--frames`` generated fixture frames of 192x256 written as JPEG into a temporary folder.

Usage: ``.venv/bin/python benchmarks/bench_hold.py [--quick] [--data PATH] [--frames N] [--access N]``
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import random
import resource
import tempfile
import time
from pathlib import Path


def _rss_mb() -> float:
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("VmRSS:")) / 1024


def _measure(data: str, hold: str, n_access: int, queue) -> None:
    import torch

    from catpose.config import ExperimentConfig, ModelConfig
    from catpose.engine.training_data import TrainingDataset, load_frames
    from catpose.structures import MODEL_CLASSES

    torch.set_num_threads(1)
    before, rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, _rss_mb()
    t0 = time.perf_counter()
    frames = load_frames([data], hold=hold)
    t_load = time.perf_counter() - t0
    peak_mb = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024
    held_mb = _rss_mb() - rss0
    order = random.Random(0).sample(range(len(frames)), min(n_access, len(frames)))
    t0 = time.perf_counter()
    for i in order:
        frames[i]
    raw = len(order) / (time.perf_counter() - t0)
    cats = tuple(c for c in MODEL_CLASSES if c != "mug")
    ds = TrainingDataset(frames, ExperimentConfig(model=ModelConfig(categories=cats, input_size=(192, 256))))
    t0 = time.perf_counter()
    for i in order:
        ds[i]
    item = len(order) / (time.perf_counter() - t0)
    queue.put((hold, len(frames), t_load, held_mb, peak_mb, raw, item))


def _fixture_folder(root: Path, n: int) -> Path:
    from catpose.data import write_example_shard
    from catpose.data.fixtures import make_fixture_sequence

    per = 50
    frames = [s for k in range((n + per - 1) // per)
              for s in make_fixture_sequence(per, 2, seed=k, size=(192, 256), sequence_id=f"cup/batch-1/{k}")]
    write_example_shard(root / "cup_train-00000-of-00001", frames[:n], "jpeg")
    return root


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", help="Example shards (file, folder or glob) instead of fixture frames")
    ap.add_argument("--frames", type=int, default=3000, help="fixture frames (default 3000)")
    ap.add_argument("--access", type=int, default=400, help="frames read at random per mode (default 400)")
    ap.add_argument("--quick", action="store_true", help="300 fixture frames, 100 reads: a smoke run")
    args = ap.parse_args(argv)
    n, n_access = (300, 100) if args.quick else (args.frames, args.access)
    from catpose.config import FRAME_HOLDS

    ctx = mp.get_context("spawn")
    with tempfile.TemporaryDirectory(prefix="bench_hold_") as tmp:
        data = args.data or str(_fixture_folder(Path(tmp), n))
        size_mb = sum(f.stat().st_size for f in Path(data).rglob("*") if f.is_file()) / 1e6 if Path(data).is_dir() else 0
        rows = []
        for hold in FRAME_HOLDS:
            q = ctx.Queue()
            p = ctx.Process(target=_measure, args=(data, hold, n_access, q))
            p.start()
            rows.append(q.get())
            p.join()
    print(f"training frames held three ways: {data if args.data else f'{n} fixture frames of 192x256 (JPEG)'}"
          f" ({size_mb:.0f} MB of shards), one thread")
    print(f"{'data.frames':<12}{'frames':>8}{'load s':>8}{'held MB':>9}{'peak MB':>9}{'frames[i]/s':>13}{'items/s':>9}")
    for hold, count, t_load, held, peak, raw, item in rows:
        print(f"{hold:<12}{count:>8}{t_load:>8.1f}{held:>9.0f}{peak:>9.0f}{raw:>13.0f}{item:>9.0f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
