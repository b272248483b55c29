"""``catpose data``: look at Objectron data in any form (inspect, show, export-gt)."""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path

from catpose.cli import CatposeError


def _non_negative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {value}")
    return value


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "data",
        help="inspect / draw / export Objectron data (records, sequences or raw videos)",
        description="Work with Objectron data in any of its three forms (detected from the files).",
    )
    sub = p.add_subparsers(dest="data_command", metavar="ACTION")
    sub.required = True

    ins = sub.add_parser(
        "inspect",
        help="what is there: forms, categories, sequences, frames, objects",
        description=(
            "Summarise PATH (a file or folder; form detected). With --json: one JSON object per "
            "frame with sequence_id, frame_id, image_size [w,h], intrinsics {fx,fy,cx,cy} (portrait "
            "px, OpenCV) and objects [{category, keypoints_2d (9x2 px), keypoints_3d (9x3, Objectron "
            "camera frame, m), scale, visibility}]."
        ),
    )
    ins.add_argument("path", help="TFRecord shard, raw annotation .pbdata, or a folder of them")
    ins.add_argument("--json", action="store_true", help="print one JSON object per frame")
    ins.add_argument(
        "--limit", type=_non_negative_int, default=0, help="stop after N frames (0 = all)"
    )
    ins.add_argument(
        "--skip-bad", action="store_true", help="skip corrupt records/frames and report how many"
    )
    ins.set_defaults(func=_inspect)

    show = sub.add_parser(
        "show",
        help="draw one frame with its ground-truth cuboids, axes and keypoint indices",
        description="Write frame N of PATH (in reading order, from 0) with GT cuboids drawn, as PNG.",
    )
    show.add_argument("path", help="TFRecord shard, raw annotation .pbdata, or a folder of them")
    show.add_argument(
        "--frame", type=int, default=0, help="frame index in reading order (default 0)"
    )
    show.add_argument("--out", required=True, help="output PNG path")
    show.add_argument(
        "--scale-to", type=int, default=480, help="upscale so the short side is at least this (px)"
    )
    show.add_argument("--no-indices", action="store_true", help="do not write keypoint indices")
    show.add_argument("--skip-bad", action="store_true", help="skip corrupt records/frames")
    show.set_defaults(func=_show)

    exp = sub.add_parser(
        "export-gt",
        help="write the evaluator's ground-truth JSONL",
        description="Write one ground-truth JSON line per frame of PATH, in the evaluator's format.",
    )
    exp.add_argument("path")
    exp.add_argument("--out", required=True, help="output .jsonl")
    exp.add_argument("--skip-bad", action="store_true", help="skip corrupt records/frames")
    exp.set_defaults(func=_export)


def _check_path(path: str) -> Path:
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"{p}: no such file or folder")
    return p


def _frame_json(s) -> dict:
    return {
        "sequence_id": s.sequence_id,
        "frame_id": int(s.frame_id),
        "image_size": [int(s.camera.width), int(s.camera.height)],
        "intrinsics": s.camera.to_dict(),
        "objects": [
            {
                "category": o.category,
                "keypoints_2d": [[round(float(v), 4) for v in p] for p in o.keypoints_2d],
                "keypoints_3d": [[round(float(v), 6) for v in p] for p in o.keypoints_3d_gl],
                "scale": [round(float(v), 6) for v in o.scale],
                "visibility": round(float(o.visibility), 6),
            }
            for o in s.objects
        ],
    }


def _report_skips(stats) -> None:
    if stats.skipped:
        dropped = f", {stats.dropped_bytes} byte(s) jumped over" if stats.dropped_bytes else ""
        print(f"skipped {stats.skipped} bad record(s)/frame(s)/file(s){dropped}", file=sys.stderr)
    _report_intrinsics(stats, sys.stderr, only_problems=True)


