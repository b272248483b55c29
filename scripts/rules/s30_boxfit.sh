#!/usr/bin/env bash
# Session 30, rule 21 (docs/results.md): Wa / Ws = the bundled decoding with decode.box_fit axes / scale and the
# corner-spread factors refitted under it (catpose calibrate-spread on data/synth9r/train --every 10, crops off, as the
# bundled factors were), on the three val pools (synthetic val, photoreal val16, the 480x640 val pool) at threshold
# 0.1, read at the bundled thresholds; the default (B, this session's code) again on photoreal val16; the paired
# bootstrap against Z3 (rule 18's reading, runs/s29_classes/Z3). SRC: a frozen copy of src and scripts. Resumable.
# Two lanes of one thread.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc30}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
O=${O:-runs/s30_boxfit}
B=$SRC/catpose/assets/weights/cpu_nine_lite0
GIVEN=$B/decode.yaml STRATEGY=disp_heatmap
mkdir -p $O/Wa $O/Ws $O/B
spread() {  # spread MODE: the corner-spread factors refitted under box_fit MODE
    [[ -e $O/spread_$1.yaml ]] || catpose calibrate-spread --weights $B/best.pt --data data/synth9r/train --every 10 \
        --threads 1 --decode box_fit=$1 --decode zoom_fill=0 --out $O/spread_$1.yaml > $O/spread_$1.log 2>&1
}
spread axes & a=$!; spread scale & b=$!; wait $a; wait $b
make_decode() {  # make_decode NAME MODE
    cp $B/best.pt $O/$1/model.pt
    python - "$GIVEN" "$O/spread_$2.yaml" "$2" "$O/$1/decode.yaml" <<'PY'
import sys, yaml
given, spread, mode, out = sys.argv[1:]
cfg = yaml.safe_load(open(given))
cfg["corner_spread"] = yaml.safe_load(open(spread))["corner_spread"]
cfg["box_fit"] = mode
open(out, "w").write(f"# rule 21 (session 30): {given} with box_fit {mode} and the spread of {spread}\n"
                     + yaml.safe_dump(cfg, sort_keys=False))
PY
}
make_decode Wa axes; make_decode Ws scale
cp $B/best.pt $O/B/model.pt; cp $GIVEN $O/B/decode.yaml
val() {  # val MODEL POOL DATA
    [[ -e $O/$1/$2/$STRATEGY/metrics.md ]] || catpose val --weights $O/$1/model.pt --data $3 --threads 1 \
        --threshold 0.1 --strategy $STRATEGY --out $O/$1/$2 > $O/$1.$2.log 2>&1
}
{ val Wa hr data/synth9r_hr/val; val Wa syn data/synth9r/val; val Wa photo data/photoreal9_val16/test; } & a=$!
{ val Ws hr data/synth9r_hr/val; val Ws syn data/synth9r/val; val Ws photo data/photoreal9_val16/test; } & b=$!
wait $a; wait $b
val B photo data/photoreal9_val16/test
CM="python $SRC/scripts/class_margin.py"
for m in Wa Ws; do
    $CM $O/$m $GIVEN --given $GIVEN --strategy $STRATEGY --sets syn,photo,hr --write $O/read/$m | tee $O/$m.txt
done
$CM $O/B $GIVEN --given $GIVEN --strategy $STRATEGY --sets photo --write $O/read/B | tee $O/B.txt
pf() { echo $1/$2/$STRATEGY/per_frame.jsonl; }
Z3=runs/s29_classes/Z3 R=$O/read
catpose eval --compare $(pf $Z3 syn) $(pf $R/Wa syn) $(pf $R/Ws syn) --compare $(pf $Z3 photo) $(pf $R/Wa photo) \
    $(pf $R/Ws photo) --compare $(pf $Z3 hr) $(pf $R/Wa hr) $(pf $R/Ws hr) --names Z3,Wa,Ws \
    --set-names "synthetic val,photoreal val16,synthetic val 480x640" --out $O/boot > $O/boot.log 2>&1
head -16 $O/boot/bootstrap.md
echo DONE
