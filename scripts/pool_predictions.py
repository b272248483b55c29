"""Pool the ground truth and prediction files of several evaluation folders into one set.

Each folder (e.g. an output of ``benchmarks/track_cue_eval.py``) holds ``gt.jsonl`` and one
``NAME.jsonl`` per mode. The pooled folder gets ``gt.jsonl`` and, for every NAME.jsonl that a
mapping lists, the concatenation, with each ``sequence_id`` prefixed by its folder's label (two
sets may both have a ``cup/batch-0/1``). Then score it as one set:
``catpose eval --gt OUT/gt.jsonl --pred OUT/NAME.jsonl --out OUT/NAME``.

    python scripts/pool_predictions.py runs/pooled a=runs/s7_test/syn_pool b=runs/s8_test3/syn3 \
        --mode single_frame --mode cue_seed350_augcam
    # a mode stored under another file name in one folder: --mode cpt=a:other_name,b:cpt_name
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def _prefixed(path: Path, label: str) -> list[str]:
    if not path.is_file():
        raise SystemExit(f"pool_predictions: {path}: no such file")
    out = []
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
            rec["sequence_id"] = f"{label}:{rec['sequence_id']}"
        except (json.JSONDecodeError, KeyError, TypeError) as exc:
            raise SystemExit(f"pool_predictions: {path} line {n}: expected a JSON object with a "
                             f"sequence_id ({type(exc).__name__})") from None
        out.append(json.dumps(rec, separators=(",", ":")))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", type=Path)
    ap.add_argument("sets", nargs="+", metavar="LABEL=DIR")
    ap.add_argument("--mode", action="append", default=[],
                    help="NAME (the same NAME.jsonl in every folder) or NAME=LABEL:FILE,LABEL:FILE")
    args = ap.parse_args(argv)
    sets = {}
    for item in args.sets:
        label, sep, folder = item.partition("=")
        if not sep or not label or label in sets:
            raise SystemExit(f"pool_predictions: {item!r}: expected LABEL=DIR with a new LABEL")
        sets[label] = Path(folder)
    args.out.mkdir(parents=True, exist_ok=True)
    files = {"gt": {label: "gt" for label in sets}}
    for m in args.mode:
        name, sep, spec = m.partition("=")
        files[name] = {label: name for label in sets}
        if sep:
            for part in spec.split(","):
                label, _, stem = part.partition(":")
                if label not in sets or not stem:
                    raise SystemExit(f"pool_predictions: --mode {m!r}: {part!r} is not LABEL:FILE of a given set")
                files[name][label] = stem
    for name, stems in files.items():
        lines = [line for label, d in sets.items() for line in _prefixed(d / f"{stems[label]}.jsonl", label)]
        (args.out / f"{name}.jsonl").write_text("\n".join(lines) + "\n")
        print(f"{args.out / name}.jsonl: {len(lines)} frames from {len(sets)} sets")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
