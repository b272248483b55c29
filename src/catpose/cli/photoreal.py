"""``catpose photoreal``: render the photoreal check (held-out shapes, materials and HDR worlds,
Blender Cycles on the CPU) as Objectron test records."""

from __future__ import annotations

import argparse
import logging
import time

from catpose.cli import CatposeError
from catpose.cli.synth import _size, parse_categories

log = logging.getLogger(__name__)


def run_photoreal(args: argparse.Namespace) -> int:
    from catpose.data.photoreal import BlenderNotFound, PhotorealConfig, generate_photoreal

    try:
        config = PhotorealConfig(categories=parse_categories(args.categories),
                                 videos_per_category=args.videos_per_category, frames=args.frames,
                                 size=tuple(args.size), samples=args.samples, seed=args.seed,
                                 image_format=args.format)
    except ValueError as exc:
        raise CatposeError(str(exc)) from exc
    t0 = time.perf_counter()
    try:
        res = generate_photoreal(config, args.out, bpy_python=args.bpy_python, threads=args.threads,
                                 overwrite=args.overwrite, progress=not args.no_progress,
                                 keep_renders=not args.no_keep_renders)
    except BlenderNotFound as exc:
        raise CatposeError(str(exc)) from exc
    if args.contact_sheet:
        from catpose.data.photoreal.generate import contact_sheet

        w, h = contact_sheet(args.out, args.contact_sheet, per_category=args.sheet_per_category)
        print(f"{args.contact_sheet}: contact sheet {w}x{h} px")
    spf = f"{res['s_per_frame']:.2f} s/frame in Blender" if res["s_per_frame"] else "nothing new rendered"
    print(f"{args.out}: {res['videos']} videos ({res['skipped']} already complete), {res['frames']} new frames, "
          f"{spf}, {time.perf_counter() - t0:.0f} s in all")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "photoreal", help="render the photoreal check (Blender Cycles; held-out shapes, materials, HDRIs)",
        description="Path-trace Objectron-style test videos of held-out procedural instances with Blender's "
                    "Cycles on the CPU (procedural shader materials, bundled HDR environments, tables and "
                    "floors) and write them as Objectron test records with exact ground truth. Needs the bpy "
                    "virtual environment (`make photoreal-env`). Deterministic from --seed; re-running resumes.")
    p.add_argument("--out", required=True, help="output folder (e.g. data/photoreal)")
    p.add_argument("--categories", default="all", help="comma list (cup,shoe) or 'all' [all]")
    p.add_argument("--videos-per-category", type=int, default=4, help="videos per category [4]")
    p.add_argument("--frames", type=int, default=8, help="frames per video (30 fps) [8]")
    p.add_argument("--size", type=_size, default=(480, 640), help="W,H in pixels [480,640] (Objectron's)")
    p.add_argument("--samples", type=int, default=16, help="Cycles samples per pixel (denoised) [16]")
    p.add_argument("--seed", type=int, default=0, help="global seed [0]")
    p.add_argument("--format", choices=("jpeg", "png"), default="jpeg", help="image encoding in the records [jpeg]")
    p.add_argument("--threads", type=int, default=0, help="Cycles render threads (0 = all cores) [0]")
    p.add_argument("--bpy-python", default=None,
                   help="Python with bpy [$CATPOSE_BPY_PYTHON or .venv-bpy/bin/python]")
    p.add_argument("--overwrite", action="store_true", help="replace a set made with another configuration")
    p.add_argument("--no-keep-renders", action="store_true", help="delete render/ (scenes, PNGs) once written")
    p.add_argument("--contact-sheet", default=None, metavar="PNG",
                   help="also write a contact sheet of frames with GT cuboids (catpose.viz) to PNG")
    p.add_argument("--sheet-per-category", type=int, default=3, help="frames per category on the sheet [3]")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run_photoreal)
