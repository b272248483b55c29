"""``catpose baseline``: run a real-trained peer model and write the evaluator's predictions.

``catpose baseline mediapipe INPUT --category cup --out DIR`` runs MediaPipe's Objectron
(``make baseline-mediapipe`` first) on an image, a folder of images, a video (``--intrinsics``
required) or Objectron data (a TFRecord shard, raw sequence or folder of them: the intrinsics come
from each record), lifts its 2D landmarks with the frame's intrinsics and writes
``DIR/predictions.jsonl`` (score it with ``catpose eval``), ``DIR/timing.csv`` and
``DIR/summary.json``.

Example::

    catpose baseline mediapipe data/synth9/test/cup --category cup --out runs/baseline/mp_cup
    catpose data export-gt data/synth9/test/cup --out runs/baseline/gt_cup.jsonl
    catpose eval --gt runs/baseline/gt_cup.jsonl --pred runs/baseline/mp_cup/predictions.jsonl
    catpose baseline mediapipe clip.mp4 --category shoe --intrinsics 520,520,240,320 --tracking --out out
"""

from __future__ import annotations

import argparse
import logging
from collections.abc import Iterator
from pathlib import Path

from catpose.cli import CatposeError

log = logging.getLogger(__name__)


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "baseline",
        help="run a real-trained peer model (MediaPipe Objectron) and write evaluator predictions",
        description=__doc__.splitlines()[0],
    )
    sub = p.add_subparsers(dest="baseline_command", metavar="MODEL")
    sub.required = True
    mp = sub.add_parser(
        "mediapipe",
        help="MediaPipe's legacy Objectron (shoe, chair, cup, camera); `make baseline-mediapipe` first",
        description="Run MediaPipe Objectron on INPUT and lift its 2D landmarks with the frame's "
        "intrinsics (keypoint lifting, height-1 boxes; the evaluator's ground plane sets the scale).",
    )
    mp.add_argument("input", type=Path, help="image, folder of images, video, or Objectron data")
    mp.add_argument("--category", required=True, help="shoe, chair, cup or camera")
    mp.add_argument("--out", type=Path, required=True, help="output folder")
    mp.add_argument("--intrinsics", help="fx,fy,cx,cy in pixels (images/videos; Objectron data has its own)")
    mp.add_argument("--intrinsics-size", metavar="W,H",
                    help="image size the intrinsics refer to; rescaled to each frame (default: as given)")
    mode = mp.add_mutually_exclusive_group()
    mode.add_argument("--static", dest="mode", action="store_const", const="static",
                      help="run the detector on every frame (default)")
    mode.add_argument("--tracking", dest="mode", action="store_const", const="tracking",
                      help="MediaPipe's tracking mode (frames in video order; reset per sequence)")
    mp.set_defaults(mode="static")
    mp.add_argument("--min-detection-confidence", type=float, default=0.5,
                    help="MediaPipe's 2D detector threshold (default 0.5)")
    mp.add_argument("--venv", type=Path,
                    help="the MediaPipe virtual environment (default .venv-mediapipe or $CATPOSE_MEDIAPIPE_VENV)")
    mp.add_argument("--sequence-id", help="sequence_id for image/video input (default: input name)")
    mp.add_argument("--max-frames", type=int, default=0, help="stop after this many frames (0 = all)")
    mp.set_defaults(func=run_mediapipe)


def _is_media(path: Path) -> bool:
    from catpose.cli.predict import IMAGE_SUFFIXES, VIDEO_SUFFIXES

    if path.is_dir():
        return any(f.suffix.lower() in IMAGE_SUFFIXES for f in path.iterdir())
    return path.suffix.lower() in IMAGE_SUFFIXES + VIDEO_SUFFIXES


def _media_frames(args: argparse.Namespace) -> Iterator:
    from catpose.baselines.mediapipe import InputFrame
    from catpose.cli.predict import (
        IMAGE_SUFFIXES,
        iter_frames,
        parse_intrinsics,
        parse_pair,
        read_image,
    )
    from catpose.geometry.camera import Camera

    fx, fy, cx, cy = parse_intrinsics(args.intrinsics)
    intr_size = parse_pair(args.intrinsics_size, "--intrinsics-size")
    seq = args.sequence_id or args.input.stem

    def camera(w: int, h: int) -> Camera:
        if intr_size is not None:
            return Camera(fx, fy, cx, cy, *intr_size).resized(w, h)
        return Camera(fx, fy, cx, cy, w, h)

    src = args.input
    if src.is_dir() or src.suffix.lower() in IMAGE_SUFFIXES:  # image files: hand over their paths
        files = [src] if src.is_file() else sorted(
            f for f in src.iterdir() if f.suffix.lower() in IMAGE_SUFFIXES)
        for i, f in enumerate(files):
            if args.max_frames and i >= args.max_frames:
                return
            # decoded as `catpose predict` and the runner do (cv2: EXIF orientation applied)
            h, w = read_image(f).shape[:2]
            yield InputFrame(seq, i, camera(w, h), path=f)
        return
    for i, _name, image in iter_frames(src, args.max_frames):
        h, w = image.shape[:2]
        yield InputFrame(seq, i, camera(w, h), image=image)


def _objectron_frames(args: argparse.Namespace) -> Iterator:
    from catpose.baselines.mediapipe import InputFrame
    from catpose.data import read_samples

    if args.intrinsics is not None:
        raise CatposeError(
            f"--intrinsics: not used for Objectron data ({args.input}): each record carries its own"
        )
    for i, s in enumerate(read_samples(args.input)):
        if args.max_frames and i >= args.max_frames:
            return
        cat = s.objects[0].category if s.objects else None
        yield InputFrame(s.sequence_id, int(s.frame_id), s.camera, image=s.image, category=cat)


def run_mediapipe(args: argparse.Namespace) -> int:
    from catpose.baselines.mediapipe import (
        CATEGORY_MODELS,
        MediaPipeError,
        find_python,
        run_baseline,
    )

    if args.category not in CATEGORY_MODELS:
        raise CatposeError(
            f"--category {args.category!r}: MediaPipe Objectron has models for "
            f"{', '.join(CATEGORY_MODELS)} only"
        )
    if not args.input.exists():
        raise FileNotFoundError(f"{args.input}: no such file or folder")
    if not 0.0 <= args.min_detection_confidence <= 1.0:
        raise CatposeError(f"--min-detection-confidence: expected a number in [0, 1], got {args.min_detection_confidence}")
    try:
        python = find_python(args.venv)
        frames = _media_frames(args) if _is_media(args.input) else _objectron_frames(args)
        res = run_baseline(
            frames, args.category, args.out, python=python, mode=args.mode,
            min_detection_confidence=args.min_detection_confidence,
        )
    except MediaPipeError as exc:
        raise CatposeError(str(exc)) from None
    print(
        f"{res.num_frames} frames, {res.num_objects} objects; MediaPipe {res.mediapipe_ms_mean:.1f} ms/frame "
        f"(median {res.mediapipe_ms_median:.1f}), lifting {res.lifting_ms_mean:.2f} ms/frame"
        + (f"; {res.failed_lifts} detection(s) could not be lifted" if res.failed_lifts else "")
        + f" → {res.predictions}"
    )
    return 0
