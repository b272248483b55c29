#!/usr/bin/env bash
# Session 26, diagnostic after rule 9 (no choice rides on it): R (runs/s26_res/R) on both val sets with one low
# threshold (0.1) for every class, the rest of the bundled decode.yaml kept, so that its AP can be read at any higher
# threshold offline (scripts/complete_candidate.py's sweep). Two lanes of one thread.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc26}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
O=runs/s26_thr
val() { [[ -e $O/$2/disp_heatmap/metrics.md ]] || catpose val --weights ${3:-runs/s26_res/R/model.pt} --data $1 --threads 1 --threshold 0.1 --out $O/$2 > $O/$2.log 2>&1; }
val data/synth9r/val syn & val data/photoreal9_val16/test photo; wait
# the same for D (the default's weights), for comparison
val data/synth9r/val D/syn $SRC/catpose/assets/weights/cpu_nine_lite0/best.pt & val data/photoreal9_val16/test D/photo $SRC/catpose/assets/weights/cpu_nine_lite0/best.pt; wait
for r in runs/s26_thr runs/s26_thr/D; do python scripts/rules/s26_thr_sweep.py $SRC/catpose/assets/weights/cpu_nine_lite0/decode.yaml $r 2>/dev/null; done | tee $O/table.md
echo DONE
