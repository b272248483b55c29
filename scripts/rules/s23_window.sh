#!/usr/bin/env bash
# Session 23, rule 5 (docs/results.md): world.window 10 / 5, sf_world only, the two tracking val pools,
# two lanes of one thread. SRC: a frozen copy with the default (and benchmarks/ with --only).
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc23d}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
W=$SRC/catpose/assets/weights/cpu_nine_lite0/best.pt
one() {  # WINDOW SET DATA
    python $SRC/benchmarks/track_cue_eval.py --data "$3" --weights $W --threads 1 --world --only sf_world \
        --set world.window=$1 --out runs/s23_window/w$1/$2 > runs/s23_window/w$1.$2.log 2>&1
}
P=data/photoreal9_val16/sequences/test S=data/trk9/sequences/val
(one 10 photo $P; one 5 syn $S) &
(one 10 syn $S; one 5 photo $P)
wait
python - <<'PY'
import json
base = {p: json.load(open(f"runs/s23_world/{p}/results.json"))["modes"]["sf_world"] for p in ("syn", "photo")}
print("| world.window | trk9 val AP / jitter | photoreal val16 AP / jitter | mean AP | mean jitter |")
print("|---|---:|---:|---:|---:|")
for w in (0, 10, 5):
    r = base if w == 0 else {p: json.load(open(f"runs/s23_window/w{w}/{p}/results.json"))["modes"]["sf_world"] for p in ("syn", "photo")}
    ap = [r[p]["ap_iou3d_0.5"]["mean"] for p in ("syn", "photo")]
    jit = [r[p]["temporal"]["jitter_rot_deg"] for p in ("syn", "photo")]
    print(f"| {w} | {ap[0]:.4f} / {jit[0]:.2f} | {ap[1]:.4f} / {jit[1]:.2f} | {sum(ap)/2:.4f} | {sum(jit)/2:.3f} |")
PY
echo DONE
