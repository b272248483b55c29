#!/usr/bin/env bash
# Session 29, rule 19 (docs/results.md): Z4 = the bundled decoding (rule 18's Z3) with zoom_fill 0.5 instead of 0.4
# (chairs still without a crop), on the 480x640 synthetic val pool and photoreal val16 (on the 144x192 pool there is no
# crop, so Z4 = S there), at threshold 0.1, read at the bundled decode.yaml; the paired bootstrap against Z3 (rule
# 18's reading, runs/s29_classes/Z3). SRC: a frozen copy of src and scripts holding the new bundle. Resumable. Two
# lanes of one thread.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc29d}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
O=${O:-runs/s29_fill}
B=$SRC/catpose/assets/weights/cpu_nine_lite0
GIVEN=$B/decode.yaml STRATEGY=disp_heatmap
mkdir -p $O/Z4
cp $B/best.pt $O/Z4/model.pt
sed 's/^zoom_fill: 0.4$/zoom_fill: 0.5/' $GIVEN > $O/Z4/decode.yaml
grep -q '^zoom_fill: 0.5$' $O/Z4/decode.yaml
val() {  # val POOL DATA
    [[ -e $O/Z4/$1/$STRATEGY/metrics.md ]] || catpose val --weights $O/Z4/model.pt --data $2 --threads 1 \
        --threshold 0.1 --strategy $STRATEGY --out $O/Z4/$1 > $O/Z4.$1.log 2>&1
}
val hr data/synth9r_hr/val & a=$!; val photo data/photoreal9_val16/test & b=$!; wait $a; wait $b
python $SRC/scripts/class_margin.py $O/Z4 $GIVEN --given $GIVEN --strategy $STRATEGY --sets photo,hr \
    --write $O/read/Z4 | tee $O/Z4.txt
pf() { echo $1/$2/$STRATEGY/per_frame.jsonl; }
Z3=runs/s29_classes/Z3
catpose eval --compare $(pf $Z3 photo) $(pf $O/read/Z4 photo) --compare $(pf $Z3 hr) $(pf $O/read/Z4 hr) \
    --names Z3,Z4 --set-names "photoreal val16,synthetic val 480x640" --out $O/boot > $O/boot.log 2>&1
head -12 $O/boot/bootstrap.md
echo DONE
