#!/usr/bin/env bash
# Session 24, rule 1 (docs/results.md): world.estimator median vs mean, sf_world only, the two tracking
# val pools, both rows in this run; two lanes of one thread. SRC: a frozen copy of src + benchmarks.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc24b}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
W=$SRC/catpose/assets/weights/cpu_nine_lite0/best.pt
one() {  # ESTIMATOR SET DATA
    python $SRC/benchmarks/track_cue_eval.py --data "$3" --weights $W --threads 1 --world --only sf_world \
        --set world.estimator=$1 --out runs/s24_median/$1/$2 > runs/s24_median/$1.$2.log 2>&1
}
P=data/photoreal9_val16/sequences/test S=data/trk9/sequences/val
(one median photo $P; one mean syn $S) &
(one median syn $S; one mean photo $P)
wait
python - <<'PY' | tee runs/s24_median/table.md
import json
print("| world.estimator | trk9 val AP / rot. jitter | photoreal val16 AP / rot. jitter | mean AP | mean jitter |")
print("|---|---:|---:|---:|---:|")
for e in ("mean", "median"):
    r = {p: json.load(open(f"runs/s24_median/{e}/{p}/results.json"))["modes"]["sf_world"] for p in ("syn", "photo")}
    ap = [r[p]["ap_iou3d_0.5"]["mean"] for p in ("syn", "photo")]
    jit = [r[p]["temporal"]["jitter_rot_deg"] for p in ("syn", "photo")]
    print(f"| {e} | {ap[0]:.4f} / {jit[0]:.2f}° | {ap[1]:.4f} / {jit[1]:.2f}° | {sum(ap)/2:.4f} | {sum(jit)/2:.2f}° |")
PY
echo DONE
