#!/usr/bin/env bash
# Session 23, rule 2 (docs/results.md): smoothing="world" vs the Kalman filter on the two tracking val pools,
# the estimator (weights and decoding) as rules 1 and 3 decided (the frozen copy's bundled decode.yaml). Two lanes of one thread.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc23c}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
W=$SRC/catpose/assets/weights/cpu_nine_lite0/best.pt
CUE=nine350=runs/track_nine350_s21/model.pt
one() {  # SET DATA
    python $SRC/benchmarks/track_cue_eval.py --data "$2" --weights $W --threads 1 --cue $CUE --world \
        --out runs/s23_world/$1 > runs/s23_world/$1.log 2>&1
}
one photo data/photoreal9_val16/sequences/test &
one syn data/trk9/sequences/val
wait
python runs/s23_world/table.py | tee runs/s23_world/table.md
echo DONE
