#!/usr/bin/env bash
# Score candidate weights on both validation sets and print the choice table of a training stage
# (docs/results.md, "Stage 6: the rule"): mean AP@0.5 3D IoU of the full synthetic val split and of
# the nine-category photoreal val pool, at the candidate threshold 0.3, cross-category NMS on, flip
# test off. Ties (within 0.001) go to the higher synthetic val AP.
#
#   scripts/choose_stage.sh OUT NAME=WEIGHTS [NAME=WEIGHTS ...]
#   e.g. scripts/choose_stage.sh runs/s11_sel s55=runs/nine_s11_anneal/snap_055min.pt \
#            last=runs/nine_s11_anneal/model.pt
#
# environment: SYN (default data/synth9r/val), PHOTO (default data/photoreal9_val/test),
#              THREADS (default 2). A candidate already scored in OUT is not scored again.
set -euo pipefail
[[ $# -ge 2 ]] || { echo "usage: $0 OUT NAME=WEIGHTS [NAME=WEIGHTS ...]" >&2; exit 2; }
OUT=$1; shift
SYN=${SYN:-data/synth9r/val}
PHOTO=${PHOTO:-data/photoreal9_val/test}
THREADS=${THREADS:-2}
CATPOSE=${CATPOSE:-catpose}
mkdir -p "$OUT"
for spec in "$@"; do
    name=${spec%%=*}; weights=${spec#*=}
    [[ -n "$name" && "$name" != "$spec" ]] || { echo "expected NAME=WEIGHTS, got '$spec'" >&2; exit 2; }
    for set in syn photo; do
        data=$SYN; [[ $set == photo ]] && data=$PHOTO
        dir=$OUT/$name/$set
        if [[ -f $dir/disp_heatmap/metrics.json ]]; then continue; fi
        "$CATPOSE" val --weights "$weights" --data "$data" --out "$dir" --threads "$THREADS" \
            --threshold 0.3 --decode cross_category_nms=true --decode flip_test=false \
            > "$OUT/${name}_$set.log" 2>&1 || { echo "catpose val failed: see $OUT/${name}_$set.log" >&2; exit 1; }
    done
done
python - "$OUT" "$@" <<'EOF'
import json, sys
out, specs = sys.argv[1], sys.argv[2:]
rows = []
for spec in specs:
    name = spec.split("=", 1)[0]
    ap = [json.load(open(f"{out}/{name}/{s}/disp_heatmap/metrics.json"))["headline"]["ranked"]["ap_iou3d_0.5"]["mean"]
          for s in ("syn", "photo")]
    rows.append((name, ap[0], ap[1], (ap[0] + ap[1]) / 2))
top = max(r[3] for r in rows)
best = max((r for r in rows if r[3] >= top - 0.001), key=lambda r: r[1])  # ties: higher synthetic val
print("| candidate | synthetic val AP | photoreal val AP | mean |")
print("|---|---:|---:|---:|")
for name, s, p, m in rows:
    mark = " (chosen)" if name == best[0] else ""
    print(f"| {name}{mark} | {s:.4f} | {p:.4f} | {m:.4f} |")
EOF
