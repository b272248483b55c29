#!/usr/bin/env bash
# Session 23, rule 3 (docs/results.md): soups S3 / S4 of stage 15's and 16's weights, the default's decode.yaml
# (after rule 1) beside them, both val sets, two lanes of one thread.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc23b}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
R=runs/s23_soup
S16=runs/nine_s22_s
catpose average $S16/snap_030min.pt $S16/snap_045min.pt $S16/model.pt --out $R/S3/model.pt
catpose average runs/nine_s20_q/snap_045min.pt $S16/snap_030min.pt $S16/snap_045min.pt $S16/model.pt --out $R/S4/model.pt
for c in S3 S4; do
    cp $SRC/catpose/assets/weights/cpu_nine_lite0/decode.yaml $R/$c/decode.yaml
    catpose val --weights $R/$c/model.pt --data data/synth9r/val --threads 1 --out $R/$c/syn > $R/$c.syn.log 2>&1 &
    catpose val --weights $R/$c/model.pt --data data/photoreal9_val16/test --threads 1 --out $R/$c/photo > $R/$c.photo.log 2>&1
    wait
done
for c in S3 S4; do
    echo "$c $(grep -h 'AP @ 0.5 3D IoU ↑' $R/$c/syn/disp_heatmap/metrics.md | awk -F'|' '{print $(NF-1)}') $(grep -h 'AP @ 0.5 3D IoU ↑' $R/$c/photo/disp_heatmap/metrics.md | awk -F'|' '{print $(NF-1)}')"
done | tee $R/table.txt
echo DONE
