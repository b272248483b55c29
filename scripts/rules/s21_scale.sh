#!/usr/bin/env bash
# session 21: the test-time input sizes of the stage-15 complete candidate (the session-13 protocol)
set -euo pipefail
for s in w160x192 w224x288; do
  for set in syn photo; do
    data=data/synth9r/val; [[ $set == photo ]] && data=data/photoreal9_val16/test
    [[ -f runs/s21_scale/$s/$set/disp_heatmap/metrics.json ]] && continue
    catpose val --weights runs/s21_scale/$s/best.pt --data $data --out runs/s21_scale/$s/$set --threads 1 > runs/s21_scale/${s}_$set.log 2>&1
  done
done
