#!/usr/bin/env bash
# Session 22, rule 1 (docs/results.md): candidates R, Y, RY of the upright fit on both val sets.
set -euo pipefail
cd "$(dirname "$0")/../.."
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=/work/runsrc22 OMP_NUM_THREADS=1
run() {  # NAME DECODE...
    local name=$1; shift
    local dec=(); for d in "$@"; do dec+=(--decode "$d"); done
    catpose val --weights default --data data/synth9r/val "${dec[@]}" --threads 1 --out runs/s22_fit/$name/syn > runs/s22_fit/$name.syn.log 2>&1 &
    catpose val --weights default --data data/photoreal9_val16/test "${dec[@]}" --threads 1 --out runs/s22_fit/$name/photo > runs/s22_fit/$name.photo.log 2>&1
    wait
}
run R upright_robust=0.05
run Y upright_yaw_starts=4
run RY upright_robust=0.05 upright_yaw_starts=4
echo DONE
