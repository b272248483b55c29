"""``catpose calibrate-spread``: fit the per-class corner-spread factors of a trained estimator.

Runs the predictor on every ``--every``-th annotated frame of ``--data`` (frames of neither the
val nor the test split, which judge the factors: training frames, or better new instances the
network never trained on, e.g. ``catpose synth ... --split 1,0,0`` with a new seed), matches each detection
to the object it measures and prints, per model class, the median ratio of the decoded corners'
spread to the true corners' (:mod:`catpose.inference.calibrate`). ``--out`` writes the factors as a
YAML ``corner_spread`` mapping, ready for the weights' ``decode.yaml`` or ``--decode``.

Example::

    catpose calibrate-spread --weights default --data data/synth9r/train --every 10 \\
        --out runs/spread.yaml
    catpose val --weights default --data data/synth9r/val --out runs/v \\
        --decode "corner_spread={bike: 1.1, chair: 1.05}"
"""

from __future__ import annotations

import argparse
import itertools

from catpose.cli import CatposeError
from catpose.cli._args import (
    add_decode_arguments,
    add_threads_argument,
    add_weights_argument,
    apply_threads,
    check_count,
    check_in_file,
    check_out_file,
    decode_overrides,
    threshold_changes,
)


def run_calibrate(args: argparse.Namespace) -> int:
    from pathlib import Path

    import yaml
    from tqdm import tqdm

    from catpose.data import read_samples
    from catpose.inference.calibrate import fit_corner_spread
    from catpose.inference.predictor import Predictor
    from catpose.io import write_text_atomic

    if args.every < 1:
        raise CatposeError(f"--every: expected a positive number, got {args.every}")
    check_count(args.max_frames, "--max-frames")
    if args.min_count < 1:
        raise CatposeError(f"--min-count: expected a positive number, got {args.min_count}")
    check_in_file(args.weights, "--weights")
    out = check_out_file(args.out) if args.out else None
    for path in args.data:
        if not Path(path).exists():
            raise FileNotFoundError(f"--data {path}: no such file or folder")
    apply_threads(args.threads)
    base = Predictor.from_checkpoint(args.weights)
    cfg = decode_overrides(base.decode_cfg.replace(**threshold_changes(args.threshold)), args.decode)
    predictor = Predictor(None, base.info, decode_cfg=cfg, backend=base.backend)
    samples = itertools.islice(read_samples(args.data), 0, None, args.every)
    if args.max_frames:
        samples = itertools.islice(samples, args.max_frames)
    fit = fit_corner_spread(predictor, samples, min_count=args.min_count,
                            progress=lambda s: tqdm(s, desc="calibrate", unit="frame"))
    if not fit.frames:
        raise CatposeError(f"--data {', '.join(args.data)}: no frames found")
    print(f"catpose calibrate-spread: {args.weights} on {fit.frames} frames of {', '.join(args.data)} "
          f"(every {args.every}-th frame; threshold {cfg.hm_threshold}, flip test {cfg.flip_test})\n")
    print(fit.table())
    text = yaml.safe_dump({"corner_spread": fit.factors}, sort_keys=True, default_flow_style=False)
    print("\n" + text.rstrip())
    if out is not None:
        header = (f"# fitted by catpose calibrate-spread --weights {args.weights} --data {' '.join(args.data)} "
                  f"--every {args.every} ({fit.frames} frames; threshold {cfg.hm_threshold}, "
                  f"flip test {cfg.flip_test})\n")
        write_text_atomic(out, header + text)
        print(f"\nwrote {out}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "calibrate-spread",
        help="fit per-class corner-spread factors (decode option corner_spread) on annotated frames",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_weights_argument(p, "checkpoint (.pt)")
    p.add_argument("--data", required=True, nargs="+", help="annotated shards / folders (training frames)")
    p.add_argument("--every", type=int, default=10, help="use every N-th frame [10]")
    p.add_argument("--max-frames", type=int, default=0, help="stop after N frames (0 = all) [0]")
    p.add_argument("--min-count", type=int, default=20,
                   help="a class needs this many matched detections for a factor [20]")
    add_decode_arguments(p)
    p.add_argument("--out", default=None, help="write the factors to this YAML file")
    add_threads_argument(p)
    p.set_defaults(func=run_calibrate)
