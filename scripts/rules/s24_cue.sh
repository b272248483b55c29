#!/usr/bin/env bash
# Session 24, rule 2 (docs/results.md): the cue network retrained on the soup S4 (runs/track_nine350_s24)
# with Kalman and world smoothing beside sf_world, the two tracking val pools; two lanes of one thread.
# EST: rule 1's world.estimator. SRC: a frozen copy of src + benchmarks.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc24b}
EST=${EST:-mean}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
W=$SRC/catpose/assets/weights/cpu_nine_lite0/best.pt
CUE=nine350=runs/track_nine350_s24/model.pt
one() {  # SET DATA
    python $SRC/benchmarks/track_cue_eval.py --data "$2" --weights $W --threads 1 --cue $CUE --world \
        --only sf_world,cue:nine350,cue_world:nine350 --set world.estimator=$EST \
        --out runs/s24_cue/$1 > runs/s24_cue/$1.log 2>&1
}
one photo data/photoreal9_val16/sequences/test &
one syn data/trk9/sequences/val
wait
python - <<'PY' | tee runs/s24_cue/table.md
import json
modes = ("sf_world", "cue:nine350", "cue_world:nine350")
r = {p: json.load(open(f"runs/s24_cue/{p}/results.json"))["modes"] for p in ("syn", "photo")}
print("| mode | trk9 val AP / rot. jitter | photoreal val16 AP / rot. jitter | mean AP | mean jitter |")
print("|---|---:|---:|---:|---:|")
for m in modes:
    ap = [r[p][m]["ap_iou3d_0.5"]["mean"] for p in ("syn", "photo")]
    jit = [r[p][m]["temporal"]["jitter_rot_deg"] for p in ("syn", "photo")]
    print(f"| {m} | {ap[0]:.4f} / {jit[0]:.2f}° | {ap[1]:.4f} / {jit[1]:.2f}° | {sum(ap)/2:.4f} | {sum(jit)/2:.2f}° |")
PY
echo DONE
