"""Decoding variants (``catpose val --strategy all``) scored from one network pass per frame
(``predict_shared``) vs one pass per variant (each variant's own ``predict``), with the bundled
default, interleaved frame by frame in one process so load changes hit both alike. Also checks
that both give the same poses.

    .venv/bin/python benchmarks/bench_variants.py [--frames 20] [--threads 1] [--quick]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch

from catpose.config import KEYPOINT_STRATEGIES
from catpose.data.fixtures import make_fixture_samples
from catpose.inference.predictor import Predictor, predict_shared


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--quick", action="store_true", help="6 frames (scripts/run_benchmarks.sh --quick)")
    args = ap.parse_args()
    if args.quick:
        args.frames = 6
    torch.set_num_threads(args.threads)
    base = Predictor.pretrained()
    preds = [Predictor(None, base.info, backend=base.backend, decode_cfg=base.decode_cfg.replace(strategy=s))
             for s in KEYPOINT_STRATEGIES]
    frames = make_fixture_samples(args.frames, 2, seed=0, size=(192, 256))
    times: dict[str, list[float]] = {"one pass per variant": [], "one shared pass": []}
    for k, s in enumerate(frames * 2):
        t0 = time.perf_counter()
        own = [p.predict(s.image, s.camera) for p in preds]
        t1 = time.perf_counter()
        shared = predict_shared(preds, s.image, s.camera)
        t2 = time.perf_counter()
        if k >= 3:  # warm-up
            times["one pass per variant"].append(t1 - t0)
            times["one shared pass"].append(t2 - t1)
        for a, b in zip(own, shared, strict=True):
            assert len(a) == len(b) and all(np.array_equal(x.keypoints_2d, y.keypoints_2d) for x, y in zip(a, b, strict=True))
    print(f"{len(preds)} variants ({', '.join(KEYPOINT_STRATEGIES)}), {args.threads} thread(s), 192x256 frames")
    print("| scoring | ms per frame (median) | ratio |")
    print("|---|---:|---:|")
    ref = statistics.median(times["one pass per variant"])
    for name, t in times.items():
        m = statistics.median(t)
        print(f"| {name} | {m * 1e3:.1f} | {ref / m:.2f}x |")


if __name__ == "__main__":
    main()
