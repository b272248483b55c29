"""Read throughput (frames/s) of every Objectron form on generated data.

Writes ``--frames`` frames (default 1,200; small 3:4 portrait images) in each form into a
temporary folder — Example shard, SequenceExample shard, raw videos (h264 lossless in .MOV) —
then times, per form:

- ``stream``: :func:`catpose.data.read_samples` over the whole folder (decode included);
- ``map``: :class:`catpose.data.ObjectronMapDataset`, every frame once in shuffled order
  (raw videos are read in order: random access to a video is not what the raw form is for);
- ``index``: building the map dataset's offset index.

Usage: ``.venv/bin/python benchmarks/bench_read.py [--quick] [--frames N] [--size WxH]``
"""

from __future__ import annotations

import argparse
import random
import tempfile
import time
from pathlib import Path


def _generate(root: Path, n_frames: int, size: tuple[int, int], per_video: int) -> dict[str, float]:
    from catpose.data import write_example_shard, write_raw_sequence, write_sequence_shard
    from catpose.data.fixtures import make_fixture_sequence

    n_videos = (n_frames + per_video - 1) // per_video
    videos = [
        make_fixture_sequence(
            per_video,
            2,
            seed=k,
            size=size,
            categories=["cup", "bottle"],
            sequence_id=f"cup/batch-1/{k}",
        )
        for k in range(n_videos)
    ]
    t = {}
    t0 = time.perf_counter()
    write_example_shard(root / "example/cup_train-00000-of-00001", (s for v in videos for s in v))
    t["example"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    write_sequence_shard(root / "sequence/cup_train-00000-of-00001", videos)
    t["sequence"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    for k, v in enumerate(videos):
        write_raw_sequence(root / "raw", "cup", 1, k, v)
    t["raw"] = time.perf_counter() - t0
    return t


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=1200, help="frames per form (default 1200)")
    ap.add_argument("--size", default="120x160", help="image WxH (default 120x160)")
    ap.add_argument("--per-video", type=int, default=100, help="frames per video/sequence")
    ap.add_argument("--quick", action="store_true", help="200 frames, for a smoke run")
    args = ap.parse_args(argv)
    n = 200 if args.quick else args.frames
    w, h = (int(v) for v in args.size.lower().split("x"))

    from catpose.data import ObjectronMapDataset, read_samples

    with tempfile.TemporaryDirectory(prefix="bench_read_") as tmp:
        root = Path(tmp)
        write_s = _generate(root, n, (w, h), min(args.per_video, n))
        rows = []
        for form in ("example", "sequence", "raw"):
            folder = root / form
            size_mb = sum(f.stat().st_size for f in folder.rglob("*") if f.is_file()) / 1e6
            t0 = time.perf_counter()
            count = sum(1 for _ in read_samples(folder))
            stream = count / (time.perf_counter() - t0)
            t0 = time.perf_counter()
            ds = ObjectronMapDataset(folder)
            t_index = time.perf_counter() - t0
            order = list(range(len(ds)))
            if form != "raw":
                random.Random(0).shuffle(order)
            t0 = time.perf_counter()
            for i in order:
                ds[i]
            rand = len(order) / (time.perf_counter() - t0)
            ds.index.close()
            rows.append((form, count, size_mb, count / write_s[form], stream, rand, t_index * 1e3))

    print(f"read throughput, {n} frames of {w}x{h} px per form, 2 objects per frame")
    print(
        f"{'form':<10}{'frames':>8}{'MB':>8}{'write f/s':>11}{'stream f/s':>12}{'map f/s':>10}{'index ms':>10}"
    )
    for form, count, mb, wr, st, rd, ix in rows:
        print(f"{form:<10}{count:>8}{mb:>8.1f}{wr:>11.0f}{st:>12.0f}{rd:>10.0f}{ix:>10.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
