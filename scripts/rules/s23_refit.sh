#!/usr/bin/env bash
# Session 23 rule 1 (docs/results.md): decode options refitted for stage 16's weights, val only.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc23}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
python $SRC/complete_candidate.py runs/s23_refit $SRC/catpose/assets/weights/cpu_nine_lite0/best.pt \
    --photo data/photoreal9_val16/test --class-fp-limit 0.04 \
    --decode upright=true --decode upright_tolerance=0.05 --decode upright_robust=0.05
echo DONE