def _report_intrinsics(stats, out, *, only_problems: bool = False) -> None:
    """The intrinsics check: on how many frames point_3d reprojects onto point_2d."""
    bad = stats.intrinsics_mismatch + stats.intrinsics_fallback
    if only_problems and not bad:
        return
    print(
        f"intrinsics check: {stats.intrinsics_checked} annotated frame(s) checked (point_3d "
        f"reprojected onto point_2d, tolerance 0.5 px): {stats.intrinsics_mismatch} where no "
        f"convention fits, {stats.intrinsics_fallback} where camera/projection did not fit but "
        "camera/intrinsics did",
        file=out,
    )
    for msg in stats.intrinsics_messages[:10]:
        print(f"  {msg}", file=out)


def _inspect(args: argparse.Namespace) -> int:
    from catpose.data import ReadStats, read_samples
    from catpose.data.detect import detect

    path = _check_path(args.path)
    entries = detect(path)
    stats = ReadStats()
    forms = Counter(e.form for e in entries)
    frames = objects = 0
    seqs: set[str] = set()
    per_cat: Counter[str] = Counter()
    sizes: Counter[tuple[int, int]] = Counter()
    out = sys.stdout
    for s in read_samples(path, skip_bad=args.skip_bad, stats=stats):
        if args.json:
            out.write(json.dumps(_frame_json(s), separators=(",", ":")) + "\n")
        frames += 1
        objects += len(s.objects)
        seqs.add(s.sequence_id)
        sizes[s.camera.size] += 1
        per_cat.update(o.category for o in s.objects)
        if args.limit and frames >= args.limit:
            break
    if args.json:
        _report_skips(stats)
        return 0
    print(f"path: {path}")
    print(
        "forms: "
        + ", ".join(f"{f} ({n} file{'s' if n != 1 else ''})" for f, n in sorted(forms.items()))
    )
    print(f"frames: {frames}" + (" (limit reached)" if args.limit and frames >= args.limit else ""))
    print(f"sequences: {len(seqs)}")
    print(f"objects: {objects}")
    print("image sizes: " + ", ".join(f"{w}x{h} ({n})" for (w, h), n in sizes.most_common()))
    print("categories:")
    for cat, n in sorted(per_cat.items()):
        print(f"  {cat:<12} {n:>8} objects")
    _report_intrinsics(stats, sys.stdout)
    if args.skip_bad:
        print(
            f"skipped: {stats.skipped} bad record(s)/frame(s)/file(s); "
            f"{stats.dropped_bytes} byte(s) jumped over while resynchronising"
        )
        for msg in stats.errors[:10]:
            print(f"  {msg}")
    return 0


def _show(args: argparse.Namespace) -> int:
    from catpose.data import ReadStats, read_samples
    from catpose.viz.overlay import draw_sample, write_png

    path = _check_path(args.path)
    if args.frame < 0:
        raise CatposeError(f"--frame: expected a frame index >= 0, got {args.frame}")
    if not args.out.lower().endswith(".png"):
        raise CatposeError(f"--out: expected a .png path, got {args.out}")
    stats = ReadStats()
    n = -1
    for n, s in enumerate(read_samples(path, skip_bad=args.skip_bad, stats=stats)):
        if n == args.frame:
            img = draw_sample(s, draw_indices=not args.no_indices, scale_to=args.scale_to)
            write_png(args.out, img)
            print(
                f"wrote {args.out}: {s.sequence_id} frame {s.frame_id}, {len(s.objects)} object(s), "
                f"{s.camera.width}x{s.camera.height}"
            )
            _report_skips(stats)
            return 0
    raise CatposeError(f"{path}: --frame {args.frame} requested but it has only {n + 1} frame(s)")


def _export(args: argparse.Namespace) -> int:
    from catpose.data import ReadStats, export_gt_jsonl

    path = _check_path(args.path)
    stats = ReadStats()
    n = export_gt_jsonl(path, args.out, skip_bad=args.skip_bad, stats=stats)
    print(f"wrote {n} frame(s) to {args.out}")
    _report_skips(stats)
    return 0
