"""The rule that chooses the tracker (cue network + filter setting) on the val splits.

Each OUT folder (``scripts/track_choose.sh``) holds ``syn/results.json`` and
``photo/results.json`` of ``benchmarks/track_cue_eval.py`` on the same two val pools; modes of
several folders are pooled (AP and jitter do not depend on the run; single-frame from the first,
so later folders may come from runs with ``--no-single-frame``).
For every tracker mode: ΔAP = its mean AP@0.5 3D IoU − the single-frame estimator's, and its
rotation jitter / single-frame's (with ids). Eligible: jitter at most half of single-frame's on
both pools. Chosen: the largest min(ΔAP_synthetic, ΔAP_photoreal); within 0.005 of it, the lower
mean jitter ratio.

    python scripts/track_choose.py runs/track_choose [runs/track_choose_b ...]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def rows(path: str, sf: tuple[float, float] | None = None) -> tuple[dict, float, float, int]:
    """ΔAP and jitter ratio per cue mode of one results file, against its own single-frame
    rows, or against ``sf`` = (AP, jitter) from another run on the same frames; and its frame
    count."""
    results = json.load(open(path))
    modes = results["modes"]
    if sf is None:
        if "single_frame" not in modes:
            raise SystemExit(f"track_choose: {path} has no single-frame rows (the first folder needs them)")
        sf = modes["single_frame"]["ap_iou3d_0.5"]["mean"], modes["sf_ids"]["temporal"]["jitter_rot_deg"]
    sf_ap, sf_jit = sf
    out = {}
    for m, v in modes.items():
        if m.startswith("cue"):
            out[m] = (v["ap_iou3d_0.5"]["mean"] - sf_ap, v["temporal"]["jitter_rot_deg"] / sf_jit)
    return out, sf_ap, sf_jit, results["frames"]


def pooled(outs: list[str], split: str) -> tuple[dict, float, float]:
    merged, first = {}, None
    for out in outs:
        r = rows(str(Path(out) / split / "results.json"), None if first is None else first[1:3])
        if first is None:
            first = r
        elif r[3] != first[3]:
            raise SystemExit(f"track_choose: {out}/{split} is not on the same frames as {outs[0]}/{split}")
        merged.update(r[0])
    return merged, first[1], first[2]


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__, file=sys.stderr)
        return 2
    (a, a_ap, a_jit), (b, b_ap, b_jit) = pooled(argv, "syn"), pooled(argv, "photo")
    print(f"single-frame: synthetic val AP {a_ap:.3f}, jitter {a_jit:.2f}°; photoreal val AP {b_ap:.3f}, jitter {b_jit:.2f}°")
    print("| mode | ΔAP synthetic val | ΔAP photoreal val | min ΔAP | jitter / SF (syn, photo) | eligible |")
    print("|---|---:|---:|---:|---|---|")
    table = []
    for m in a:
        if m not in b:
            continue
        (da, ja), (db, jb) = a[m], b[m]
        ok = ja <= 0.5 and jb <= 0.5
        table.append((m, da, db, min(da, db), ja, jb, ok))
    for m, da, db, lo, ja, jb, ok in sorted(table, key=lambda r: -r[3]):
        print(f"| {m} | {da:+.3f} | {db:+.3f} | {lo:+.3f} | {ja:.2f}, {jb:.2f} | {'yes' if ok else 'no'} |")
    eligible = [r for r in table if r[6]]
    if not eligible:
        print("no eligible mode")
        return 1
    best = max(r[3] for r in eligible)
    near = [r for r in eligible if r[3] >= best - 0.005]
    choice = min(near, key=lambda r: (r[4] + r[5]) / 2)
    print(f"chosen: {choice[0]} (min ΔAP {choice[3]:+.3f})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
