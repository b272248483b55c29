"""Learning speed: AP @ 0.5 3D IoU of a run's time snapshots on held-out frames, as a table.

    .venv/bin/python benchmarks/learning_speed.py --run runs/cpu_cup_mug_shoe --data data/synth_cs/test
    .venv/bin/python benchmarks/learning_speed.py --run runs/A --run runs/B --data ... --out table.md

A run keeps weights-only ``snap_NNNmin.pt`` at each ``train.snapshot_min`` minute of training
time (``catpose.engine.hooks.SnapshotHook``); ``best.pt`` is chosen on ``data.val`` during
training, so scoring the snapshots on the test split keeps the test frames out of model
selection. Each snapshot is scored with the training loop's own ``evaluate_model`` (the
project's predictor and Objectron evaluator, metric scale from each frame's ground plane,
symmetric categories best of 100 rotations, mugs not symmetric). Prints one Markdown row per
snapshot: training minutes, images seen, mean and per-category AP @ 0.5, AP 2D, AP azimuth, and
false positives per negative frame (mean over categories; a frame without an instance of the
category that gets a detection of it at the checkpoint's threshold).
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import torch

from catpose.engine.training_data import load_frames
from catpose.engine.validation import evaluate_model
from catpose.models import load_checkpoint

SNAP = re.compile(r"snap_(\d+)min\.pt$")


def snapshots(run: Path) -> list[tuple[int, Path]]:
    """(minute, path) of every snapshot of ``run``, by minute."""
    found = [(int(m.group(1)), p) for p in run.glob("snap_*min.pt") if (m := SNAP.search(p.name))]
    return sorted(found)


def score_run(run: Path, frames, device: torch.device, minutes=None) -> list[dict]:
    rows = []
    for minute, path in snapshots(run):
        if minutes and minute not in minutes:
            continue
        model, cfg, extra = load_checkpoint(path, map_location=device)
        metrics = evaluate_model(model.to(device), cfg, frames, device)
        rows.append({"run": run.name, "minute": minute, "train_min": extra.get("train_time_s", 0) / 60,
                     "images": int(extra.get("images", 0)), "categories": cfg.model.output_categories,
                     **metrics})
        print(f"{run.name} {path.name}: AP@0.5 {metrics['ap_iou50']:.4f}", file=sys.stderr, flush=True)
    return rows


def table(rows: list[dict], n_frames: int, data: str) -> str:
    cats = list(dict.fromkeys(c for r in rows for c in r["categories"]))
    head = ["run", "training min", "images seen", "mean AP@0.5", *cats, "AP 2D", "AP azimuth", "FP / neg. frame"]
    out = [f"AP on {n_frames} frames of {data}", "",
           "| " + " | ".join(head) + " |", "|" + "---|" * 2 + "---:|" * (len(head) - 2)]
    for r in rows:
        per_cat = [f"{r[f'ap_iou50_{c}']:.3f}" if f"ap_iou50_{c}" in r else "–" for c in cats]
        out.append("| " + " | ".join([r["run"], f"{r['minute']}", f"{r['images']:,}", f"{r['ap_iou50']:.3f}",
                                       *per_cat, f"{r.get('ap_2d', float('nan')):.3f}",
                                       f"{r.get('ap_azimuth', float('nan')):.3f}",
                                       f"{r.get('fp_neg', float('nan')):.3f}"]) + " |")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", action="append", required=True, type=Path, help="run folder(s) with snap_*.pt")
    ap.add_argument("--data", required=True, nargs="+", help="held-out Objectron-form data (files/folders/globs)")
    ap.add_argument("--max-frames", type=int, default=0, help="evenly subsample to this many frames (0 = all)")
    ap.add_argument("--minutes", type=lambda s: {int(m) for m in s.split(",")}, default=None,
                    help="only these snapshots, e.g. 60,120 (default: all)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", type=Path, help="also write the table here")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    missing = [str(r) for r in args.run if not snapshots(r)]
    if missing:
        print(f"error: no snap_NNNmin.pt in {', '.join(missing)} (set train.snapshot_min)", file=sys.stderr)
        return 2
    frames = load_frames(args.data, max_frames=args.max_frames)
    if not frames:
        print(f"error: no frames in {' '.join(args.data)}", file=sys.stderr)
        return 2
    rows = [r for run in args.run for r in score_run(run, frames, torch.device("cpu"), args.minutes)]
    text = table(rows, len(frames), " ".join(args.data))
    print(text)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
