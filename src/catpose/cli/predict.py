"""``catpose predict``: 6-DoF poses for an image, a folder of images or a video.

Writes ``OUT/predictions.jsonl`` (the evaluator's prediction format, one line per frame, plus
``file`` and each object's ``subclass``: docs/formats.md) and ``OUT/overlays/`` (cuboid + axes
drawn on each frame). A folder is read recursively (hidden entries and the output folder left
out); ``overlays/`` mirrors its sub-folders and names each overlay after its whole input file
name (``a.jpg`` → ``overlays/a.jpg.png``), so no two collide. Outputs appear only when the
command succeeds: a failed run leaves the previous results as they were.

Intrinsics: ``--intrinsics`` are those of the first image (or of ``--intrinsics-size W,H``,
rescaled to each image's size). Without ``--intrinsics-size`` every image must have the first
image's size.

Example::

    catpose predict photo.jpg --weights best.pt --intrinsics 520,520,240,320 --out runs/predict/a
    catpose predict frames/ --weights best.pt --intrinsics 1400,1400,720,960 --object-height 0.11 --out out
    catpose predict clip.mp4 --weights model.onnx --backend onnx --intrinsics 520,520,240,320 --out out
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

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
    decode_changes,
    threshold_changes,
)

log = logging.getLogger(__name__)

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")
VIDEO_SUFFIXES = (".mp4", ".mov", ".avi", ".mkv", ".webm", ".m4v")

INTRINSICS_HELP = (
    "fx,fy,cx,cy: pinhole intrinsics in pixels of the input images (e.g. 520,520,240,320); "
    "for Objectron frames use the portrait conversion of camera/intrinsics "
    "(catpose.geometry.Camera.from_objectron)"
)


def parse_intrinsics(text: str) -> tuple[float, float, float, float]:
    """``"fx,fy,cx,cy"`` (pixels) → 4 floats, with a clear error otherwise."""
    parts = [p.strip() for p in text.split(",")]
    try:
        vals = tuple(float(p) for p in parts)
    except ValueError:
        vals = ()
    if len(vals) != 4 or not all(np.isfinite(vals)) or vals[0] <= 0 or vals[1] <= 0:
        raise CatposeError(f"--intrinsics: expected fx,fy,cx,cy (4 numbers, fx, fy > 0), got {text!r}")
    return vals  # type: ignore[return-value]


def parse_plane(text: str | None):
    """``"cx,cy,cz,nx,ny,nz"`` (Objectron camera frame, metres) → a Plane, or None; clear errors."""
    from catpose.structures import Plane

    if text is None:
        return None
    try:
        vals = [float(p) for p in text.split(",")]
    except ValueError:
        vals = []
    if len(vals) != 6 or not all(np.isfinite(vals)) or np.linalg.norm(vals[3:]) < 1e-9:
        raise CatposeError(f"--plane: expected cx,cy,cz,nx,ny,nz (6 numbers, a non-zero normal), got {text!r}")
    return Plane(np.array(vals[:3]), np.array(vals[3:]))


def parse_pair(text: str | None, name: str) -> tuple[int, int] | None:
    if text is None:
        return None
    try:
        w, h = (int(v) for v in text.split(","))
    except ValueError:
        raise CatposeError(f"{name}: expected W,H (two integers), got {text!r}") from None
    if w <= 0 or h <= 0:
        raise CatposeError(f"{name}: expected positive sizes, got {text!r}")
    return w, h


def check_principal_point(intr: tuple[float, float, float, float], size: tuple[int, int],
                          where: str) -> None:
    """Refuse a principal point outside the ``size`` = (W, H) image the intrinsics refer to."""
    _, _, cx, cy = intr
    w, h = size
    if not (0 <= cx <= w and 0 <= cy <= h):
        raise CatposeError(
            f"--intrinsics: principal point (cx, cy) = ({cx:g}, {cy:g}) lies outside the {w}x{h} "
            f"image ({where}); expected 0 <= cx <= {w}, 0 <= cy <= {h}. Intrinsics of another "
            f"image size? Give that size with --intrinsics-size W,H"
        )


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "predict",
        help="estimate 6-DoF object poses in images or a video",
        description=__doc__.split("\n\n")[0] + "\n\n" + __doc__.split("\n\n")[1],
    )
    p.add_argument("source", type=Path, help="an image file, a folder of images, or a video file")
    add_weights_argument(p)
    p.add_argument("--intrinsics", required=True, metavar="FX,FY,CX,CY", help=INTRINSICS_HELP)
    p.add_argument("--intrinsics-size", metavar="W,H",
                   help="image size the intrinsics refer to; rescaled to each image's size "
                        "(default: the first image's size, and every image must have it)")
    p.add_argument("--object-height", type=float, metavar="H",
                   help="known object height in metres (metric poses); default: relative (height 1)")
    p.add_argument("--plane", metavar="CX,CY,CZ,NX,NY,NZ",
                   help="the ground plane the objects stand on, for a fixed camera: a point and the "
                        "normal in the Objectron camera frame (x right, y up, z toward the viewer; "
                        "metres): metric poses, and with decode.upright boxes standing on it")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--backend", choices=("torch", "onnx"), default="torch",
                   help="network runtime: torch (default) or onnx (needed for .onnx weights; with a "
                        ".pt checkpoint it exports to a temporary ONNX file)")
    p.add_argument("--device", default="cpu", help="cpu, cuda or cuda:N (default cpu)")
    add_threads_argument(p)
    p.add_argument("--strategy", default=None,
                   help="keypoint strategy: displacement, heatmap, disp_heatmap, distance, sampling "
                        "(default: the checkpoint's decode.strategy)")
    p.add_argument("--pnp", default=None,
                   help="PnP solver: iterative, epnp, sqpnp (default: the checkpoint's decode.pnp_method)")
    p.add_argument("--lifting", action="store_true", help="keypoint lifting (ignore the dims head)")
    add_decode_arguments(p)
    p.add_argument("--sequence-id", help="sequence_id written to the JSONL (default: source name)")
    p.add_argument("--max-frames", type=int, default=0, help="stop after this many frames (0 = all)")
    p.add_argument("--no-overlays", action="store_true", help="do not write overlay images")
    p.add_argument("--skip-bad", action="store_true",
                   help="skip unreadable images (each named in a warning, counted in the summary) "
                        "instead of stopping")
    p.set_defaults(func=run)


@dataclass(frozen=True)
class Frame:
    """One input frame.

    Attributes:
        frame_id: index of the file in the sorted folder listing (skipped files keep theirs),
            or of the frame in the video.
        file: the input file, relative to the source folder (posix), or the source's name.
        overlay: path of its overlay, relative to ``OUT/overlays``.
        image: (H, W, 3) RGB uint8.
    """

    frame_id: int
    file: str
    overlay: str
    image: np.ndarray


@dataclass
class SkipLog:
    """Inputs left out with ``--skip-bad``: (file, reason)."""

    skipped: list[tuple[str, str]] = field(default_factory=list)


def list_images(folder: Path, exclude: tuple[Path, ...] = ()) -> list[Path]:
    """Image files under ``folder`` (recursively, sorted by relative path); hidden entries and
    anything under ``exclude`` left out."""
    excluded = [e.resolve() for e in exclude]
    out = []
    for f in folder.rglob("*"):
        rel = f.relative_to(folder)
        if any(part.startswith(".") for part in rel.parts):
            continue
        if f.suffix.lower() not in IMAGE_SUFFIXES or not f.is_file():
            continue
        r = f.resolve()
        if any(r == e or e in r.parents for e in excluded):
            continue
        out.append(f)
    return sorted(out, key=lambda p: p.relative_to(folder).as_posix())


def iter_frames(source: Path, max_frames: int = 0, *, skip_bad: bool = False,
                skips: SkipLog | None = None, exclude: tuple[Path, ...] = ()) -> Iterator[Frame]:
    """The frames of an image, a folder of images (recursively) or a video.

    With ``skip_bad`` an unreadable image is logged, recorded in ``skips`` and left out;
    otherwise it is an error naming the file. ``max_frames`` counts frames yielded.
    """
    skips = skips if skips is not None else SkipLog()
    if not source.exists():
        raise FileNotFoundError(f"{source}: no such file or folder")
    if source.is_dir():
        files = list_images(source, exclude)
        if not files:
            raise CatposeError(f"{source}: no images ({', '.join(IMAGE_SUFFIXES)}) in this folder")
        n = 0
        for i, f in enumerate(files):
            if max_frames and n >= max_frames:
                return
            rel = f.relative_to(source).as_posix()
            image = _read_image_or_skip(f, rel, skip_bad, skips)
            if image is not None:
                n += 1
                yield Frame(i, rel, rel + ".png", image)
        return
    suffix = source.suffix.lower()
    if suffix in IMAGE_SUFFIXES:
        image = _read_image_or_skip(source, source.name, skip_bad, skips)
        if image is not None:
            yield Frame(0, source.name, source.name + ".png", image)
    elif suffix in VIDEO_SUFFIXES:
        yield from _read_video(source, max_frames, skip_bad, skips)
    else:
        raise CatposeError(
            f"{source}: unknown file type {suffix!r}; expected an image ({', '.join(IMAGE_SUFFIXES)}), "
            f"a video ({', '.join(VIDEO_SUFFIXES)}) or a folder of images"
        )


def _read_image_or_skip(path: Path, rel: str, skip_bad: bool, skips: SkipLog) -> np.ndarray | None:
    try:
        return read_image(path)
    except CatposeError as exc:
        if not skip_bad:
            raise CatposeError(f"{exc} (--skip-bad skips such files)") from None
        log.warning("skipped %s", exc)
        skips.skipped.append((rel, str(exc)))
        return None


def read_image(path: Path) -> np.ndarray:
    import cv2

    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise CatposeError(f"{path}: cannot read this image (corrupt or unsupported format)")
    return np.ascontiguousarray(img[:, :, ::-1])


def _read_video(path: Path, max_frames: int, skip_bad: bool, skips: SkipLog) -> Iterator[Frame]:
    import av

    try:
        container = av.open(str(path))
    except Exception as exc:  # PyAV raises several error types
        raise CatposeError(f"{path}: cannot open this video ({type(exc).__name__}: {exc})") from None
    with container:
        if not container.streams.video:
            raise CatposeError(f"{path}: no video stream")
        frames = container.decode(video=0)
        i = 0
        while not max_frames or i < max_frames:
            try:
                frame = next(frames)
            except StopIteration:
                return
            except Exception as exc:  # av.error.* on corrupt data
                msg = f"{path}: cannot decode frame {i} ({type(exc).__name__}: {exc})"
                if not skip_bad:
                    raise CatposeError(msg + " (--skip-bad keeps the frames before it)") from None
                log.warning("skipped the rest of the video: %s", msg)
                skips.skipped.append((path.name, msg))
                return
            yield Frame(i, path.name, f"frame_{i:06d}.png", frame.to_ndarray(format="rgb24"))
            i += 1


class _Cameras:
    """Per-frame intrinsics from ``--intrinsics`` (and ``--intrinsics-size``), checked."""

    def __init__(self, intr: tuple[float, float, float, float], size: tuple[int, int] | None):
        self.intr, self.size, self.first = intr, size, None
        if size is not None:
            check_principal_point(intr, size, "the --intrinsics-size")

    def __call__(self, frame: Frame):
        from catpose.geometry.camera import Camera

        h, w = frame.image.shape[:2]
        if self.size is not None:
            W, H = self.size
            if abs(w / h - W / H) > 0.01 * W / H:
                log.warning("%s: %dx%d has another aspect ratio than --intrinsics-size %dx%d; "
                            "the intrinsics are scaled anisotropically", frame.file, w, h, W, H)
            return Camera(*self.intr, W, H).resized(w, h)
        if self.first is None:
            check_principal_point(self.intr, (w, h), f"the size of the first image, {frame.file}")
            self.first = (w, h, frame.file)
        elif (w, h) != self.first[:2]:
            fw, fh, ffile = self.first
            raise CatposeError(
                f"{frame.file}: image is {w}x{h}, expected {fw}x{fh} like {ffile} (the size "
                f"--intrinsics refers to); give --intrinsics-size W,H to rescale the intrinsics "
                f"to each image"
            )
        return Camera(*self.intr, w, h)


def prediction_line(record, frame: Frame, poses) -> dict:
    """One ``predictions.jsonl`` line: the evaluator's record plus ``file`` and each object's
    ``subclass`` (null when the model has none for its category)."""
    d = record.to_json()
    line = {"sequence_id": d.pop("sequence_id"), "frame_id": d.pop("frame_id"), "file": frame.file}
    line.update(d)
    for obj, pose in zip(line["objects"], poses, strict=True):
        obj["subclass"] = pose.subclass
    return line


def run(args: argparse.Namespace) -> int:
    from catpose.evaluation.formats import FrameRecord, frame_record_from_poses
    from catpose.inference.predictor import Predictor
    from catpose.io import staged_dir
    from catpose.viz.draw_pose import draw_poses

    cameras = _Cameras(parse_intrinsics(args.intrinsics),
                       parse_pair(args.intrinsics_size, "--intrinsics-size"))
    if args.object_height is not None and not (args.object_height > 0 and np.isfinite(args.object_height)):
        raise CatposeError(f"--object-height: expected a positive number of metres, got {args.object_height}")
    plane = parse_plane(args.plane)
    check_count(args.max_frames, "--max-frames")
    check_in_file(args.weights, "--weights")
    if not args.source.exists():
        raise FileNotFoundError(f"{args.source}: no such file or folder")
    out = check_out_dir(args.out)
    device = check_device(args.device, args.backend)
    apply_threads(args.threads)
    given = {"strategy": args.strategy, "pnp_method": args.pnp, "dims_mode": "lifting" if args.lifting else None}
    changes = {k: v for k, v in given.items() if v is not None}  # over the checkpoint's decode section
    changes |= threshold_changes(args.threshold)
    changes |= decode_changes(args.decode)
    predictor = Predictor.from_checkpoint(args.weights, backend=args.backend, device=device,
                                          decode_cfg=changes)
    seq = args.sequence_id or args.source.stem
    if args.object_height is None and plane is None:
        log.info("no --object-height or --plane: poses are relative (object height 1, scale_source 'none')")
    skips = SkipLog()
    n, n_obj, t0 = 0, 0, time.perf_counter()
    with staged_dir(out, replace_dirs=("overlays",)) as stage:
        lines = []
        for frame in iter_frames(args.source, args.max_frames, skip_bad=args.skip_bad, skips=skips,
                                 exclude=(out,)):
            camera = cameras(frame)
            poses = predictor.predict(frame.image, camera, object_height=args.object_height, plane=plane)
            n_obj += len(poses)
            record = frame_record_from_poses(FrameRecord(seq, frame.frame_id, (), camera), poses)
            lines.append(json.dumps(prediction_line(record, frame, poses), separators=(",", ":")))
            if not args.no_overlays:
                _write_overlay(stage / "overlays" / frame.overlay,
                               draw_poses(frame.image, poses, camera))
            log.debug("%s: %d objects", frame.file, len(poses))
            n += 1
        if n == 0:
            raise CatposeError(f"{args.source}: no readable frame (skipped {len(skips.skipped)})")
        (stage / "predictions.jsonl").write_text("".join(x + "\n" for x in lines), encoding="utf-8")
    dt = time.perf_counter() - t0
    skipped = f", skipped {len(skips.skipped)}: {', '.join(f for f, _ in skips.skipped)}" if skips.skipped else ""
    print(f"{n} frames, {n_obj} objects ({dt / max(n, 1) * 1000:.0f} ms/frame){skipped} "
          f"→ {out / 'predictions.jsonl'}")
    if not args.no_overlays:
        print(f"overlays → {out / 'overlays'}")
    return 0


def _write_overlay(path: Path, image_rgb: np.ndarray) -> None:
    import cv2

    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), image_rgb[:, :, ::-1]):
        raise CatposeError(f"{path}: could not write the overlay image")
