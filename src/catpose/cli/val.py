"""``catpose val``: score a trained estimator on an Objectron-format dataset (any form).

Runs the predictor on every frame (metric scale from the frame's ground plane, as the Objectron
protocol does), writes ``gt.jsonl`` and one ``pred_<variant>.jsonl`` per decoding variant, the
evaluator's full report per variant (Markdown/CSV/JSON tables, per-frame errors, AP curves), and
prints the seed's table. With several ``--strategy`` values (or ``all``) and/or ``--dims``
values it also prints the ablation table (AP @ 0.5 3D IoU per category per variant), like the
seed's decoding-strategy and dimension-strategy ablations. The variants decode the same network
pass of each frame (:func:`catpose.inference.predictor.predict_shared`): the network runs once
per frame however many variants are scored.

Example::

    catpose val --weights runs/cpu_cup_mug_shoe/best.pt --data data/synth_cs/test --out runs/val
    catpose val --weights W.pt --data DIR --strategy all --dims predicted,lifting --out runs/abl
"""

from __future__ import annotations

import argparse
import logging
from itertools import product
from pathlib import Path

from catpose.cli import CatposeError
from catpose.cli._args import (
    add_decode_arguments,
    add_threads_argument,
    add_weights_argument,
    apply_threads,
    check_count,
    check_device,
    check_in_file,
    check_out_dir,
    decode_overrides,
    threshold_changes,
)

log = logging.getLogger(__name__)


def _variants(strategies: str, dims: str) -> list[tuple[str, str]]:
    from catpose.config import DIMS_MODES, KEYPOINT_STRATEGIES

    names = list(KEYPOINT_STRATEGIES) if strategies == "all" else [s.strip() for s in strategies.split(",")]
    for s in names:
        if s not in KEYPOINT_STRATEGIES:
            raise CatposeError(f"--strategy: unknown {s!r}; expected one of {', '.join(KEYPOINT_STRATEGIES)} or 'all'")
    modes = [d.strip() for d in dims.split(",")]
    for d in modes:
        if d not in DIMS_MODES:
            raise CatposeError(f"--dims: unknown {d!r}; expected 'predicted' and/or 'lifting'")
    return list(product(names, modes))


def _load_frames(data: list[str], max_frames: int, skip_bad: bool):
    from tqdm import tqdm

    from catpose.data import read_samples

    frames = []
    for path in data:
        if not Path(path).exists():
            raise FileNotFoundError(f"--data {path}: no such file or folder")
        for sample in tqdm(read_samples(path, skip_bad=skip_bad), desc=f"read {path}", unit="frame", leave=False):
            frames.append(sample)
            if max_frames and len(frames) >= max_frames:
                return frames
    if not frames:
        raise CatposeError(f"--data {', '.join(data)}: no frames found")
    return frames


