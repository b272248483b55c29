"""Split a ``catpose val`` output folder's cup frames into mugs and symmetric cups.

    .venv/bin/python scripts/split_cups.py runs/val_test pred_disp_heatmap.jsonl runs/val_test/split
    catpose eval --gt runs/val_test/split/gt_mug.jsonl --pred runs/val_test/split/pred_mug.jsonl --out ...

A frame goes to ``mug`` when every cup in it is marked ``"symmetric": false`` in the ground truth
(a cup with a handle), else to ``symcup``; shoe-only frames are left out. Writes
``gt_<kind>.jsonl`` / ``pred_<kind>.jsonl`` for each kind and prints the frame counts.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    src, pred_name, out = Path(argv[0]), argv[1], Path(argv[2])
    for f in (src / "gt.jsonl", src / pred_name):
        if not f.is_file():
            print(f"error: {f} not found (expected a `catpose val --out` folder)", file=sys.stderr)
            return 2
    out.mkdir(parents=True, exist_ok=True)
    gt = [json.loads(line) for line in (src / "gt.jsonl").open()]
    kind = {}
    for g in gt:
        cups = [o for o in g["objects"] if o["category"] == "cup"]
        k = "other" if not cups else ("mug" if all(o.get("symmetric") is False for o in cups) else "symcup")
        kind[(g["sequence_id"], g["frame_id"])] = k
    pred = [json.loads(line) for line in (src / pred_name).open()]
    for k in ("mug", "symcup"):
        with (out / f"gt_{k}.jsonl").open("w") as f:
            f.writelines(json.dumps(g) + "\n" for g in gt if kind[(g["sequence_id"], g["frame_id"])] == k)
        with (out / f"pred_{k}.jsonl").open("w") as f:
            f.writelines(json.dumps(p) + "\n" for p in pred if kind.get((p["sequence_id"], p["frame_id"])) == k)
    print({k: sum(v == k for v in kind.values()) for k in ("mug", "symcup", "other")})
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
