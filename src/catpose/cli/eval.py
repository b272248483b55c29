"""``catpose eval``: score prediction files against ground truth with the Objectron protocol.

Example::

    catpose eval --gt gt.jsonl --pred pred.jsonl --out runs/eval/exp1
    catpose eval --rescore runs/eval/exp1/per_frame.jsonl --ap official
    catpose eval --compare A/per_frame.jsonl B/per_frame.jsonl --compare C/per_frame.jsonl \
        D/per_frame.jsonl --names a,b --bootstrap 1000      # paired bootstrap over videos
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from catpose.cli import CatposeError
from catpose.cli._args import check_in_file, check_out_dir
from catpose.structures import SYMMETRIC_CATEGORIES

log = logging.getLogger(__name__)


def _symmetric(text: str) -> tuple[str, ...]:
    return tuple(s.strip() for s in text.split(",") if s.strip())


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "eval",
        help="Objectron metrics (3D IoU, 2D error, viewpoint, ADD) of predictions vs ground truth",
        description="Score prediction files against ground truth with the Objectron protocol "
        "(file format and metrics: docs/formats.md).",
    )
    p.add_argument("--gt", type=Path, help="ground-truth JSON Lines file")
    p.add_argument("--pred", type=Path, help="prediction JSON Lines file")
    p.add_argument(
        "--rescore",
        type=Path,
        metavar="PER_FRAME",
        help="re-score a previous run's per_frame.jsonl instead of --gt/--pred",
    )
    p.add_argument(
        "--symmetric",
        type=_symmetric,
        default=tuple(sorted(SYMMETRIC_CATEGORIES)),
        help="comma-separated categories treated as symmetric where a ground-truth object has "
        f"no 'symmetric' flag (the flag wins; default: {','.join(sorted(SYMMETRIC_CATEGORIES))}; "
        "'' for none)",
    )
    p.add_argument(
        "--ap",
        choices=("ranked", "official"),
        default="ranked",
        help="AP variant of the table (default ranked; the other is printed too)",
    )
    p.add_argument(
        "--rescale",
        choices=("auto", "plane", "none", "gt_height"),
        default="auto",
        help="metric scale of predictions (default auto: ground plane unless scale_source says metric)",
    )
    p.add_argument(
        "--num-angles",
        type=int,
        default=100,
        help="rotations tried for symmetric objects (default 100)",
    )
    p.add_argument(
        "--fp-threshold",
        type=float,
        default=None,
        metavar="SCORE",
        help="count false positives among predictions with score >= SCORE (default: every "
        "prediction in the file, i.e. the predictor's own threshold)",
    )
    p.add_argument(
        "--min-score",
        type=float,
        action="append",
        default=None,
        metavar="SCORE",
        help="score only the predictions with score >= SCORE, as if the predictor had run at "
        "that detection threshold (no second evaluation: predictions keep their matches); "
        "repeat it to compare thresholds in one table, e.g. on a validation split",
    )
    p.add_argument(
        "--budget",
        nargs="?",
        const="default",
        metavar="ORACLES",
        help="also print the error budget: the AP again with parts of every matched prediction's "
        "box taken from the ground truth (comma list of oracles such as rotation, shape, size, "
        "center, depth, rotation+shape, all; bare --budget: the default list; "
        "catpose.evaluation.budget); with --out also budget.md",
    )
    p.add_argument(
        "--compare",
        type=Path,
        nargs="+",
        action="append",
        metavar="PER_FRAME",
        help="paired bootstrap over videos instead of a report: the per_frame.jsonl files of "
        "runs scored on one data set (the first is the base); repeat for another data set "
        "(the same runs in the same order) to also get the mean over the sets "
        "(catpose.evaluation.bootstrap)",
    )
    p.add_argument("--names", help="with --compare: comma list of run names (default run0,run1,...)")
    p.add_argument("--set-names", help="with --compare: comma list of data set names (default set1,set2,...)")
    p.add_argument("--bootstrap", type=int, default=1000, metavar="N",
                   help="with --compare: bootstrap draws (default 1000)")
    p.add_argument("--seed", type=int, default=0, help="with --compare: seed of the draws (default 0)")
    p.add_argument("--level", type=float, default=0.95,
                   help="with --compare: level of the percentile intervals (default 0.95)")
    p.add_argument(
        "--out", type=Path, help="write metrics.md/.csv/.json, per_frame.jsonl, ap_curves.png here "
        "(with --compare: bootstrap.md, bootstrap.png)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from catpose.evaluation import (
        ObjectronEvaluator,
        aggregate,
        evaluate_records,
        read_jsonl,
        read_per_frame_file,
        summary_text,
        write_report,
    )
    from catpose.io import staged_dir

    out = check_out_dir(args.out) if args.out is not None else None
    if args.compare is not None:
        return _compare(args, out)
    oracles = _oracles(args.budget) if args.budget is not None else None
    if oracles is not None and args.min_score:
        raise CatposeError("--budget scores every prediction in the file; leave out --min-score")
    if args.rescore is not None:
        if args.gt or args.pred:
            raise CatposeError("--rescore replaces --gt/--pred; give one or the other")
        if oracles is not None:
            raise CatposeError("--budget needs --gt/--pred (a per-frame file has no boxes)")
        frames, census = _read(read_per_frame_file, check_in_file(args.rescore, "--rescore"))
        settings = {**_evaluated_settings(args.rescore), "rescored_from": str(args.rescore),
                    "symmetric": sorted(args.symmetric)}
        if not census:
            log.warning(
                "%s has no frame census (written by an older version): false positives on "
                "negative frames are not available",
                args.rescore,
            )
        result = aggregate(
            frames,
            symmetric=args.symmetric,
            settings=settings,
            census=census,
            fp_threshold=args.fp_threshold,
        )
    else:
        if args.gt is None or args.pred is None:
            raise CatposeError("need --gt GT.jsonl and --pred PRED.jsonl (or --rescore PER_FRAME)")
        gt = _read(read_jsonl, check_in_file(args.gt, "--gt"), kind="gt")
        pred = _read(read_jsonl, check_in_file(args.pred, "--pred"), kind="pred")
        if args.rescale == "auto":
            log.info(
                "rescale: auto (ground plane where given, unless a prediction's scale_source says metric)"
            )
        ev = ObjectronEvaluator(
            symmetric=args.symmetric,
            num_angles=args.num_angles,
            rescale=args.rescale,
            fp_threshold=args.fp_threshold,
        )
        result = evaluate_records(gt, pred, ev)
        scored = result
    budget = None
    if not result.categories:
        raise CatposeError(
            "no frame has a ground-truth instance that counts (visibility > 0.1, centre inside the image)"
        )
    if args.min_score:
        result = _threshold_sweep(result, args)
    print(summary_text(result, args.ap))
    if oracles is not None:
        from catpose.evaluation.budget import error_budget, format_budget

        budget = format_budget(error_budget(gt, pred, oracles, ev, scored), variant=args.ap)
        print("\nerror budget (parts of each matched box from the ground truth):\n" + budget)
    if out is not None:
        with staged_dir(out) as stage:  # all report files or none
            paths = write_report(result, stage, args.ap)
            if budget is not None:
                (stage / "budget.md").write_text(budget + "\n", encoding="utf-8")
        names = [p.name for p in paths.values()] + (["budget.md"] if budget is not None else [])
        print(f"wrote {', '.join(names)} to {out}")
    return 0


def _compare(args: argparse.Namespace, out: Path | None) -> int:
    """``--compare``: the paired bootstrap table of every data set (and their mean)."""
    from catpose.evaluation import read_per_frame_file
    from catpose.evaluation.bootstrap import format_bootstrap, paired_bootstrap

    if args.gt or args.pred or args.rescore or args.budget or args.min_score:
        raise CatposeError("--compare takes per_frame.jsonl files only; leave out --gt/--pred/--rescore/--budget/--min-score")
    if args.ap != "ranked":
        raise CatposeError("--compare resamples the ranked AP only; leave out --ap official")
    sizes = {len(files) for files in args.compare}
    if len(sizes) != 1:
        raise CatposeError(f"--compare: every data set needs the same runs, got {[len(f) for f in args.compare]} files")
    num_runs = sizes.pop()
    names = _names(args.names, num_runs, "--names", "run{}", 0)
    set_names = _names(args.set_names, len(args.compare), "--set-names", "set{}", 1)
    if args.bootstrap < 1:
        raise CatposeError(f"--bootstrap: expected an integer >= 1, got {args.bootstrap}")
    if not 0.0 < args.level < 1.0:
        raise CatposeError(f"--level: expected a number in (0, 1), got {args.level}")
    sets = []
    for label, files in zip(set_names, args.compare, strict=True):
        read = [_read(read_per_frame_file, check_in_file(f, "--compare")) for f in files]
        runs, census = [r[0] for r in read], [r[1] for r in read]
        if not all(census):
            log.warning("%s: a per-frame file without a frame census (older version): no false positives", label)
            census = None
        try:
            res = paired_bootstrap(runs, names, num_samples=args.bootstrap, seed=args.seed, census=census,
                                   fp_threshold=args.fp_threshold)
        except ValueError as exc:
            raise CatposeError(f"--compare {' '.join(map(str, files))}: {exc}") from None
        sets.append((label, res))
    text = (f"paired bootstrap over videos: AP@0.5 3D IoU (ranked), mean over categories; "
            f"{args.bootstrap} draws, seed {args.seed}, videos resampled within strata of the "
            f"categories they show\n\n" + format_bootstrap(sets, args.level))
    print(text)
    if out is not None:
        from catpose.evaluation.bootstrap import plot_bootstrap
        from catpose.io import staged_dir

        with staged_dir(out) as stage:
            (stage / "bootstrap.md").write_text(text + "\n", encoding="utf-8")
            plot_bootstrap(sets, stage / "bootstrap.png", args.level)
        print(f"wrote bootstrap.md, bootstrap.png to {out}")
    return 0


def _names(text: str | None, n: int, flag: str, pattern: str, start: int) -> list[str]:
    if text is None:
        return [pattern.format(i + start) for i in range(n)]
    names = [t.strip() for t in text.split(",")]
    if len(names) != n or not all(names):
        raise CatposeError(f"{flag}: expected {n} comma-separated names, got {text!r}")
    return names


def _oracles(text: str) -> list[str]:
    """The --budget oracle list ('default' = the module's list), each checked."""
    from catpose.evaluation.budget import DEFAULT_ORACLES, parse_oracle

    names = list(DEFAULT_ORACLES) if text == "default" else [t for t in text.split(",") if t.strip()]
    for name in names:
        try:
            parse_oracle(name)
        except ValueError as exc:
            raise CatposeError(f"--budget: {exc}") from None
    return names


def _threshold_sweep(result, args: argparse.Namespace):
    """Print mean AP and false positives at every ``--min-score``; return the result at the
    last one (what the table and ``--out`` report)."""
    import math

    from catpose.evaluation import above_score, aggregate

    bad = [t for t in args.min_score if not math.isfinite(t)]
    if bad:
        raise CatposeError(f"--min-score: expected a finite number, got {bad[0]}")
    print("| min score | mean AP @ 0.5 3D IoU | mean 2D error | FP / negative frame | FP / positive frame |")
    print("|---:|---:|---:|---:|---:|")
    per_category = []
    for thr in args.min_score:
        fp = thr if args.fp_threshold is None else max(thr, args.fp_threshold)
        frames, census = above_score(result.frames, result.census, thr)
        r = aggregate(frames, result.specs, args.symmetric, {**result.settings, "min_score": thr, "fp_threshold": fp},
                      census, fp)
        row = [r.ap("iou3d", args.ap)["mean"], r.mean("error_2d")["mean"],
               r.fp_rate("negative")["mean"], r.fp_rate("positive")["mean"]]
        print(f"| {thr:g} | " + " | ".join(f"{x:.4f}" for x in row) + " |")
        per_category.append((thr, r.ap("iou3d", args.ap), r.fp_rate("negative")))
        last = r
    # per category: a category's numbers depend only on its own scores, so each column also
    # says what a per-category threshold (decode option class_threshold) of that value gives
    cats = list(dict.fromkeys(c for _, ap, _ in per_category for c in ap if c != "mean"))
    print("\nper category, AP @ 0.5 3D IoU / FP per negative frame:\n")
    print("| min score | " + " | ".join(cats) + " |")
    print("|---:|" + "---:|" * len(cats))
    for thr, ap, neg in per_category:
        print(f"| {thr:g} | " + " | ".join(f"{ap.get(c, float('nan')):.3f} / {neg.get(c, float('nan')):.3f}"
                                          for c in cats) + " |")
    print()
    return last


def _evaluated_settings(per_frame: Path) -> dict:
    """The evaluator settings (rescale, angles, ...) of the run that wrote ``per_frame``, from the
    ``metrics.json`` beside it, so a rescored report states them; {} when there is none."""
    import json

    path = Path(per_frame).with_name("metrics.json")
    try:
        settings = json.loads(path.read_text(encoding="utf-8")).get("settings", {})
    except (OSError, ValueError, AttributeError):
        return {}
    if not isinstance(settings, dict):
        return {}
    keep = ("rescale", "num_angles", "visibility_threshold")
    return {k: settings[k] for k in keep if k in settings}


def _read(reader, path: Path, **kw):
    """``reader(path)``, with a file that is not UTF-8 text named in the error."""
    try:
        return reader(path, **kw)
    except UnicodeDecodeError as exc:
        raise CatposeError(
            f"{path}: not a UTF-8 text file (byte {exc.start}); expected JSON Lines"
        ) from None
