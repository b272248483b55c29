#!/usr/bin/env bash
# Session 32, after rule 23's re-run (docs/results.md "Session 32"): the three test sets once for G
# (runs/s32_redo/G: its model.pt and the bundled decode.yaml), threshold 0.1, read at the bundled thresholds, beside
# the default before it (Wa) on the sets this machine made again (the photoreal check re-rendered; the synthetic test
# split bit-identical, so Wa's 480x640 test AP is session 30's and is not run again); then the tracking test rows with
# G bundled (SRC_G: a frozen copy holding G as cpu_nine_lite0/best.pt), making the photoreal check and the tracking
# videos (scripts/make_nine_data.sh's commands and seeds) — those two only with CHECK=1. Two lanes of one thread.
# Resumable.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc32} SRC_G=${SRC_G:-/work/runsrc32g}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
O=${O:-runs/s32_test} FROM=${FROM:-runs/s32_redo}
GIVEN=$SRC/catpose/assets/weights/cpu_nine_lite0/decode.yaml STRATEGY=disp_heatmap
mkdir -p $O/G $O/Wa
for m in G Wa; do cp $FROM/$m/model.pt $FROM/$m/decode.yaml $O/$m/; done
val() {  # val MODEL SET DATA
    [[ -e $O/$1/$2/$STRATEGY/metrics.md ]] || catpose val --weights $O/$1/model.pt --data $3 --threads 1 \
        --threshold 0.1 --strategy $STRATEGY --out $O/$1/$2 > $O/$1.$2.log 2>&1
}
# the in-domain test splits first (bit-identical to session 30's: Wa's 480x640 test AP is its 0.4234); the photoreal
# check (a render of ~13 minutes) and the tracking rows only with CHECK=1 (session 32 ran out of time for them)
CHECK=${CHECK:-0}
val G hr data/synth9r_hr/test & a=$!
{
    val G syn data/synth9r/test; val Wa syn data/synth9r/test
    if [[ $CHECK == 1 ]]; then
        catpose photoreal --out data/photoreal9 --categories all --videos-per-category 4 --frames 8 --size 240,320 \
            --samples 4 --seed 0 --threads 1 > $O/ph_check.log 2>&1
        val G photo data/photoreal9/test; val Wa photo data/photoreal9/test
    fi
} & b=$!
wait $a; wait $b
CM="python $SRC/scripts/class_margin.py"
sets=syn,hr wsets=syn; [[ $CHECK == 1 ]] && sets=syn,photo,hr wsets=syn,photo
$CM $O/G $GIVEN --given $GIVEN --strategy $STRATEGY --sets $sets --write $O/read/G | tee $O/G.txt
$CM $O/Wa $GIVEN --given $GIVEN --strategy $STRATEGY --sets $wsets --write $O/read/Wa | tee $O/Wa.txt
pf() { echo $O/read/$1/$2/$STRATEGY/per_frame.jsonl; }
cmp=(--compare $(pf Wa syn) $(pf G syn)) names="in-domain test"
[[ $CHECK == 1 ]] && cmp+=(--compare $(pf Wa photo) $(pf G photo)) names="$names,photoreal check"
catpose eval "${cmp[@]}" --names Wa,G --set-names "$names" --out $O/boot > $O/boot.log 2>&1
head -12 $O/boot/bootstrap.md
if [[ $CHECK == 1 ]]; then
    catpose synth --categories all --videos 24 --frames 24 --size 144,192 --sequences --max-objects 2 \
        --annotate-distractors --out data/trk9 --workers 1 --seed 0 > $O/trk9.log 2>&1
    SRC=$SRC_G O=runs/s32_track scripts/rules/s29_track.sh
fi
echo DONE
