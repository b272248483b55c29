"""Contact sheet of tracked videos: single-frame estimates vs a tracker, over the ground truth.

    python scripts/tracking_figure.py --data data/photoreal_trk --run runs/track_photoreal \\
        --modes single_frame,cue_seed --sequences cup/batch-900/0,cup/batch-900/3 \\
        --out docs/images/tracking_photoreal.jpg --scale 0.75

Reads the benchmark's ``OUT/<mode>.jsonl`` (``benchmarks/track_cue_eval.py``) and the frames of
``--data``; one row per (sequence, mode), one tile per frame: the ground-truth cuboid in green,
the mode's in its track colour (red for the untracked single-frame estimates).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import cv2
import numpy as np

from catpose.tracking.sources import iter_objectron
from catpose.viz.overlay import contact_sheet, draw_cuboid, track_color, write_png

GREEN, RED = (40, 220, 40), (235, 60, 40)


def _records(path: Path) -> dict[tuple[str, int], dict]:
    return {(d["sequence_id"], int(d["frame_id"])): d
            for d in (json.loads(s) for s in path.read_text().splitlines() if s.strip())}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True)
    ap.add_argument("--run", type=Path, required=True, help="folder with <mode>.jsonl and gt.jsonl")
    ap.add_argument("--modes", default="single_frame,cue_seed")
    ap.add_argument("--sequences", required=True, help="comma-separated sequence ids")
    ap.add_argument("--out", type=Path, required=True, help=".png, or .jpg (quality 85)")
    ap.add_argument("--scale", type=float, default=1.0, help="resize the sheet by this factor")
    args = ap.parse_args(argv)
    modes = [m for m in args.modes.split(",") if m]
    seqs = [s for s in args.sequences.split(",") if s]
    preds = {m: _records(args.run / f"{m}.jsonl") for m in modes}
    gts = _records(args.run / "gt.jsonl")
    frames = {}
    for f in iter_objectron(args.data):
        if f.sequence_id in seqs:
            frames.setdefault(f.sequence_id, []).append(f)
    missing = [s for s in seqs if s not in frames]
    if missing:
        raise SystemExit(f"sequences not in {args.data}: {missing}")
    tiles, labels, cols = [], [], 0
    for s in seqs:
        cols = max(cols, len(frames[s]))
        for m in modes:
            for f in frames[s]:
                key = (s, int(f.frame_id))
                img = f.image.copy()
                gt = gts[key]
                for o in gt["objects"]:
                    img = draw_cuboid(img, np.asarray(o["keypoints_2d"]), GREEN, None, draw_indices=False)
                for o in preds[m][key]["objects"]:
                    color = track_color(o["track_id"]) if "track_id" in o else RED
                    img = draw_cuboid(img, np.asarray(o["keypoints_2d"]), color, None, draw_indices=False)
                tiles.append(img)
                labels.append(f"{m} f{f.frame_id}")
    sheet = contact_sheet(tiles, cols=cols, labels=labels)
    if args.scale != 1.0:
        sheet = cv2.resize(sheet, (round(sheet.shape[1] * args.scale), round(sheet.shape[0] * args.scale)),
                           interpolation=cv2.INTER_AREA)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    if args.out.suffix.lower() in (".jpg", ".jpeg"):
        cv2.imwrite(str(args.out), np.ascontiguousarray(sheet[:, :, ::-1]), [cv2.IMWRITE_JPEG_QUALITY, 85])
    else:
        write_png(args.out, sheet)
    print(f"{len(tiles)} tiles → {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
