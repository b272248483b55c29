"""Contact sheet of a model's estimates over the ground truth, for frames of Objectron records.

    python scripts/prediction_sheet.py --data data/photoreal9_val/test/book --every 4 --max 8 \\
        --threshold 0.1 --out docs/images/books_photoreal_val_s13.jpg

One tile per frame: the ground-truth cuboids in green, the estimates (``catpose.viz.draw_poses``:
cuboid and axes) over them, and a caption with the top three detections (category, score).
``--weights`` and ``--threshold`` / ``--decode KEY=VALUE`` as for ``catpose val``; metric scale from
each frame's ground plane, as the evaluator's rescaling. Use val frames, not the test split.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import torch

from catpose.cli import CatposeError
from catpose.cli._args import decode_overrides
from catpose.data.objectron_records import iter_example_shard
from catpose.inference.predictor import Predictor
from catpose.viz.draw_pose import draw_poses
from catpose.viz.overlay import contact_sheet, draw_sample, write_png


def shards(data: Path) -> list[Path]:
    """The Example shards under ``data`` (a shard or a folder of them), sorted."""
    if data.is_file():
        return [data]
    found = sorted(p for p in data.rglob("*") if p.is_file() and "-of-" in p.name)
    if not found:
        raise CatposeError(f"{data}: no Objectron Example shards (files named *-NNNNN-of-NNNNN)")
    return found


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True, help="an Example shard or a folder of them")
    ap.add_argument("--weights", default="default", help="checkpoint, .onnx or bundled model name")
    ap.add_argument("--every", type=int, default=1, help="every N-th frame of each shard")
    ap.add_argument("--max", type=int, default=16, help="at most this many tiles")
    ap.add_argument("--cols", type=int, default=4)
    ap.add_argument("--threshold", type=float, default=None, help="centre-score threshold [the model's]")
    ap.add_argument("--decode", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", type=Path, required=True, help=".png, or .jpg (quality 85)")
    args = ap.parse_args(argv)
    if args.every < 1 or args.max < 1 or args.cols < 1:
        print("prediction_sheet.py: --every, --max and --cols must be >= 1", file=sys.stderr)
        return 2
    torch.set_num_threads(args.threads)
    try:
        from catpose.zoo import resolve_weights

        base = Predictor.from_checkpoint(resolve_weights(args.weights))
        decode = decode_overrides(base.decode_cfg, args.decode)
        if args.threshold is not None:
            decode = decode.replace(hm_threshold=args.threshold)
        predictor = Predictor(None, base.info, decode_cfg=decode, backend=base.backend)  # one load
        tiles, labels = [], []
        for shard in shards(args.data):
            for k, sample in enumerate(iter_example_shard(shard)):
                if k % args.every or len(tiles) >= args.max:
                    continue
                poses = predictor.predict(sample.image, sample.camera, plane=sample.plane)
                tiles.append(draw_poses(draw_sample(sample, labels=False, draw_indices=False, axes=False),
                                        poses, sample.camera))
                labels.append(" ".join(f"{p.category} {p.score:.2f}" for p in poses[:3]) or "none")
        if not tiles:
            raise CatposeError(f"{args.data}: no frames")
    except (CatposeError, ValueError, FileNotFoundError) as exc:
        print(f"prediction_sheet.py: {exc}", file=sys.stderr)
        return 1
    sheet = contact_sheet(tiles, cols=args.cols, labels=labels)
    if args.out.suffix.lower() in (".jpg", ".jpeg"):
        args.out.parent.mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(args.out), cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, 85])
    else:
        write_png(args.out, sheet)
    print(f"wrote {args.out} ({len(tiles)} frames)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
