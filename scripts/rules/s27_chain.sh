#!/usr/bin/env bash
# Session 27: use the core the photoreal check's lane frees: rule 10's synthetic val lane, then the tracking videos
# trk9 (scripts/make_nine_data.sh trk); once the val pool is rendered, rule 10 (scripts/rules/s27_thr.sh).
set -euo pipefail
cd "$(dirname "$0")/../.."
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=/work/runsrc27b OMP_NUM_THREADS=1
while pgrep -f "out data/photoreal9 " > /dev/null; do sleep 20; done
mkdir -p runs/s27_thr
[[ -e runs/s27_thr/syn/disp_heatmap/metrics.md ]] || catpose val --weights /work/runsrc27b/catpose/assets/weights/cpu_nine_lite0/best.pt \
    --data data/synth9r/val --threads 1 --threshold 0.1 --strategy all --out runs/s27_thr/syn > runs/s27_thr/syn.log 2>&1
echo "syn val done $(date)"
WORKERS=1 CATPOSE=catpose bash scripts/make_nine_data.sh trk > runs/s27/trk.log 2>&1
echo "trk9 done $(date)"
while pgrep -f "out data/photoreal9_val16" > /dev/null; do sleep 20; done
echo "val16 rendered $(date)"
bash scripts/rules/s27_thr.sh > runs/s27_thr/run.log 2>&1
echo "rule 10 done $(date)"
