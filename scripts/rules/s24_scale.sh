#!/usr/bin/env bash
# Session 24, rule 3 (docs/results.md): the scale head alone refitted from the bundled S4, relative loss (R)
# vs L1 (C, the control), 20 training minutes each, one after the other on two threads (two side by side ran out
# of memory: each holds ~12 GB of frames), then both val sets with
# the bundled decode.yaml and the paired bootstrap against S4's val predictions (runs/s23_soup/S4).
# SRC: a frozen copy of src (with train.trainable / train.scale_loss). Resumable: a finished run is skipped,
# an interrupted one resumes from its last.pt.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc24c}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
R=runs/s24_scale
B=$SRC/catpose/assets/weights/cpu_nine_lite0
refit() {  # NAME LOSS
    local run=runs/nine_s24_$1 resume=()
    [[ -e $run/model.pt ]] && return 0
    [[ -e $run/last.pt ]] && resume=(--resume)
    catpose train --config $B/config.yaml "${resume[@]}" name=nine_s24_$1 train.init_from=$B/best.pt \
        'train.trainable=[heads.scale]' train.scale_loss=$2 train.num_threads=2 train.time_budget_min=20 \
        'train.snapshot_min=[]' eval.every_min=0 train.warmup_steps=50 > $R/train_$1.log 2>&1
}
refit R relative
refit C l1
for c in R C; do
    mkdir -p $R/$c && cp runs/nine_s24_$c/model.pt $R/$c/model.pt && cp $B/decode.yaml $R/$c/decode.yaml
    catpose val --weights $R/$c/model.pt --data data/synth9r/val --threads 1 --out $R/$c/syn > $R/$c.syn.log 2>&1 &
    catpose val --weights $R/$c/model.pt --data data/photoreal9_val16/test --threads 1 --out $R/$c/photo > $R/$c.photo.log 2>&1
    wait
done
for c in R C; do
    echo "$c $(grep -h 'AP @ 0.5 3D IoU ↑' $R/$c/syn/disp_heatmap/metrics.md | awk -F'|' '{print $(NF-1)}') $(grep -h 'AP @ 0.5 3D IoU ↑' $R/$c/photo/disp_heatmap/metrics.md | awk -F'|' '{print $(NF-1)}')"
done | tee $R/table.txt
catpose eval --compare runs/s23_soup/S4/syn/disp_heatmap/per_frame.jsonl $R/R/syn/disp_heatmap/per_frame.jsonl \
    $R/C/syn/disp_heatmap/per_frame.jsonl \
    --compare runs/s23_soup/S4/photo/disp_heatmap/per_frame.jsonl $R/R/photo/disp_heatmap/per_frame.jsonl \
    $R/C/photo/disp_heatmap/per_frame.jsonl \
    --names S4,R,C --set-names "synthetic val,photoreal val" --out $R/boot > $R/boot.log 2>&1
sed -n 3,7p $R/boot/bootstrap.md
echo DONE
