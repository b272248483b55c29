#!/usr/bin/env bash
# Session 29, rule 20 (docs/results.md): Z6 = the bundled decoding (rule 18's Z3) with zoom_flip false (each crop one
# network pass, without the flip test), on the 480x640 synthetic val pool and photoreal val16 (on the 144x192 pool
# there is no crop, so Z6 = S there), at threshold 0.1, read at the bundled decode.yaml; the paired bootstrap against
# Z3 (runs/s29_classes/Z3). SRC: a frozen copy of src and scripts with the zoom_flip option. Resumable. Two lanes of
# one thread.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc29e}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
O=${O:-runs/s29_noflip}
B=$SRC/catpose/assets/weights/cpu_nine_lite0
GIVEN=$B/decode.yaml STRATEGY=disp_heatmap
mkdir -p $O/Z6
cp $B/best.pt $O/Z6/model.pt
{ cat $GIVEN; printf 'zoom_flip: false\n'; } > $O/Z6/decode.yaml
val() {  # val POOL DATA
    [[ -e $O/Z6/$1/$STRATEGY/metrics.md ]] || catpose val --weights $O/Z6/model.pt --data $2 --threads 1 \
        --threshold 0.1 --strategy $STRATEGY --out $O/Z6/$1 > $O/Z6.$1.log 2>&1
}
val hr data/synth9r_hr/val & a=$!; val photo data/photoreal9_val16/test & b=$!; wait $a; wait $b
python $SRC/scripts/class_margin.py $O/Z6 $GIVEN --given $GIVEN --strategy $STRATEGY --sets photo,hr \
    --write $O/read/Z6 | tee $O/Z6.txt
pf() { echo $1/$2/$STRATEGY/per_frame.jsonl; }
Z3=runs/s29_classes/Z3
catpose eval --compare $(pf $Z3 photo) $(pf $O/read/Z6 photo) --compare $(pf $Z3 hr) $(pf $O/read/Z6 hr) \
    --names Z3,Z6 --set-names "photoreal val16,synthetic val 480x640" --out $O/boot > $O/boot.log 2>&1
head -12 $O/boot/bootstrap.md
echo DONE
