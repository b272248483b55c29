#!/usr/bin/env bash
# Session 29, rule 16 (docs/results.md): Z = the default (stage 18's weights and decode.yaml) with decode.zoom_fill
# 0.4, zoom_max 2.0, zoom_min 1.25 (each small detection decoded again from a crop zoomed on it; scores and classes
# unchanged), on both val sets at one threshold 0.1, read at the bundled decode.yaml (scripts/class_margin.py), with
# the paired bootstrap against S (the default; rule 12's val runs, read in session 28: runs/s28_fine/read/S).
# SRC: a frozen copy of src and scripts. Resumable. FILL / ZMAX / ZMIN / O / NAME change the candidate.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc29}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
O=${O:-runs/s29_zoom} NAME=${NAME:-Z}
B=$SRC/catpose/assets/weights/cpu_nine_lite0
GIVEN=$B/decode.yaml STRATEGY=disp_heatmap
mkdir -p $O/$NAME
cp $B/best.pt $O/$NAME/model.pt
{ cat $GIVEN; printf 'zoom_fill: %s\nzoom_max: %s\nzoom_min: %s\n' ${FILL:-0.4} ${ZMAX:-2.0} ${ZMIN:-1.25}; } \
    > $O/$NAME/decode.yaml
val() { [[ -e $O/$NAME/$1/$STRATEGY/metrics.md ]] || /usr/bin/time -v catpose val --weights $O/$NAME/model.pt \
    --data $2 --threads 1 --threshold 0.1 --strategy $STRATEGY --out $O/$NAME/$1 > $O/$NAME.$1.log 2>&1; }
val syn data/synth9r/val & a=$!; val photo data/photoreal9_val16/test & b=$!; wait $a; wait $b
python $SRC/scripts/class_margin.py $O/$NAME $GIVEN --given $GIVEN --strategy $STRATEGY --write $O/read/$NAME \
    | tee $O/$NAME.txt
pf() { echo $1/$2/$STRATEGY/per_frame.jsonl; }
S=runs/s28_fine/read/S
catpose eval --compare $(pf $S syn) $(pf $O/read/$NAME syn) --compare $(pf $S photo) $(pf $O/read/$NAME photo) \
    --names S,$NAME --set-names "synthetic val,photoreal val16" --out $O/boot > $O/boot.log 2>&1
head -12 $O/boot/bootstrap.md
grep -h "Elapsed\|Maximum resident" $O/$NAME.*.log || true
echo DONE
