#!/usr/bin/env bash
# Session 30, rule 23 (docs/results.md; to be finished by a later session): G = the default's weights fine-tuned exactly
# as session 28's F2 (45 training minutes on data/synth9u_{a,b,c,d}/train, lr 1e-4 cosine, warmup 50, moving average,
# two threads, encoded frames) but with data.box_objects 2; SG = catpose average S G. G, SG and the controls F2 and S2
# (runs/s28_fine: the same recipe with box_objects 1, and its soup) on the three val pools with the bundled decode.yaml,
# threshold 0.1, read at the bundled thresholds; the paired bootstrap against Wa (runs/s30_boxfit/read/Wa). SRC: a
# frozen copy of src and scripts holding rule 21's bundle and data.box_objects. Resumable (training from last.pt).
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc30c}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC
O=${O:-runs/s30_boxobj}
B=$SRC/catpose/assets/weights/cpu_nine_lite0
GIVEN=$B/decode.yaml STRATEGY=disp_heatmap
run=runs/nine_s30_G
mkdir -p $O
sets='[data/synth9u_a/train,data/synth9u_b/train,data/synth9u_c/train,data/synth9u_d/train]'
if [[ ! -e $run/model.pt ]]; then
    resume=(); [[ -e $run/last.pt ]] && resume=(--resume)
    OMP_NUM_THREADS=2 /usr/bin/time -v catpose train --config $B/config.yaml "${resume[@]}" name=nine_s30_G \
        train.init_from=$B/best.pt "data.train=$sets" data.frames=encoded 'train.trainable=[]' train.num_threads=2 \
        train.time_budget_min=45 'train.snapshot_min=[]' eval.every_min=0 train.lr=1e-4 train.warmup_steps=50 \
        data.box_objects=2 >> $O/train_G.log 2>&1
fi
mkdir -p $O/G $O/SG $O/F2 $O/S2
cp $run/model.pt $O/G/model.pt
[[ -e $O/SG/model.pt ]] || catpose average $B/best.pt $run/model.pt --out $O/SG/model.pt > $O/SG.log 2>&1
cp runs/s28_fine/F2/model.pt $O/F2/model.pt; cp runs/s28_fine/S2/model.pt $O/S2/model.pt
for m in G SG F2 S2; do cp $GIVEN $O/$m/decode.yaml; done
export OMP_NUM_THREADS=1
val() {  # val MODEL POOL DATA
    [[ -e $O/$1/$2/$STRATEGY/metrics.md ]] || catpose val --weights $O/$1/model.pt --data $3 --threads 1 \
        --threshold 0.1 --strategy $STRATEGY --out $O/$1/$2 > $O/$1.$2.log 2>&1
}
pools() { val $1 hr data/synth9r_hr/val; val $1 syn data/synth9r/val; val $1 photo data/photoreal9_val16/test; }
{ pools G; pools F2; } & a=$!; { pools SG; pools S2; } & b=$!; wait $a; wait $b
CM="python $SRC/scripts/class_margin.py"
for m in G SG F2 S2; do
    $CM $O/$m $GIVEN --given $GIVEN --strategy $STRATEGY --sets syn,photo,hr --write $O/read/$m | tee $O/$m.txt
done
pf() { echo $1/$2/$STRATEGY/per_frame.jsonl; }
W=runs/s30_boxfit/read/Wa R=$O/read
cmp() { for m in $W $R/G $R/SG $R/F2 $R/S2; do pf $m $1; done; }
catpose eval --compare $(cmp syn) --compare $(cmp photo) --compare $(cmp hr) --names Wa,G,SG,F2,S2 \
    --set-names "synthetic val,photoreal val16,synthetic val 480x640" --out $O/boot > $O/boot.log 2>&1
head -16 $O/boot/bootstrap.md
grep -h "Maximum resident" $O/train_G.log || true
echo DONE
