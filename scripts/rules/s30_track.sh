#!/usr/bin/env bash
# Session 30, after rule 21 (docs/results.md): the tracking test rows (single-frame and + world average) with the
# bundle's new decode.yaml (box_fit axes and the refitted spread; the tracker decodes as the predictor does), on
# the synthetic test videos (144x192) and the photoreal test videos (240x320). SRC: a frozen copy of src and scripts holding the new bundle. Two lanes of one thread. Resumable.
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=${SRC:-/work/runsrc30b}
export PATH=$PWD/.venv/bin:$PATH PYTHONPATH=$SRC OMP_NUM_THREADS=1
O=${O:-runs/s30_track}
B=$SRC/catpose/assets/weights/cpu_nine_lite0
mkdir -p $O
track() {  # track NAME DATA
    [[ -e $O/track_$1/results.json ]] || python $SRC/benchmarks/track_cue_eval.py --data $2 --weights $B/best.pt \
        --threads 1 --world --only single_frame,sf_world --out $O/track_$1 > $O/track_$1.log 2>&1
}
track syn data/trk9/sequences/test & a=$!
track photo data/photoreal9/sequences/test & b=$!
wait $a; wait $b
for t in $O/track_*.log; do echo "== $t"; tail -n 8 $t; done
echo DONE
