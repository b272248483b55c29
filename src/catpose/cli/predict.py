"""``catpose predict``: 6-DoF poses for an image, a folder of images or a video.

Writes ``OUT/predictions.jsonl`` (the evaluator's prediction format, one line per frame) and
``OUT/overlays/*.png`` (cuboid + axes drawn on each frame).

Example::

    catpose predict photo.jpg --weights best.pt --intrinsics 520,520,240,320 --out runs/predict/a
    catpose predict frames/ --weights best.pt --intrinsics 1400,1400,720,960 --object-height 0.11 --out out
    catpose predict clip.mp4 --weights model.onnx --backend onnx --intrinsics 520,520,240,320 --out out
"""

from __future__ import annotations

import argparse
import logging
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from catpose.cli import CatposeError

log = logging.getLogger(__name__)

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")
VIDEO_SUFFIXES = (".mp4", ".mov", ".avi", ".mkv", ".webm", ".m4v")


def parse_intrinsics(text: str | None) -> tuple[float, float, float, float]:
    """``"fx,fy,cx,cy"`` (pixels) → 4 floats, with a clear error otherwise."""
    if text is None:
        raise CatposeError(
            "--intrinsics fx,fy,cx,cy is required: the pinhole intrinsics in pixels of the input "
            "images (e.g. --intrinsics 520,520,240,320). Without them no 3D pose can be computed; "
            "for Objectron frames use the portrait conversion of camera/intrinsics "
            "(catpose.geometry.Camera.from_objectron)"
        )
    parts = [p.strip() for p in text.split(",")]
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        vals = ()
    if len(vals) != 4 or not all(np.isfinite(vals)) or vals[0] <= 0 or vals[1] <= 0:
        raise CatposeError(f"--intrinsics: expected fx,fy,cx,cy (4 numbers, fx, fy > 0), got {text!r}")
    return vals  # type: ignore[return-value]


def _pair(text: str | None, name: str) -> tuple[int, int] | None:
    if text is None:
        return None
    try:
        w, h = (int(v) for v in text.split(","))
    except ValueError:
        raise CatposeError(f"{name}: expected W,H (two integers), got {text!r}") from None
    if w <= 0 or h <= 0:
        raise CatposeError(f"{name}: expected positive sizes, got {text!r}")
    return w, h


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "predict",
        help="estimate 6-DoF object poses in images or a video",
        description=__doc__.splitlines()[0],
    )
    p.add_argument("source", type=Path, help="an image file, a folder of images, or a video file")
    p.add_argument("--weights", type=Path, required=True, help="checkpoint (.pt) or exported model (.onnx)")
    p.add_argument("--intrinsics", help="fx,fy,cx,cy in pixels of the input images (required)")
    p.add_argument("--intrinsics-size", metavar="W,H",
                   help="image size the intrinsics refer to; rescaled to each frame (default: as given)")
    p.add_argument("--object-height", type=float, metavar="H",
                   help="known object height in metres (metric poses); default: relative (height 1)")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--backend", choices=("torch", "onnx"), default="torch",
                   help="network runtime: torch (default) or onnx (needed for .onnx weights; with a "
                        ".pt checkpoint it exports to a temporary ONNX file)")
    p.add_argument("--device", default="cpu", help="cpu or cuda (default cpu)")
    p.add_argument("--strategy", default=None,
                   help="keypoint strategy: displacement, heatmap, disp_heatmap, distance, sampling "
                        "(default: the checkpoint's decode.strategy)")
    p.add_argument("--pnp", default=None,
                   help="PnP solver: iterative, epnp, sqpnp (default: the checkpoint's decode.pnp_method)")
    p.add_argument("--lifting", action="store_true", help="keypoint lifting (ignore the dims head)")
    p.add_argument("--threshold", type=float, default=None,
                   help="centre score threshold (default: the checkpoint's decode.hm_threshold)")
    p.add_argument("--sequence-id", help="sequence_id written to the JSONL (default: source name)")
    p.add_argument("--max-frames", type=int, default=0, help="stop after this many frames (0 = all)")
    p.add_argument("--no-overlays", action="store_true", help="do not write overlay images")
    p.set_defaults(func=run)