def run_val(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from catpose.evaluation import ObjectronEvaluator, write_jsonl, write_report
    from catpose.evaluation.formats import frame_record_from_sample
    from catpose.evaluation.report import summary_text
    from catpose.evaluation.scoring import predict_and_score_variants
    from catpose.inference.predictor import Predictor, predict_shared
    from catpose.io import staged_dir
    from catpose.structures import SYMMETRIC_CATEGORIES

    if args.strategy is not None:
        _variants(args.strategy, args.dims)  # bad options fail before any work
    check_count(args.max_frames, "--max-frames")
    check_in_file(args.weights, "--weights")
    out = check_out_dir(args.out)
    device = check_device(args.device, args.backend)
    apply_threads(args.threads)
    base = Predictor.from_checkpoint(args.weights, backend=args.backend, device=device)
    # the checkpoint config's decode section, then --threshold, then --decode
    default = decode_overrides(base.decode_cfg.replace(**threshold_changes(args.threshold)), args.decode)
    variants = _variants(args.strategy or default.strategy, args.dims)
    threshold = default.hm_threshold
    frames = _load_frames(args.data, args.max_frames, args.skip_bad)
    gt = [frame_record_from_sample(s) for s in frames]
    if args.symmetric is None:
        symmetric = tuple(sorted(SYMMETRIC_CATEGORIES))
    else:
        symmetric = tuple(c.strip() for c in args.symmetric.split(",") if c.strip())

    results = {}
    with staged_dir(out) as stage:  # every file of the run, or none
        write_jsonl(stage / "gt.jsonl", gt)
        # every variant decodes the same network pass (one pass per frame, not one per variant)
        names = [strategy if dims == "predicted" else f"{strategy}+{dims}" for strategy, dims in variants]
        predictors = [Predictor(None, base.info, backend=base.backend,
                                decode_cfg=default.replace(strategy=strategy, dims_mode=dims, hm_threshold=threshold))
                      for strategy, dims in variants]
        desc = f"predict [{', '.join(names)}]" if len(names) <= 2 else f"predict [{len(names)} variants]"
        runs = predict_and_score_variants(
            lambda image, camera, plane: predict_shared(predictors, image, camera, plane=plane),
            frames, [ObjectronEvaluator(symmetric=symmetric) for _ in predictors], use_plane=not args.no_plane,
            gt=gt, progress=lambda f: tqdm(f, desc=desc, unit="frame"),
        )
        for name, run in zip(names, runs, strict=True):
            write_jsonl(stage / f"pred_{name}.jsonl", run.predictions)
            write_report(run.result, stage / name, "ranked")
            results[name] = run.result
        if len(results) > 1:
            (stage / "ablation.md").write_text(ablation_table(results) + "\n", encoding="utf-8")

    first = default.strategy if default.strategy in results else next(iter(results))
    print(f"catpose val: {args.weights} on {len(frames)} frames of {', '.join(args.data)}\n")
    print(f"[{first}]")
    print(summary_text(results[first], "ranked"))
    if len(results) > 1:
        print("\n" + ablation_table(results))
    print(f"\nwrote gt.jsonl, pred_*.jsonl and per-variant reports to {out}")
    return 0


def ablation_table(results: dict) -> str:
    """Markdown table: AP @ 0.5 3D IoU (ranked) per category and mean, one row per variant."""
    cats: list[str] = []
    for r in results.values():
        for c in r.ap("iou3d"):
            if c != "mean" and c not in cats:
                cats.append(c)
    lines = [
        "| variant (AP @ 0.5 3D IoU, ranked) | " + " | ".join(cats) + " | Mean |",
        "|---|" + "---:|" * (len(cats) + 1),
    ]
    for name, r in results.items():
        ap = r.ap("iou3d")
        lines.append(f"| {name} | " + " | ".join(f"{ap.get(c, float('nan')):.4f}" for c in cats)
                     + f" | {ap.get('mean', float('nan')):.4f} |")
    return "\n".join(lines)


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "val",
        help="score a checkpoint on an Objectron-format dataset (seed table, ablations)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_weights_argument(p)
    p.add_argument("--data", required=True, nargs="+", help="shards / folders in any Objectron form")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--strategy", default=None,
                   help="keypoint strategy or comma list or 'all' [the checkpoint's decode.strategy]")
    p.add_argument("--dims", default="predicted",
                   help="cuboid dimensions: predicted, lifting (no dimension head), or both [predicted]")
    add_decode_arguments(p)
    p.add_argument("--symmetric", default=None,
                   help="symmetric categories [catpose.structures.SYMMETRIC_CATEGORIES]")
    p.add_argument("--max-frames", type=int, default=0, help="use only the first N frames (0 = all)")
    p.add_argument("--no-plane", action="store_true",
                   help="do not use the ground plane for metric scale (the evaluator rescales instead)")
    p.add_argument("--backend", choices=("torch", "onnx"), default="torch",
                   help="network runtime: torch (default) or onnx (needed for .onnx weights; with a "
                        ".pt checkpoint it exports to a temporary ONNX file)")
    p.add_argument("--device", default="cpu", help="cpu, cuda or cuda:N [cpu]")
    add_threads_argument(p)
    p.add_argument("--skip-bad", action="store_true", help="skip unreadable records and continue")
    p.set_defaults(func=run_val)
