#!/usr/bin/env bash
# Session 23, rule 4 (docs/results.md): soups S6 / S9, the bundled decode.yaml beside them, both val sets,
# two lanes of one thread.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc23c}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
R=runs/s23_soup2
S15=runs/nine_s20_q S16=runs/nine_s22_s S14=runs/nine_s19b_mix
six="$S15/snap_030min.pt $S15/snap_045min.pt $S15/model.pt $S16/snap_030min.pt $S16/snap_045min.pt $S16/model.pt"
catpose average $six --out $R/S6/model.pt
catpose average $six $S14/snap_030min.pt $S14/snap_045min.pt $S14/model.pt --out $R/S9/model.pt
for c in S6 S9; do
    cp $SRC/catpose/assets/weights/cpu_nine_lite0/decode.yaml $R/$c/decode.yaml
    catpose val --weights $R/$c/model.pt --data data/synth9r/val --threads 1 --out $R/$c/syn > $R/$c.syn.log 2>&1 &
    catpose val --weights $R/$c/model.pt --data data/photoreal9_val16/test --threads 1 --out $R/$c/photo > $R/$c.photo.log 2>&1
    wait
done
catpose eval --compare runs/s23_soup/S4/syn/disp_heatmap/per_frame.jsonl $R/S6/syn/disp_heatmap/per_frame.jsonl \
    $R/S9/syn/disp_heatmap/per_frame.jsonl \
    --compare runs/s23_soup/S4/photo/disp_heatmap/per_frame.jsonl $R/S6/photo/disp_heatmap/per_frame.jsonl \
    $R/S9/photo/disp_heatmap/per_frame.jsonl \
    --names S4,S6,S9 --set-names "synthetic val,photoreal val" --out $R/boot > $R/boot.log 2>&1
sed -n 3,7p $R/boot/bootstrap.md
echo DONE