def iter_frames(source: Path, max_frames: int = 0) -> Iterator[tuple[int, str, np.ndarray]]:
    """(frame_id, name, RGB uint8 image) for an image, a folder of images or a video."""
    if not source.exists():
        raise FileNotFoundError(f"{source}: no such file or folder")
    if source.is_dir():
        files = sorted(f for f in source.iterdir() if f.suffix.lower() in IMAGE_SUFFIXES)
        if not files:
            raise CatposeError(f"{source}: no images ({', '.join(IMAGE_SUFFIXES)}) in this folder")
        for i, f in enumerate(files):
            if max_frames and i >= max_frames:
                return
            yield i, f.stem, _read_image(f)
        return
    suffix = source.suffix.lower()
    if suffix in IMAGE_SUFFIXES:
        yield 0, source.stem, _read_image(source)
    elif suffix in VIDEO_SUFFIXES:
        yield from _read_video(source, max_frames)
    else:
        raise CatposeError(
            f"{source}: unknown file type {suffix!r}; expected an image ({', '.join(IMAGE_SUFFIXES)}), "
            f"a video ({', '.join(VIDEO_SUFFIXES)}) or a folder of images"
        )


def _read_image(path: Path) -> np.ndarray:
    import cv2

    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise CatposeError(f"{path}: cannot read this image (corrupt or unsupported format)")
    return np.ascontiguousarray(img[:, :, ::-1])


def _read_video(path: Path, max_frames: int) -> Iterator[tuple[int, str, np.ndarray]]:
    import av

    try:
        container = av.open(str(path))
    except Exception as exc:  # PyAV raises several error types
        raise CatposeError(f"{path}: cannot open this video ({type(exc).__name__}: {exc})") from None
    with container:
        if not container.streams.video:
            raise CatposeError(f"{path}: no video stream")
        for i, frame in enumerate(container.decode(video=0)):
            if max_frames and i >= max_frames:
                return
            yield i, f"frame_{i:06d}", frame.to_ndarray(format="rgb24")


def run(args: argparse.Namespace) -> int:
    from catpose.evaluation.formats import FrameRecord, frame_record_from_poses, write_jsonl
    from catpose.geometry.camera import Camera
    from catpose.inference.predictor import Predictor
    from catpose.viz.draw_pose import draw_poses

    fx, fy, cx, cy = parse_intrinsics(args.intrinsics)
    intr_size = _pair(args.intrinsics_size, "--intrinsics-size")
    if args.object_height is not None and not (args.object_height > 0 and np.isfinite(args.object_height)):
        raise CatposeError(f"--object-height: expected a positive number of metres, got {args.object_height}")
    if not args.weights.is_file():
        raise FileNotFoundError(f"--weights {args.weights}: no such file")
    given = {"hm_threshold": args.threshold, "strategy": args.strategy, "pnp_method": args.pnp,
             "dims_mode": "lifting" if args.lifting else None}
    changes = {k: v for k, v in given.items() if v is not None}  # over the checkpoint's decode section
    predictor = Predictor.from_checkpoint(args.weights, backend=args.backend, device=args.device,
                                         decode_cfg=changes)
    seq = args.sequence_id or args.source.stem
    out = Path(args.out)
    overlay_dir = out / "overlays"
    if not args.no_overlays:
        overlay_dir.mkdir(parents=True, exist_ok=True)
    if args.object_height is None:
        log.info("no --object-height: poses are relative (object height 1, scale_source 'none')")
    records, n_obj, t0 = [], 0, time.perf_counter()
    for frame_id, name, image in iter_frames(args.source, args.max_frames):
        h, w = image.shape[:2]
        if intr_size is not None:
            camera = Camera(fx, fy, cx, cy, *intr_size).resized(w, h)
        else:
            camera = Camera(fx, fy, cx, cy, w, h)
        poses = predictor.predict(image, camera, object_height=args.object_height)
        n_obj += len(poses)
        records.append(frame_record_from_poses(FrameRecord(seq, frame_id, (), camera), poses))
        if not args.no_overlays:
            import cv2

            overlay = draw_poses(image, poses, camera)
            cv2.imwrite(str(overlay_dir / f"{name}.png"), overlay[:, :, ::-1])
        log.debug("%s: %d objects", name, len(poses))
    n = write_jsonl(out / "predictions.jsonl", records)
    dt = time.perf_counter() - t0
    print(f"{n} frames, {n_obj} objects ({dt / max(n, 1) * 1000:.0f} ms/frame) → {out / 'predictions.jsonl'}")
    if not args.no_overlays:
        print(f"overlays → {overlay_dir}")
    return 0
