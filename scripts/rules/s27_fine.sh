#!/usr/bin/env bash
# Session 27, rule 12 (docs/results.md): F = D (the bundled weights) fine-tuned 45 training minutes on the four
# synth18 sets (new instances; scripts/make_nine_data.sh synth18), the whole network, lr 1e-4 cosine, warmup 50,
# moving average, two threads, data.frames=encoded; S = the soup of D and F (catpose average). Then both val sets for
# each at one threshold 0.1 (STRATEGY: the keypoint strategy rule 11 left, default disp_heatmap), read at GIVEN (the
# default's decode.yaml after rule 10) by scripts/class_margin.py, and the paired bootstrap of D, F and S (D from
# rule 10's val runs, runs/s27_thr). SRC: a frozen copy of src and scripts. Resumable.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc27b}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC
O=runs/s27_fine
B=$SRC/catpose/assets/weights/cpu_nine_lite0
GIVEN=${GIVEN:-$B/decode.yaml} STRATEGY=${STRATEGY:-disp_heatmap}
run=runs/nine_s27_F
mkdir -p $O
sets='[data/synth9t_a/train,data/synth9t_b/train,data/synth9t_c/train,data/synth9t_d/train]'
if [[ ! -e $run/model.pt ]]; then
    resume=(); [[ -e $run/last.pt ]] && resume=(--resume)
    OMP_NUM_THREADS=2 /usr/bin/time -v catpose train --config $B/config.yaml "${resume[@]}" name=nine_s27_F \
        train.init_from=$B/best.pt "data.train=$sets" data.frames=encoded 'train.trainable=[]' train.num_threads=2 \
        train.time_budget_min=45 'train.snapshot_min=[]' eval.every_min=0 train.lr=1e-4 train.warmup_steps=50 \
        >> $O/train_F.log 2>&1
fi
mkdir -p $O/F $O/S
cp $run/model.pt $O/F/model.pt
[[ -e $O/S/model.pt ]] || catpose average $B/best.pt $run/model.pt --out $O/S/model.pt > $O/S.log 2>&1
for m in F S; do cp $GIVEN $O/$m/decode.yaml; done
export OMP_NUM_THREADS=1
val() { [[ -e $O/$1/$2/$STRATEGY/metrics.md ]] || catpose val --weights $O/$1/model.pt --data $3 --threads 1 \
    --threshold 0.1 --strategy $STRATEGY --out $O/$1/$2 > $O/$1.$2.log 2>&1; }
for m in F S; do
    val $m syn data/synth9r/val & a=$!; val $m photo data/photoreal9_val16/test & b=$!; wait $a; wait $b
done
CM="python $SRC/scripts/class_margin.py"
for m in F S; do
    $CM $O/$m $GIVEN --given $GIVEN --strategy $STRATEGY --write $O/read/$m | tee $O/$m.txt
done
$CM runs/s27_thr $GIVEN --given $GIVEN --strategy $STRATEGY --write $O/read/D | tee $O/D.txt
pf() { echo $O/read/$1/$2/$STRATEGY/per_frame.jsonl; }
catpose eval --compare $(pf D syn) $(pf F syn) $(pf S syn) --compare $(pf D photo) $(pf F photo) $(pf S photo) \
    --names D,F,S --set-names "synthetic val,photoreal val16" --out $O/boot > $O/boot.log 2>&1
head -24 $O/boot/bootstrap.md
grep -h "Maximum resident" $O/train_F.log || true
echo DONE
