#!/usr/bin/env bash
# Session 22, rule 2 (docs/results.md): TrackerConfig.upright_hold 1 / 3 / 8 on the two tracking val pools,
# the estimator decoding as rule 1 decided (the frozen copy's bundled decode.yaml). Two lanes of one thread.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc22b}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
W=$SRC/catpose/assets/weights/cpu_nine_lite0/best.pt
CUE=nine350=runs/track_nine350_s21/model.pt
one() {  # HOLD SET DATA
    python benchmarks/track_cue_eval.py --data "$3" --weights $W --threads 1 --cue $CUE \
        --set upright_hold=$1 --out runs/s22_hold/h$1/$2 > runs/s22_hold/h$1.$2.log 2>&1
}
P=data/photoreal9_val16/sequences/test S=data/trk9/sequences/val
(one 1 photo $P; one 3 photo $P) &
(one 1 syn $S; one 3 syn $S; one 8 syn $S; one 8 photo $P)
wait
echo DONE
