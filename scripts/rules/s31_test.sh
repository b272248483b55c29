#!/usr/bin/env bash
# Session 31, after a val choice (docs/results.md "Session 31"): the three test sets once for candidate W (the folder
# $FROM/$W: its model.pt and decode.yaml), threshold 0.1, read at the bundled thresholds ($GIVEN), with the paired
# bootstrap against the default before it (session 30's reading of the same sets, runs/s30_test/read/Wa). Two lanes
# of one thread. Resumable.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc30c}
W=${W:?which candidate, e.g. G or SG} FROM=${FROM:-runs/s30_boxobj}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
O=${O:-runs/s31_test}
GIVEN=${GIVEN:-$SRC/catpose/assets/weights/cpu_nine_lite0/decode.yaml} STRATEGY=disp_heatmap
mkdir -p $O/$W
cp $FROM/$W/model.pt $FROM/$W/decode.yaml $O/$W/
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
BASE=runs/s30_test/read/Wa R=$O/read/$W
catpose eval --compare $(pf $BASE syn) $(pf $R syn) --compare $(pf $BASE photo) $(pf $R photo) \
    --compare $(pf $BASE hr) $(pf $R hr) --names Wa,$W \
    --set-names "in-domain test,photoreal check,in-domain test 480x640" --out $O/boot > $O/boot.log 2>&1
head -14 $O/boot/bootstrap.md
echo DONE
