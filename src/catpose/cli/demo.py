"""``catpose demo --out DIR``: evaluate the bundled example and print the results table."""

from __future__ import annotations

from pathlib import Path


def run_demo(out_dir: str | Path) -> int:
    """Evaluate the bundled example (``catpose.evaluation.examples``), print the table and write
    the report files to ``out_dir``. Returns an exit code (0)."""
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


def register(subparsers) -> None:
    p = subparsers.add_parser("demo", help="run the bundled demo (evaluation of a small example)")
    p.add_argument(
        "--out", type=Path, default=Path("runs/demo"), help="output folder (default runs/demo)"
    )
    p.set_defaults(func=lambda args: run_demo(args.out))
