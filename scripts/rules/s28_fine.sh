#!/usr/bin/env bash
# Session 28, rule 13 (docs/results.md): F2 = S (the bundled stage-18 weights) fine-tuned 45 training minutes on the
# four synth22 sets (new instances; scripts/make_nine_data.sh synth22) with F's recipe (scripts/rules/s27_fine.sh):
# the whole network, lr 1e-4 cosine, warmup 50, moving average, two threads, data.frames=encoded; S2 = the soup of
# S and F2 (catpose average, equal weights). Then both val sets for each at one threshold 0.1, read at the bundled
# decode.yaml by scripts/class_margin.py, and the paired bootstrap of S, F2 and S2 (S from rule 12's val runs,
# runs/s27_fine/S). SRC: a frozen copy of src and scripts. Resumable. Rule 15 (scripts/rules/s28_slow.sh) runs it
# with FT, SOUP, O, SETS, LR and MIN set.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc28}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC
O=${O:-runs/s28_fine} FT=${FT:-F2} SOUP=${SOUP:-S2}
B=$SRC/catpose/assets/weights/cpu_nine_lite0
GIVEN=${GIVEN:-$B/decode.yaml} STRATEGY=${STRATEGY:-disp_heatmap}
PREV=${PREV:-runs/s27_fine/S}  # S's val runs at threshold 0.1 (rule 12)
run=runs/nine_s28_$FT
mkdir -p $O
sets=${SETS:-'[data/synth9u_a/train,data/synth9u_b/train,data/synth9u_c/train,data/synth9u_d/train]'}
if [[ ! -e $run/model.pt ]]; then
    resume=(); [[ -e $run/last.pt ]] && resume=(--resume)
    OMP_NUM_THREADS=2 /usr/bin/time -v catpose train --config $B/config.yaml "${resume[@]}" name=nine_s28_$FT \
        train.init_from=$B/best.pt "data.train=$sets" data.frames=encoded 'train.trainable=[]' train.num_threads=2 \
        train.time_budget_min=${MIN:-45} 'train.snapshot_min=[]' eval.every_min=0 train.lr=${LR:-1e-4} train.warmup_steps=50 \
        >> $O/train_$FT.log 2>&1
fi
mkdir -p $O/$FT $O/$SOUP
cp $run/model.pt $O/$FT/model.pt
[[ -e $O/$SOUP/model.pt ]] || catpose average $B/best.pt $run/model.pt --out $O/$SOUP/model.pt > $O/$SOUP.log 2>&1
for m in $FT $SOUP; do cp $GIVEN $O/$m/decode.yaml; done
export OMP_NUM_THREADS=1
val() { [[ -e $O/$1/$2/$STRATEGY/metrics.md ]] || catpose val --weights $O/$1/model.pt --data $3 --threads 1 \
    --threshold 0.1 --strategy $STRATEGY --out $O/$1/$2 > $O/$1.$2.log 2>&1; }
for m in $FT $SOUP; do
    val $m syn data/synth9r/val & a=$!; val $m photo data/photoreal9_val16/test & b=$!; wait $a; wait $b
done
CM="python $SRC/scripts/class_margin.py"
for m in $FT $SOUP; do
    $CM $O/$m $GIVEN --given $GIVEN --strategy $STRATEGY --write $O/read/$m | tee $O/$m.txt
done
$CM $PREV $GIVEN --given $GIVEN --strategy $STRATEGY --write $O/read/S | tee $O/S.txt
pf() { echo $O/read/$1/$2/$STRATEGY/per_frame.jsonl; }
catpose eval --compare $(pf S syn) $(pf $FT syn) $(pf $SOUP syn) --compare $(pf S photo) $(pf $FT photo) $(pf $SOUP photo) \
    --names S,$FT,$SOUP --set-names "synthetic val,photoreal val16" --out $O/boot > $O/boot.log 2>&1
head -24 $O/boot/bootstrap.md
grep -h "Maximum resident" $O/train_$FT.log || true
echo DONE
