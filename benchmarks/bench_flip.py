"""Per-frame latency of the bundled default with and without the flip test (``decode.flip_test``),
interleaved frame by frame in one process so load changes hit both alike.

    .venv/bin/python benchmarks/bench_flip.py [--frames 20] [--threads 2]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics

import torch

from catpose.data.fixtures import make_fixture_samples
from catpose.inference.predictor import Predictor


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    on = Predictor.pretrained()
    on.decode_cfg = dataclasses.replace(on.decode_cfg, flip_test=True)
    off = Predictor.pretrained()
    off.decode_cfg = dataclasses.replace(off.decode_cfg, flip_test=False)
    frames = make_fixture_samples(args.frames, 2, seed=0, size=(480, 640))
    times: dict[str, list[dict[str, float]]] = {"off": [], "on": []}
    for s in frames * 2:
        for name, p in (("off", off), ("on", on)):
            times[name].append(p.predict_timed(s.image, s.camera)[1])
    print("| flip_test | network (ms) | whole frame (ms) |")
    print("|---|---:|---:|")
    for name, t in times.items():
        t = t[5:]  # warm-up
        net = statistics.median(x["network"] for x in t) * 1e3
        tot = statistics.median(sum(x.values()) for x in t) * 1e3
        print(f"| {name} | {net:.1f} | {tot:.1f} |")


if __name__ == "__main__":
    main()
