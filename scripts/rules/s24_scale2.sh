#!/usr/bin/env bash
# Session 24, rule 4 (docs/results.md): the scale head alone refitted from the bundled S4 with the L1 loss for
# 45 training minutes (D; rule 3's control C had 20), two threads, then both val sets with the bundled
# decode.yaml and the paired bootstrap against S4's val predictions (runs/s23_soup/S4).
# SRC: a frozen copy of src (with train.trainable). Resumable: a finished run is skipped, an interrupted one
# resumes from its last.pt (a new machine: SRC must hold src at commit daf25c9 or later).
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc24c}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
R=runs/s24_scale2
B=$SRC/catpose/assets/weights/cpu_nine_lite0
run=runs/nine_s24_D
if [[ ! -e $run/model.pt ]]; then
    resume=(); [[ -e $run/last.pt ]] && resume=(--resume)
    catpose train --config $B/config.yaml "${resume[@]}" name=nine_s24_D train.init_from=$B/best.pt \
        'train.trainable=[heads.scale]' train.scale_loss=l1 train.num_threads=2 train.time_budget_min=45 \
        'train.snapshot_min=[]' eval.every_min=0 train.warmup_steps=50 >> $R/train_D.log 2>&1
fi
mkdir -p $R/D && cp $run/model.pt $R/D/model.pt && cp $B/decode.yaml $R/D/decode.yaml
catpose val --weights $R/D/model.pt --data data/synth9r/val --threads 1 --out $R/D/syn > $R/D.syn.log 2>&1 &
catpose val --weights $R/D/model.pt --data data/photoreal9_val16/test --threads 1 --out $R/D/photo > $R/D.photo.log 2>&1
wait
echo "D $(grep -h 'AP @ 0.5 3D IoU ↑' $R/D/syn/disp_heatmap/metrics.md | awk -F'|' '{print $(NF-1)}') $(grep -h 'AP @ 0.5 3D IoU ↑' $R/D/photo/disp_heatmap/metrics.md | awk -F'|' '{print $(NF-1)}')" | tee $R/table.txt
catpose eval --compare runs/s23_soup/S4/syn/disp_heatmap/per_frame.jsonl $R/D/syn/disp_heatmap/per_frame.jsonl \
    --compare runs/s23_soup/S4/photo/disp_heatmap/per_frame.jsonl $R/D/photo/disp_heatmap/per_frame.jsonl \
    --names S4,D --set-names "synthetic val,photoreal val" --out $R/boot > $R/boot.log 2>&1
sed -n 3,7p $R/boot/bootstrap.md
echo DONE
