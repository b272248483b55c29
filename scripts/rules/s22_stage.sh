#!/usr/bin/env bash
# Stage 16's choice (docs/results.md): s30 / s45 / last with the default's decode.yaml beside them, both val sets.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc22b}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
RUN=runs/nine_s22_s
while pgrep -f "name=nine_s22_s( |$)" >/dev/null; do sleep 20; done
cp $SRC/catpose/assets/weights/cpu_nine_lite0/decode.yaml $RUN/decode.yaml
for spec in s30:snap_030min.pt s45:snap_045min.pt last:model.pt; do
    name=${spec%%:*} w=$RUN/${spec##*:}
    catpose val --weights $w --data data/synth9r/val --threads 1 --out runs/s22_stage/$name/syn > runs/s22_stage/$name.syn.log 2>&1 &
    catpose val --weights $w --data data/photoreal9_val16/test --threads 1 --out runs/s22_stage/$name/photo > runs/s22_stage/$name.photo.log 2>&1
    wait
done
for name in s30 s45 last; do
    echo "$name $(grep -h 'AP @ 0.5 3D IoU ↑' runs/s22_stage/$name/syn/disp_heatmap/metrics.md | awk -F'|' '{print $(NF-1)}') $(grep -h 'AP @ 0.5 3D IoU ↑' runs/s22_stage/$name/photo/disp_heatmap/metrics.md | awk -F'|' '{print $(NF-1)}')"
done | tee runs/s22_stage/table.txt
echo DONE
