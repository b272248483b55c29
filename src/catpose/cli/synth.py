"""``catpose synth``: generate synthetic Objectron-format data; ``catpose synth preview``: contact sheet."""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path

from catpose.cli import CatposeError
from catpose.names import closest
from catpose.structures import CATEGORIES

log = logging.getLogger(__name__)


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().replace("x", ",").split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected W,H in pixels (e.g. 480,640), got {text!r}") from exc
    return w, h


def _fractions(text: str) -> tuple[float, float, float]:
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected TRAIN,VAL,TEST fractions, got {text!r}") from exc
    if len(vals) != 3:
        raise argparse.ArgumentTypeError(f"expected 3 fractions TRAIN,VAL,TEST, got {text!r}")
    return vals  # type: ignore[return-value]


def parse_categories(text: str) -> tuple[str, ...]:
    """``"all"`` or a comma list → category tuple (unknown names raise with a suggestion)."""
    if text.strip().lower() == "all":
        return CATEGORIES
    cats = tuple(c.strip() for c in text.split(",") if c.strip())

    for c in cats:
        if c not in CATEGORIES:
            hint = closest(c, CATEGORIES)
            more = f"; did you mean {hint!r}?" if hint else ""
            raise CatposeError(f"--categories: unknown category {c!r} (known: {', '.join(CATEGORIES)}, or 'all'){more}")
    if not cats:
        raise CatposeError("--categories: expected at least one category or 'all'")
    return cats


def _meshes(args):
    from catpose.data.synth import UserMesh

    files = args.mesh or []
    if not files:
        return ()
    def pick(values, i, default, name):
        if not values:
            return default
        if len(values) == 1:
            return values[0]
        if len(values) != len(files):
            raise CatposeError(f"{name}: give it once or once per --mesh ({len(files)}), got {len(values)}")
        return values[i]

    out = []
    for i, f in enumerate(files):
        cat = pick(args.mesh_category, i, None, "--mesh-category")
        if cat is None:
            raise CatposeError(f"--mesh {f}: also give --mesh-category NAME (one of {', '.join(CATEGORIES)})")
        if cat not in CATEGORIES:
            raise CatposeError(f"--mesh-category: unknown category {cat!r}; expected one of {', '.join(CATEGORIES)}")
        if not Path(f).is_file():
            raise FileNotFoundError(f"--mesh: no such file: {f}")
        out.append(UserMesh(str(Path(f).resolve()), cat, pick(args.up, i, "y", "--up"), pick(args.front, i, "z", "--front"),
                            float(pick(args.mesh_scale, i, 1.0, "--mesh-scale"))))
    return tuple(out)


def run_synth(args) -> int:
    from catpose.data.synth import RendererUnavailableError, SynthConfig, generate_dataset

    if args.out is None:
        raise CatposeError("--out DIR is required (or use `catpose synth preview`)")
    meshes = _meshes(args)
    cats = parse_categories(args.categories)
    for m in meshes:
        if m.category not in cats:
            cats = cats + (m.category,)
    try:
        config = SynthConfig(
            categories=cats, videos=args.videos, frames=args.frames, size=tuple(args.size), seed=args.seed,
            split_fractions=tuple(args.split), videos_per_shard=args.videos_per_shard, image_format=args.format,
            max_objects=args.max_objects, max_distractors=args.distractors, occluder_prob=args.occluder_prob,
            sequences=args.sequences, postprocess=not args.no_postprocess, meshes=meshes,
            annotate_distractors=args.annotate_distractors, max_clutter=args.clutter, shading=args.shading,
            shadows=args.shadows, camera_effects=not args.no_camera_effects, plain_surfaces=args.plain_surfaces)
    except ValueError as exc:
        raise CatposeError(str(exc)) from exc
    log.info("synth: %s x %d videos x %d frames at %dx%d, seed %d, %d workers, %s -> %s",
             ",".join(config.categories) if len(config.categories) < 9 else "all 9 categories", config.videos,
             config.frames, *config.size, config.seed, args.workers, config.image_format, args.out)
    if config.size[0] * 4 != config.size[1] * 3:
        log.info("size %dx%d is not Objectron's 3:4 portrait: intrinsics are stored for a virtual landscape "
                 "sensor of width 1440/W·H (see docs/synthetic.md)", *config.size)
    if args.workers < 1:
        raise CatposeError(f"--workers: expected >= 1, got {args.workers}")
    t0 = time.perf_counter()
    try:
        result = generate_dataset(config, args.out, workers=args.workers, overwrite=args.overwrite,
                                  progress=not args.no_progress)
    except RendererUnavailableError as exc:
        raise CatposeError(str(exc)) from exc
    dt = time.perf_counter() - t0
    fps = result["frames"] / dt if dt > 0 and result["frames"] else 0.0
    print(f"{args.out}: {result['written']} shards written, {result['skipped']} already complete "
          f"(of {result['shards']}); {result['frames']} frames in {dt:.1f} s ({fps:.1f} frames/s)")
    return 0


