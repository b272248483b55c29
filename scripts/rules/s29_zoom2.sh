#!/usr/bin/env bash
# Session 29, rule 17 (docs/results.md): Z2 = rule 16's Z plus decode.zoom_max_scale 1.0 (no crop magnifies the image
# beyond its own pixels), and S (the default) as it is, on the 480x640 synthetic val pool (data/synth9r_hr/val,
# scripts/make_nine_data.sh hires); Z2 also on synthetic val and photoreal val16 (S's from session 28). One threshold
# 0.1, read at the bundled decode.yaml; the paired bootstrap over the three pools. SRC: a frozen copy of src and
# scripts. Resumable. Two lanes of one thread.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc29b}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
O=${O:-runs/s29_zoom2}
B=$SRC/catpose/assets/weights/cpu_nine_lite0
GIVEN=$B/decode.yaml STRATEGY=disp_heatmap
mkdir -p $O/Z2 $O/S
cp $B/best.pt $O/Z2/model.pt; cp $B/best.pt $O/S/model.pt; cp $GIVEN $O/S/decode.yaml
{ cat $GIVEN; printf 'zoom_fill: 0.4\nzoom_max: 2.0\nzoom_min: 1.25\nzoom_max_scale: 1.0\n'; } > $O/Z2/decode.yaml
val() {  # val MODEL POOL DATA
    [[ -e $O/$1/$2/$STRATEGY/metrics.md ]] || /usr/bin/time -v catpose val --weights $O/$1/model.pt --data $3 \
        --threads 1 --threshold 0.1 --strategy $STRATEGY --out $O/$1/$2 > $O/$1.$2.log 2>&1
}
{ val S hr data/synth9r_hr/val; val Z2 syn data/synth9r/val; } & a=$!
{ val Z2 hr data/synth9r_hr/val; val Z2 photo data/photoreal9_val16/test; } & b=$!
wait $a; wait $b
CM="python $SRC/scripts/class_margin.py"
$CM $O/S $GIVEN --given $GIVEN --strategy $STRATEGY --sets hr --write $O/read/S | tee $O/S.txt
$CM $O/Z2 $GIVEN --given $GIVEN --strategy $STRATEGY --sets syn,photo,hr --write $O/read/Z2 | tee $O/Z2.txt
pf() { echo $1/$2/$STRATEGY/per_frame.jsonl; }
P=runs/s28_fine/read/S R=$O/read
catpose eval --compare $(pf $P syn) $(pf $R/Z2 syn) --compare $(pf $P photo) $(pf $R/Z2 photo) \
    --compare $(pf $R/S hr) $(pf $R/Z2 hr) --names S,Z2 \
    --set-names "synthetic val,photoreal val16,synthetic val 480x640" --out $O/boot > $O/boot.log 2>&1
head -14 $O/boot/bootstrap.md
grep -h "Elapsed" $O/*.log || true
echo DONE
