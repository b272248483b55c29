#!/usr/bin/env bash
# Session 27, after rules 10-11 were decided on val (docs/results.md): both test sets once, D at one threshold 0.1 and
# every keypoint strategy (scripts/rules/s27_thr.sh with the test sets), read at the bundled table (the reproduction
# of the shipped numbers on this machine) and at GIVEN (the table rule 10 fitted on val); then the tracking test rows
# (single-frame and + world average) for the bundled options and, with NEW (a folder holding best.pt and the
# decode.yaml the rules chose), for those. Two lanes of one thread.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc27b}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
O=${O:-runs/s27_test}
B=$SRC/catpose/assets/weights/cpu_nine_lite0
mkdir -p $O
SRC=$SRC O=$O SYN=data/synth9r/test PHOTO=data/photoreal9/test GIVEN=${GIVEN:?the decode.yaml fitted on val} \
    SETNAMES="in-domain test,photoreal check" bash scripts/rules/s27_thr.sh > $O/thr.log 2>&1
tail -n 25 $O/thr.log
track() {  # track NAME WEIGHTS DATA
    [[ -e $O/track_$1/results.json ]] || python $SRC/benchmarks/track_cue_eval.py --data $3 --weights $2 --threads 1 \
        --world --only single_frame,sf_world --out $O/track_$1 > $O/track_$1.log 2>&1
}
track syn $B/best.pt data/trk9/sequences/test & a=$!
track photo $B/best.pt data/photoreal9/sequences/test & b=$!
wait $a; wait $b
if [[ -n ${NEW:-} ]]; then
    track syn_new $NEW/best.pt data/trk9/sequences/test & a=$!
    track photo_new $NEW/best.pt data/photoreal9/sequences/test & b=$!
    wait $a; wait $b
fi
for t in $O/track_*.log; do echo "== $t"; tail -n 8 $t; done
echo DONE
