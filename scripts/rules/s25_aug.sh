#!/usr/bin/env bash
# Session 25, rule 7 (docs/results.md): two full fine-tunes of D (the default's weights), side by side on one
# thread each — possible since data.frames=encoded holds stage 16's five sets in ~1.2 GB instead of ~12.7 GB —
# 30 training minutes each, lr 2e-4 cosine, moving average: P = stronger photometric augmentation (the tracker's
# augcam recipe: color_jitter 0.5, pca_lighting 0.2, blur 0.3, noise 0.03), C = the control (the stage config's
# augmentation). Then both val sets for each (bundled decode.yaml) and the paired bootstraps against D.
# Peak memory of each run is logged (/usr/bin/time -v). SRC: a frozen copy of src with data.frames (>= 13d6036).
# Resumable: a finished run is skipped, an interrupted one resumes from its last.pt.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc25c}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
R=runs/s25_aug
B=$SRC/catpose/assets/weights/cpu_nine_lite0
common=(train.init_from=$B/best.pt data.frames=encoded 'train.trainable=[]' train.num_threads=1
        train.time_budget_min=30 'train.snapshot_min=[]' eval.every_min=0 train.lr=2e-4 train.warmup_steps=50)
fit() {  # fit NAME [overrides]
    local name=$1; shift
    local run=runs/$name
    [[ -e $run/model.pt ]] && return 0
    local resume=(); [[ -e $run/last.pt ]] && resume=(--resume)
    /usr/bin/time -v catpose train --config $B/config.yaml "${resume[@]}" name=$name "${common[@]}" "$@" \
        >> $R/train_$name.log 2>&1
}
fit nine_s25_P data.color_jitter=0.5 data.pca_lighting=0.2 data.blur=0.3 data.noise=0.03 &
fit nine_s25_C
wait
for m in P C; do
    mkdir -p $R/$m && cp runs/nine_s25_$m/model.pt $R/$m/model.pt && cp $B/decode.yaml $R/$m/decode.yaml
done
val() { catpose val --weights $R/$1/model.pt --data $2 --threads 1 --out $R/$1/$3 > $R/$1.$3.log 2>&1; }
(val P data/synth9r/val syn; val C data/synth9r/val syn) &
(val P data/photoreal9_val16/test photo; val C data/photoreal9_val16/test photo)
wait
for m in P C; do
    echo "$m $(grep -h 'AP @ 0.5 3D IoU ↑' $R/$m/syn/disp_heatmap/metrics.md | awk -F'|' '{print $(NF-1)}') $(grep -h 'AP @ 0.5 3D IoU ↑' $R/$m/photo/disp_heatmap/metrics.md | awk -F'|' '{print $(NF-1)}')"
done | tee $R/table.txt
catpose eval --compare runs/s24_scale2/D/syn/disp_heatmap/per_frame.jsonl $R/P/syn/disp_heatmap/per_frame.jsonl $R/C/syn/disp_heatmap/per_frame.jsonl \
    --compare runs/s24_scale2/D/photo/disp_heatmap/per_frame.jsonl $R/P/photo/disp_heatmap/per_frame.jsonl $R/C/photo/disp_heatmap/per_frame.jsonl \
    --names D,P,C --set-names "synthetic val,photoreal val" --out $R/boot > $R/boot.log 2>&1
cat $R/boot/bootstrap.md | head -20
grep -h "Maximum resident" $R/train_*.log
echo DONE
