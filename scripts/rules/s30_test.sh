#!/usr/bin/env bash
# Session 30, after rule 21 was decided on val (docs/results.md): the three test sets once for the chosen candidate
# W (runs/s30_boxfit/$W: the bundled weights, its decode.yaml with box_fit and the refitted spread), one threshold
# 0.1, read at the bundled thresholds, with the paired bootstrap against Z3 (the default before: session 29's reading
# of the same sets, runs/s29_test/read/Z3). Two lanes of one thread. Resumable.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc30}
W=${W:?which candidate: Wa or Ws}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
O=${O:-runs/s30_test}
B=$SRC/catpose/assets/weights/cpu_nine_lite0
GIVEN=$B/decode.yaml STRATEGY=disp_heatmap
mkdir -p $O/$W
cp runs/s30_boxfit/$W/model.pt runs/s30_boxfit/$W/decode.yaml $O/$W/
val() {  # val SET DATA
    [[ -e $O/$W/$1/$STRATEGY/metrics.md ]] || catpose val --weights $O/$W/model.pt --data $2 --threads 1 \
        --threshold 0.1 --strategy $STRATEGY --out $O/$W/$1 > $O/$W.$1.log 2>&1
}
val hr data/synth9r_hr/test & a=$!
{ val syn data/synth9r/test; val photo data/photoreal9/test; } & b=$!
wait $a; wait $b
python $SRC/scripts/class_margin.py $O/$W $GIVEN --given $GIVEN --strategy $STRATEGY --sets syn,photo,hr \
    --write $O/read/$W | tee $O/$W.txt
pf() { echo $1/$2/$STRATEGY/per_frame.jsonl; }
Z3=runs/s29_test/read/Z3 R=$O/read/$W
catpose eval --compare $(pf $Z3 syn) $(pf $R syn) --compare $(pf $Z3 photo) $(pf $R photo) \
    --compare $(pf $Z3 hr) $(pf $R hr) --names Z3,$W \
    --set-names "in-domain test,photoreal check,in-domain test 480x640" --out $O/boot > $O/boot.log 2>&1
head -14 $O/boot/bootstrap.md
echo DONE
