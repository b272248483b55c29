"""``catpose demo --out DIR``: the main job on an embedded default.

1. **Estimator**: renders a few frames of *unseen* synthetic instances of the default model's
   categories (test-split instance seeds no bundled model saw), runs the default bundled
   estimator (``catpose.zoo.DEFAULT_MODEL``: ``catpose/assets/weights/cpu_nine_lite0/best.pt``,
   produced by ``catpose train --config configs/cpu_nine_lite0.yaml``; its config and logs lie
   beside it) with metric scale from each
   frame's ground plane, writes overlays (ground truth in green, prediction coloured by axis), a
   contact sheet, ``gt.jsonl`` / ``predictions.jsonl``, and prints the Objectron table.
2. **Evaluator**: scores the bundled evaluation example (``catpose.evaluation.examples``).
"""

from __future__ import annotations

import logging
from pathlib import Path

log = logging.getLogger(__name__)

DEMO_SIZE = (120, 160)  # rendered frame size (W, H); the predictor letterboxes to the model's input


def bundled_weights() -> Path:
    """Path of the default bundled checkpoint (may not exist in a stripped install)."""
    from catpose.zoo import DEFAULT_MODEL, weights_root

    return weights_root() / DEFAULT_MODEL / "best.pt"


def demo_categories(model_categories) -> tuple[str, ...]:
    """The categories the demo renders: every Objectron category the model outputs (a sub-class
    such as mug counts as its parent), in the project's category order."""
    from catpose.structures import CATEGORIES, SUBCLASSES

    known = {SUBCLASSES.get(c, c) for c in model_categories}
    return tuple(c for c in CATEGORIES if c in known)


def run_estimator_demo(out_dir: Path, videos_per_category: int = 2, frames: int = 4,
                       weights: Path | None = None) -> int:
    from catpose.data.synth import RendererUnavailableError, generate_video, instance_seed
    from catpose.evaluation import write_jsonl, write_report
    from catpose.evaluation.report import summary_text
    from catpose.evaluation.scoring import predict_and_score
    from catpose.inference.predictor import Predictor
    from catpose.viz.draw_pose import draw_poses
    from catpose.viz.overlay import GT_COLOR, contact_sheet, draw_cuboid, write_png

    weights = Path(weights) if weights is not None else bundled_weights()
    if not weights.is_file():
        print(f"(no bundled weights at {weights}: skipping the estimator demo)")
        return 0
    predictor = Predictor.from_checkpoint(weights)
    cats = demo_categories(predictor.info.categories)
    if len(cats) > 3:  # a many-category model: one video of each
        videos_per_category = 1
    try:
        samples = [
            s
            for cat in cats
            for v in range(videos_per_category)
            for s in generate_video(cat, instance_seed("test", 90_000 + v), 777 + v, frames, DEMO_SIZE,
                                    sequence_id=f"{cat}/demo/{v}")
        ]
    except RendererUnavailableError as exc:
        print(f"(synthetic renderer unavailable: {exc}; skipping the estimator demo)")
        return 0
    run = predict_and_score(predictor, samples)
    tiles, labels = [], []
    for s, poses in zip(samples, run.poses, strict=True):
        img = s.image.copy()
        for obj in s.objects:
            img = draw_cuboid(img, obj.keypoints_2d, GT_COLOR, thickness=1, draw_indices=False)
        img = draw_poses(img, poses, s.camera, thickness=1)
        write_png(out_dir / "overlays" / f"{s.sequence_id.replace('/', '_')}_{s.frame_id:03d}.png", img)
        tiles.append(img)
        labels.append(f"{s.sequence_id} #{s.frame_id}: {len(poses)} det")
    write_jsonl(out_dir / "gt.jsonl", run.gt)
    write_jsonl(out_dir / "predictions.jsonl", run.predictions)
    write_png(out_dir / "contact_sheet.png", contact_sheet(tiles, cols=frames, labels=labels))
    result = run.result
    print(f"Estimator ({weights.parent.name}, bundled) on {len(samples)} frames of unseen synthetic "
          f"{', '.join(cats)} instances:\n")
    print(summary_text(result, "ranked"))
    write_report(result, out_dir, "ranked")
    print(f"\nwrote overlays/, contact_sheet.png, gt.jsonl, predictions.jsonl and the report to {out_dir}\n")
    return 0


def run_evaluator_demo(out_dir: Path) -> int:
    from catpose.evaluation import (
        ObjectronEvaluator,
        evaluate_records,
        read_jsonl,
        summary_text,
        write_report,
    )
    from catpose.evaluation.examples import EXAMPLE_GT, EXAMPLE_PRED

    gt = read_jsonl(EXAMPLE_GT, kind="gt")
    pred = read_jsonl(EXAMPLE_PRED, kind="pred")
    result = evaluate_records(gt, pred, ObjectronEvaluator())
    print(f"Objectron evaluation of the bundled example ({len(gt)} frames, {EXAMPLE_GT.parent}):\n")
    print(summary_text(result, "ranked"))
    paths = write_report(result, out_dir, "ranked")
    print(f"\nwrote {', '.join(p.name for p in paths.values())} to {out_dir}")
    return 0


def run_demo(out_dir: str | Path, estimator: bool = True) -> int:
    """Run both demos into ``out_dir/estimator`` and ``out_dir/evaluator``; returns an exit code."""
    out = Path(out_dir)
    rc = run_estimator_demo(out / "estimator") if estimator else 0
    return rc or run_evaluator_demo(out / "evaluator")


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "demo", help="run the bundled demo (estimator on unseen synthetic objects + evaluator example)"
    )
    p.add_argument("--out", type=Path, default=Path("runs/demo"), help="output folder (default runs/demo)")
    p.add_argument("--no-estimator", action="store_true", help="only the evaluator example")
    p.set_defaults(func=lambda args: run_demo(args.out, estimator=not args.no_estimator))
