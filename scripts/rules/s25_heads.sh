#!/usr/bin/env bash
# Session 25, rule 5 (docs/results.md): all seven heads refitted together (backbone, neck and their BatchNorm
# fixed) from D (session 24 rule 4, the default from session 25) with the L1 scale loss for 45 training minutes
# (H), two threads, then both val sets with the bundled decode.yaml and the paired bootstrap against D's val
# predictions (runs/s24_scale2/D). SRC: a frozen copy of src whose bundled best.pt is D (runs/nine_s24_D/model.pt).
# Resumable: a finished run is skipped, an interrupted one resumes from its last.pt.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc25a}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
R=runs/s25_heads
B=$SRC/catpose/assets/weights/cpu_nine_lite0
run=runs/nine_s25_H
if [[ ! -e $run/model.pt ]]; then
    resume=(); [[ -e $run/last.pt ]] && resume=(--resume)
    catpose train --config $B/config.yaml "${resume[@]}" name=nine_s25_H train.init_from=$B/best.pt \
        'train.trainable=[heads]' train.scale_loss=l1 train.num_threads=2 train.time_budget_min=45 \
        'train.snapshot_min=[]' eval.every_min=0 train.warmup_steps=50 >> $R/train_H.log 2>&1
fi
mkdir -p $R/H && cp $run/model.pt $R/H/model.pt && cp $B/decode.yaml $R/H/decode.yaml
catpose val --weights $R/H/model.pt --data data/synth9r/val --threads 1 --out $R/H/syn > $R/H.syn.log 2>&1 &
catpose val --weights $R/H/model.pt --data data/photoreal9_val16/test --threads 1 --out $R/H/photo > $R/H.photo.log 2>&1
wait
echo "H $(grep -h 'AP @ 0.5 3D IoU ↑' $R/H/syn/disp_heatmap/metrics.md | awk -F'|' '{print $(NF-1)}') $(grep -h 'AP @ 0.5 3D IoU ↑' $R/H/photo/disp_heatmap/metrics.md | awk -F'|' '{print $(NF-1)}')" | tee $R/table.txt
catpose eval --compare runs/s24_scale2/D/syn/disp_heatmap/per_frame.jsonl $R/H/syn/disp_heatmap/per_frame.jsonl \
    --compare runs/s24_scale2/D/photo/disp_heatmap/per_frame.jsonl $R/H/photo/disp_heatmap/per_frame.jsonl \
    --names D,H --set-names "synthetic val,photoreal val" --out $R/boot > $R/boot.log 2>&1
sed -n 3,7p $R/boot/bootstrap.md
echo DONE
