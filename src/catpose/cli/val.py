"""``catpose val``: score a trained estimator on an Objectron-format dataset (any form).

Runs the predictor on every frame (metric scale from the frame's ground plane, as the Objectron
protocol does), writes ``gt.jsonl`` and one ``pred_<variant>.jsonl`` per decoding variant, the
evaluator's full report per variant (Markdown/CSV/JSON tables, per-frame errors, AP curves), and
prints the seed's table. With several ``--strategy`` values (or ``all``) and/or ``--dims``
values it also prints the ablation table (AP @ 0.5 3D IoU per category per variant), like the
seed's decoding-strategy and dimension-strategy ablations.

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
    add_weights_argument,
    check_count,
    check_device,
    check_in_file,
    check_out_dir,
)

log = logging.getLogger(__name__)


def _variants(strategies: str, dims: str) -> list[tuple[str, str]]:
    from catpose.inference.config import KEYPOINT_STRATEGIES

    names = list(KEYPOINT_STRATEGIES) if strategies == "all" else [s.strip() for s in strategies.split(",")]
    for s in names:
        if s not in KEYPOINT_STRATEGIES:
            raise CatposeError(f"--strategy: unknown {s!r}; expected one of {', '.join(KEYPOINT_STRATEGIES)} or 'all'")
    modes = [d.strip() for d in dims.split(",")]
    for d in modes:
        if d not in ("predicted", "lifting"):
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
    from catpose.evaluation.formats import frame_record_from_poses, frame_record_from_sample
    from catpose.evaluation.report import summary_text
    from catpose.inference.config import DecodeConfig
    from catpose.inference.predictor import Predictor
    from catpose.io import staged_dir

    variants = _variants(args.strategy, args.dims)
    check_count(args.max_frames, "--max-frames")
    check_in_file(args.weights, "--weights")
    out = check_out_dir(args.out)
    device = check_device(args.device, args.backend)
    frames = _load_frames(args.data, args.max_frames, args.skip_bad)
    gt = [frame_record_from_sample(s) for s in frames]
    symmetric = tuple(c.strip() for c in args.symmetric.split(",") if c.strip())

    base = Predictor.from_checkpoint(args.weights, backend=args.backend, device=device)
    results = {}
    with staged_dir(out) as stage:  # every file of the run, or none
        write_jsonl(stage / "gt.jsonl", gt)
        for strategy, dims in variants:
            name = strategy if dims == "predicted" else f"{strategy}+{dims}"
            cfg = DecodeConfig(strategy=strategy, dims_mode=dims, hm_threshold=args.threshold)
            predictor = Predictor(None, base.info, decode_cfg=cfg, backend=base.backend)
            preds = []
            for sample in tqdm(frames, desc=f"predict [{name}]", unit="frame"):
                plane = None if args.no_plane else sample.plane
                poses = predictor.predict(sample.image, sample.camera, plane=plane)
                preds.append(frame_record_from_poses(sample, poses))
            write_jsonl(stage / f"pred_{name}.jsonl", preds)
            ev = ObjectronEvaluator(symmetric=symmetric)
            ev.reset()
            for g, p in zip(gt, preds, strict=True):
                ev.process(g, p)
            result = ev.evaluate()
            write_report(result, stage / name, "ranked")
            results[name] = result
        if len(results) > 1:
            (stage / "ablation.md").write_text(ablation_table(results) + "\n", encoding="utf-8")

    first = "disp_heatmap" if "disp_heatmap" in results else next(iter(results))  # the default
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
    p.add_argument("--strategy", default="disp_heatmap",
                   help="keypoint strategy or comma list or 'all' [disp_heatmap]")
    p.add_argument("--dims", default="predicted",
                   help="cuboid dimensions: predicted, lifting (no dimension head), or both [predicted]")
    p.add_argument("--threshold", type=float, default=0.3, help="centre heatmap threshold [0.3]")
    p.add_argument("--symmetric", default="bottle,cup", help="symmetric categories [bottle,cup]")
    p.add_argument("--max-frames", type=int, default=0, help="use only the first N frames (0 = all)")
    p.add_argument("--no-plane", action="store_true",
                   help="do not use the ground plane for metric scale (the evaluator rescales instead)")
    p.add_argument("--backend", choices=("torch", "onnx"), default=None,
                   help="network runtime (default: onnx for .onnx weights, else torch)")
    p.add_argument("--device", default="cpu", help="cpu, cuda or cuda:N [cpu]")
    p.add_argument("--skip-bad", action="store_true", help="skip unreadable records and continue")
    p.set_defaults(func=_main)


def _main(args: argparse.Namespace) -> int:
    if args.backend is None:
        args.backend = "onnx" if str(args.weights).endswith(".onnx") else "torch"
    return run_val(args)
