"""Compose the per-frame errors of a per-class decoding from two runs of the same frames (session 29, rule 18).

    python scripts/rules/s29_compose.py A/per_frame.jsonl B/per_frame.jsonl --take chair --out C/per_frame.jsonl

The records of the categories in ``--take`` come from A, every other record from B. Exact for a decoding option
that changes only the boxes (not the scores or the detections) of the classes it applies to, e.g.
``decode.zoom_class_fill``: a category's AP and false positives depend only on its own predictions, and the frame
census (every prediction's score on frames without its category) must then be identical in A and B — checked.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from catpose.evaluation.report import read_per_frame_file, write_per_frame


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("a", type=Path)
    p.add_argument("b", type=Path)
    p.add_argument("--take", required=True, help="comma list of categories whose records come from A")
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args(argv)
    take = {c for c in args.take.split(",") if c}
    try:
        fa, ca = read_per_frame_file(args.a)
        fb, cb = read_per_frame_file(args.b)
    except (OSError, ValueError) as exc:
        print(f"s29_compose.py: {exc}", file=sys.stderr)
        return 1
    key = lambda f: (f.sequence_id, f.frame_id, f.category)  # noqa: E731
    if sorted(map(key, fa)) != sorted(map(key, fb)):
        print(f"s29_compose.py: {args.a} and {args.b} hold different (frame, category) records", file=sys.stderr)
        return 1
    if [c.to_json() for c in ca] != [c.to_json() for c in cb]:
        print(f"s29_compose.py: the frame census of {args.a} and {args.b} differ (the scores changed)", file=sys.stderr)
        return 1
    frames = tuple(f for f in fa if f.category in take) + tuple(f for f in fb if f.category not in take)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_per_frame(frames, args.out, tuple(cb))
    print(f"{args.out}: {sum(f.category in take for f in frames)} records from {args.a}, "
          f"{sum(f.category not in take for f in frames)} from {args.b}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
