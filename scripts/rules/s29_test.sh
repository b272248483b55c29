#!/usr/bin/env bash
# Session 29, after rule 16 was decided on val (docs/results.md): both test sets once for Z (scripts/rules/
# s29_zoom.sh's candidate: the bundled weights, decode.yaml + zoom_fill), at one threshold 0.1, read at the bundled
# table, with the paired bootstrap against S's test runs (session 27, runs/s27_final/bundled). Two lanes of one thread.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc29}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
O=${O:-runs/s29_test} Z=${Z:-runs/s29_zoom/Z}
B=$SRC/catpose/assets/weights/cpu_nine_lite0
GIVEN=$B/decode.yaml STRATEGY=disp_heatmap
mkdir -p $O/Z
cp $Z/model.pt $Z/decode.yaml $O/Z/
val() { [[ -e $O/Z/$1/$STRATEGY/metrics.md ]] || catpose val --weights $O/Z/model.pt --data $2 --threads 1 \
    --threshold 0.1 --strategy $STRATEGY --out $O/Z/$1 > $O/Z.$1.log 2>&1; }
val syn data/synth9r/test & a=$!; val photo data/photoreal9/test & b=$!; wait $a; wait $b
python $SRC/scripts/class_margin.py $O/Z $GIVEN --given $GIVEN --strategy $STRATEGY --write $O/read/Z | tee $O/Z.txt
pf() { echo $1/$2/$STRATEGY/per_frame.jsonl; }
S=runs/s27_final/bundled
catpose eval --compare $(pf $S syn) $(pf $O/read/Z syn) --compare $(pf $S photo) $(pf $O/read/Z photo) \
    --names S,Z --set-names "in-domain test,photoreal check" --out $O/boot > $O/boot.log 2>&1
head -12 $O/boot/bootstrap.md
echo DONE
