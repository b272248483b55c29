#!/usr/bin/env bash
# session 21: the upright-decoding candidates of docs/results.md ("Boxes standing on the ground plane")
set -euo pipefail
W=${W:-default}; OUT=${OUT:-runs/s21_up}
for v in U1; do
  extra=(--decode upright=true)
  [[ $v == U2 ]] && extra+=(--decode 'corner_spread={}')
  for set in syn photo; do
    data=data/synth9r/val; [[ $set == photo ]] && data=data/photoreal9_val16/test
    [[ -f $OUT/$v/$set/disp_heatmap/metrics.json ]] && continue
    catpose val --weights "$W" --data $data --out $OUT/$v/$set --threads 1 "${extra[@]}" > $OUT/${v}_$set.log 2>&1
  done
done
