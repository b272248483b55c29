"""Per-frame latency of the bundled default with and without the zoomed second look
(``decode.zoom_fill``, docs/results.md "Session 29") and without the corners' fit to the 2D box
(``decode.box_fit``, "Session 30"), interleaved frame by frame in one process.

    .venv/bin/python benchmarks/bench_zoom.py [--data data/synth9r_hr/val] [--frames 20] [--threads 2] [--quick]

Frames: ``--data`` (any Objectron-format folder; its first frames, every category), else the
fixture frames at 480x640. Printed per frame size: the mean network, decode, zoom and whole-frame time of
the bundled decoding (with its zoomed crops) and of the same without them or without the box fit, and the mean number of
network passes per frame (1 + crops, each doubled by the flip test), so the cost of a crop is read
beside how many there were (means, not medians: most frames have no crop).
"""

from __future__ import annotations

import argparse
import itertools
import statistics

import torch

from catpose.inference.predictor import Predictor

#: The bundled decode.yaml's zoom options off (rule 16-18's S).
NO_ZOOM = {"zoom_fill": 0.0, "zoom_class_fill": {}}
#: The bundled decode.yaml without the corners' fit to the wh box (rule 21's Z3, timing only).
NO_BOX_FIT = {"box_fit": "none"}


class Counting:
    """Wraps a backend and counts its calls."""

    def __init__(self, backend) -> None:
        self.backend, self.calls, self.name = backend, 0, backend.name

    def __call__(self, x):
        self.calls += 1
        return self.backend(x)


def frames(data: str | None, n: int):
    if data is None:
        from catpose.data.fixtures import make_fixture_samples

        return make_fixture_samples(n, 2, seed=0, size=(480, 640))
    from catpose.data.read import read_samples

    return list(itertools.islice(read_samples(data), 0, n * 40, 40))[:n]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--data", default=None, help="Objectron-format folder [fixture frames]")
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="6 frames (scripts/run_benchmarks.sh --quick)")
    args = ap.parse_args()
    n = 6 if args.quick else args.frames
    torch.set_num_threads(args.threads)
    preds = {}
    for name, changes in (("bundled, zoom off", NO_ZOOM), ("bundled, box_fit none", NO_BOX_FIT),
                          ("bundled (zoom_fill 0.4, box_fit axes)", {})):
        p = Predictor.pretrained()
        p.decode_cfg = p.decode_cfg.replace(**changes)
        p.backend = Counting(p.backend)
        preds[name] = p
    samples = frames(args.data, n)
    times: dict[str, list[dict[str, float]]] = {k: [] for k in preds}
    passes: dict[str, list[int]] = {k: [] for k in preds}
    for s in samples * 2:
        for name, p in preds.items():
            p.backend.calls = 0
            times[name].append(p.predict_timed(s.image, s.camera)[1])
            passes[name].append(p.backend.calls)
    size = "x".join(str(v) for v in samples[0].image.shape[1::-1])
    print(f"frames: {len(samples)} ({args.data or 'fixtures'}, {size}), {args.threads} threads, each twice")
    print("| decoding | network passes / frame | network (ms) | decode (ms) | zoom (ms) | whole frame (ms) |")
    print("|---|---:|---:|---:|---:|---:|")
    for name, t in times.items():
        t = t[2:]  # warm-up
        net = statistics.mean(x["network"] for x in t) * 1e3
        dec = statistics.mean(x["decode"] for x in t) * 1e3
        zoom = statistics.mean(x["zoom"] for x in t) * 1e3
        tot = statistics.mean(sum(x.values()) for x in t) * 1e3
        print(f"| {name} | {statistics.mean(passes[name]):.2f} | {net:.1f} | {dec:.1f} | {zoom:.1f} | {tot:.1f} |")


if __name__ == "__main__":
    main()
