"""Raise a model's per-category thresholds until every category's false positives per negative
frame are within a limit on both val sets (step 3 of the decode rule, docs/results.md, with the
stage-13 margin), from val predictions already made with the model's current options.

    python scripts/class_margin.py runs/s18_default src/catpose/assets/weights/cpu_nine_lite0/decode.yaml \\
        --limit 0.04 --out runs/s19_margin/decode.yaml

``RUN/syn`` and ``RUN/photo`` are ``catpose val`` folders scored with the options of ``DECODE``
(so a category's predictions below its current threshold are already gone: thresholds can only
be raised). A category above ``--limit`` on either set gets the lowest of 0.35 / 0.38 / 0.40 /
0.45 / 0.50 above its current threshold that brings it within on both (0.50 if none does).
Writes the options with the new ``class_threshold`` to ``--out`` and prints, per set, the mean
AP@0.5 before and after (exact: a category's AP and false positives depend only on its own
predictions, which the higher threshold filters).

``--base T`` fits the table from scratch instead (session 27, rule 10): ``hm_threshold`` becomes ``T``, the
current table is ignored, and every category above ``--limit`` at ``T`` on either set gets the lowest of
0.30 / 0.33 / 0.35 / 0.38 / 0.40 / 0.45 / 0.50 above ``T`` that brings it within on both. The runs must then hold the
predictions down to ``T`` (``catpose val --threshold`` at or below it, e.g. 0.1; a higher threshold filters exactly):

    python scripts/class_margin.py runs/s27_thr src/catpose/assets/weights/cpu_nine_lite0/decode.yaml \
        --base 0.25 --limit 0.04 --out runs/s27_thr/decode_base025.yaml

``--sets A,B`` reads other subfolders of ``RUN`` than ``syn`` and ``photo`` (e.g. ``--sets hr``).

``--given NEW.yaml`` instead scores ``RUN`` with the ``class_threshold`` of ``NEW.yaml`` (thresholds
fitted on other runs, e.g. val's applied to the test predictions), fitting nothing:

    python scripts/class_margin.py runs/s24_final src/catpose/assets/weights/cpu_nine_lite0/decode.yaml \
        --given runs/s25_margin/decode_040.yaml
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
from pathlib import Path

import yaml

_cc_path = Path(__file__).with_name("complete_candidate.py")
_spec = importlib.util.spec_from_file_location("complete_candidate", _cc_path)
cc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cc)
#: The thresholds a from-scratch fit (``--base``) chooses among, above the base.
BASE_GRID = (0.30, 0.33, 0.35, 0.38, 0.40, 0.45, 0.50)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", type=Path, help="folder with syn/ and photo/ catpose val runs")
    p.add_argument("decode", type=Path, help="the options those runs were scored with (decode.yaml)")
    p.add_argument("--limit", type=float, default=0.04)
    p.add_argument("--out", type=Path, help="decode.yaml to write (required unless --given)")
    p.add_argument("--given", type=Path, help="score with this decode.yaml's class thresholds; fit nothing")
    p.add_argument("--strategy", default="disp_heatmap",
                   help="the keypoint-strategy folder of the runs to read (catpose val --strategy; default disp_heatmap)")
    p.add_argument("--write", type=Path, metavar="DIR",
                   help="also write DIR/{syn,photo}/STRATEGY/per_frame.jsonl: the runs with the resulting "
                        "thresholds applied (for catpose eval --compare)")
    p.add_argument("--sets", default=",".join(cc.SETS),
                   help="comma list of the RUN subfolders to read (catpose val runs) [%(default)s]")
    p.add_argument("--base", type=float, help="fit from scratch: hm_threshold := BASE, the current table ignored")
    a = p.parse_args(argv)
    try:
        opts = yaml.safe_load(a.decode.read_text())
        if not isinstance(opts, dict) or not isinstance(opts.get("hm_threshold"), (int, float)):
            raise ValueError(f"{a.decode}: expected a decode.yaml mapping with a numeric hm_threshold")
        if (a.out is None) == (a.given is None):
            raise ValueError("give exactly one of --out (fit) and --given (score)")
        if a.base is not None and not (0.0 < a.base < max(BASE_GRID)):
            raise ValueError(f"--base {a.base:g}: expected a threshold in (0, {max(BASE_GRID):g})")
        if a.base is not None and a.given is not None:
            raise ValueError("--base fits a table, --given scores one: give one of them")
        given = yaml.safe_load(a.given.read_text()) if a.given else None
        if given is not None and not isinstance(given, dict):
            raise ValueError(f"{a.given}: expected a decode.yaml mapping")
        sets = [s for s in a.sets.split(",") if s]
        if not sets:
            raise ValueError("--sets: expected a comma list of run subfolders")
        pfs = {s: a.run / s / a.strategy / "per_frame.jsonl" for s in sets}
        missing = [str(f) for f in pfs.values() if not f.is_file()]
        if missing:
            raise FileNotFoundError(f"no catpose val predictions: {', '.join(missing)}")
    except (OSError, ValueError, yaml.YAMLError) as exc:
        print(f"class_margin.py: {exc}", file=sys.stderr)
        return 1
    thr = float(opts["hm_threshold"])
    current = {k: float(v) for k, v in (opts.get("class_threshold") or {}).items()}
    fixed = None if given is None else {k: float(v) for k, v in (given.get("class_threshold") or {}).items()}
    # the threshold of the categories without an entry, after: the fit's base, or the given file's
    base = a.base if a.base is not None else float((given or {}).get("hm_threshold", thr))
    grid = cc.CLASS_THRESHOLDS if a.base is None else tuple(t for t in BASE_GRID if t > base)
    ts = sorted({thr, base, *current.values(), *grid, *(fixed or {}).values()})
    table = {s: cc.sweep(pf, ts) for s, pf in pfs.items()}
    fp = {s: {t: v[2] for t, v in tab.items()} for s, tab in table.items()}
    if fixed is not None:
        new = fixed
    elif a.base is None:
        new = cc.class_thresholds(thr, fp, limit=a.limit, current=current)
    else:
        new = cc.class_thresholds(base, fp, options=grid, limit=a.limit, current={})
    how = f"from {a.given}" if fixed is not None else f"limit {a.limit:g}" + ("" if a.base is None else f", base {base:g}")
    lines = [f"class thresholds ({how}): {current or 'none'} -> {new}"]
    for s, tab in table.items():
        per_t = {t: v[3] for t, v in tab.items()}
        before = {c: per_t[current.get(c, thr)][c] for c in per_t[thr]}
        after = {c: per_t[new.get(c, base)][c] for c in per_t[thr]}
        fp_after = {c: fp[s][new.get(c, base)].get(c, 0.0) for c in fp[s][thr]}
        lines.append(f"{s}: mean AP {sum(before.values()) / len(before):.4f} -> {sum(after.values()) / len(after):.4f}; "
                     "FP per negative frame " + ", ".join(f"{c} {v:.3f}" for c, v in sorted(fp_after.items())))
    print("\n".join(lines))
    if a.write is not None:
        from catpose.evaluation import above_score
        from catpose.evaluation.report import write_per_frame

        for s, pf in pfs.items():
            frames, census = above_score(*cc._read_per_frame(pf), base, per_category=new)
            out = a.write / s / a.strategy / "per_frame.jsonl"
            out.parent.mkdir(parents=True, exist_ok=True)
            write_per_frame(frames, out, census)
    if a.out is not None:
        opts["class_threshold"] = dict(sorted(new.items()))
        if a.base is not None:
            opts["hm_threshold"] = base
        a.out.parent.mkdir(parents=True, exist_ok=True)
        a.out.write_text(yaml.safe_dump(opts, sort_keys=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
