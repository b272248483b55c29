#!/usr/bin/env bash
# Session 29, after rule 18 was decided on val (docs/results.md): the three test sets once for Z3 (the bundled
# weights, decode.yaml + zoom_fill 0.4, zoom_max 2, zoom_min 1.25, zoom_max_scale 1, zoom_class_fill {chair: 0};
# runs/s29_classes/Z3) and, on the 480x640 in-domain test (data/synth9r_hr/test), for S (the default); one threshold 0.1,
# read at the bundled table, with the paired bootstrap against S (S's in-domain and photoreal check runs: session 27,
# runs/s27_final/bundled). Two lanes of one thread. Resumable.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc29c}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
O=${O:-runs/s29_test} Z=${Z:-runs/s29_classes/Z3}
B=$SRC/catpose/assets/weights/cpu_nine_lite0
GIVEN=$B/decode.yaml STRATEGY=disp_heatmap
mkdir -p $O/Z3 $O/S
cp $Z/model.pt $Z/decode.yaml $O/Z3/; cp $B/best.pt $O/S/model.pt; cp $GIVEN $O/S/decode.yaml
val() {  # val MODEL SET DATA
    [[ -e $O/$1/$2/$STRATEGY/metrics.md ]] || catpose val --weights $O/$1/model.pt --data $3 --threads 1 \
        --threshold 0.1 --strategy $STRATEGY --out $O/$1/$2 > $O/$1.$2.log 2>&1
}
{ val Z3 hr data/synth9r_hr/test; val Z3 photo data/photoreal9/test; } & a=$!
{ val S hr data/synth9r_hr/test; val Z3 syn data/synth9r/test; } & b=$!
wait $a; wait $b
CM="python $SRC/scripts/class_margin.py"
$CM $O/S $GIVEN --given $GIVEN --strategy $STRATEGY --sets hr --write $O/read/S | tee $O/S.txt
$CM $O/Z3 $GIVEN --given $GIVEN --strategy $STRATEGY --sets syn,photo,hr --write $O/read/Z3 | tee $O/Z3.txt
pf() { echo $1/$2/$STRATEGY/per_frame.jsonl; }
P=runs/s27_final/bundled R=$O/read
catpose eval --compare $(pf $P syn) $(pf $R/Z3 syn) --compare $(pf $P photo) $(pf $R/Z3 photo) \
    --compare $(pf $R/S hr) $(pf $R/Z3 hr) --names S,Z3 \
    --set-names "in-domain test,photoreal check,in-domain test 480x640" --out $O/boot > $O/boot.log 2>&1
head -14 $O/boot/bootstrap.md
echo DONE