def run_preview(args) -> int:
    import cv2

    from catpose.data.synth import RendererUnavailableError, contact_sheet

    cats = parse_categories(args.preview_categories)
    try:
        sheet = contact_sheet(cats, args.per_category, tuple(args.preview_size), args.preview_seed)
    except RendererUnavailableError as exc:
        raise CatposeError(str(exc)) from exc
    out = Path(args.preview_out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(out), cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_PNG_COMPRESSION, 9]):
        raise CatposeError(f"could not write {out} (use a .png or .jpg name)")
    print(f"{out}: contact sheet of {len(cats)} categories x {args.per_category} instances "
          f"({sheet.shape[1]}x{sheet.shape[0]} px)")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "synth", help="generate synthetic Objectron-format data (procedural objects, CPU rendering)",
        description="Render synthetic Objectron-style videos of procedural objects and write them as "
                    "Objectron TFRecord shards (train/val/test, disjoint in object instances). "
                    "Deterministic from --seed; re-running with the same arguments resumes.")
    p.add_argument("--categories", default="all", help="comma list (cup,shoe) or 'all' [all]")
    p.add_argument("--videos", type=int, default=10, help="videos per category, all splits together [10]")
    p.add_argument("--frames", type=int, default=30, help="frames per video (30 fps) [30]")
    p.add_argument("--size", type=_size, default=(480, 640), help="W,H in pixels [480,640] (Objectron's)")
    p.add_argument("--out", default=None, help="output folder")
    p.add_argument("--seed", type=int, default=0, help="global seed [0]")
    p.add_argument("--workers", type=int, default=2, help="parallel processes [2]")
    p.add_argument("--videos-per-shard", type=int, default=2, help="videos per shard file [2]")
    p.add_argument("--format", choices=("jpeg", "png"), default="jpeg", help="image encoding [jpeg]")
    p.add_argument("--split", type=_fractions, default=(0.8, 0.1, 0.1), help="TRAIN,VAL,TEST fractions [0.8,0.1,0.1]")
    p.add_argument("--max-objects", type=int, default=1, help="up to N annotated instances per video [1]")
    p.add_argument("--distractors", type=int, default=2, help="up to N unannotated distractor objects [2]")
    p.add_argument("--occluder-prob", type=float, default=0.3, help="probability of an occluder [0.3]")
    p.add_argument("--sequences", action="store_true", help="also write SequenceExample shards (sequences/)")
    p.add_argument("--no-postprocess", action="store_true", help="no camera post-processing at all")
    p.add_argument("--no-camera-effects", action="store_true",
                   help="only mild blur and noise (no motion blur, defocus, exposure, white balance, "
                        "vignetting, tone curve, JPEG re-compression)")
    p.add_argument("--plain-surfaces", type=float, default=0.0, metavar="P",
                   help="probability of a plain floor / table top (one muted colour, a faint low-frequency "
                        "variation) instead of a textured one [0: older data sets unchanged]")
    p.add_argument("--annotate-distractors", action="store_true",
                   help="annotate distractors of the nine categories as instances of their own category "
                        "(hard negatives become positives for a multi-category model)")
    p.add_argument("--clutter", type=int, default=3, help="up to N unannotated clutter objects of none of "
                   "the nine categories [3]")
    p.add_argument("--shading", choices=("pbr", "phong"), default="pbr",
                   help="GGX + Fresnel + environment light, or the older Blinn-Phong [pbr]")
    p.add_argument("--shadows", choices=("map", "footprint"), default="map",
                   help="shadow-mapped soft shadows, or analytic ground footprints [map]")
    p.add_argument("--overwrite", action="store_true", help="replace a dataset made with another config")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--mesh", action="append", help="your own mesh (.obj/.glb/.ply), repeatable")
    p.add_argument("--mesh-category", action="append", help="category of --mesh (once, or once per mesh)")
    p.add_argument("--up", action="append", help="the mesh file's up axis, e.g. y or -z [y]")
    p.add_argument("--front", action="append", help="the mesh file's front axis [z]")
    p.add_argument("--mesh-scale", action="append", type=float, help="metres per mesh unit [1]")
    p.set_defaults(func=run_synth)
    sub = p.add_subparsers(dest="synth_command", metavar="{preview}")
    q = sub.add_parser("preview", help="write a contact sheet PNG (instances per category, GT cuboids drawn)")
    q.add_argument("--out", dest="preview_out", default="synth_contact_sheet.png", help="PNG path")
    q.add_argument("--categories", dest="preview_categories", default="all", help="comma list or 'all'")
    q.add_argument("--per-category", type=int, default=4, help="instances per category [4]")
    q.add_argument("--size", dest="preview_size", type=_size, default=(192, 256), help="cell W,H [192,256]")
    q.add_argument("--seed", dest="preview_seed", type=int, default=0, help="seed [0]")
    q.set_defaults(func=run_preview)
